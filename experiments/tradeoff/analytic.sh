#!/usr/bin/env bash
# Kernels x particle count on the cases with an exact solution: the linear inertia-gravity
# wave and the gradient-wind vortex (steady), each to t = T, against `--reference analytic`:
# experiments/tradeoff/analytic.sh OUT. Writes OUT/analytic.csv.
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: analytic.sh OUT}
mkdir -p "$out/analytic"
T=1.0
# the default, and the former default and two compact kernels with Verlet
settings=(
  "default|"
  "gauss-w1.5-s6|--set kernel.type=gaussian --set time.scheme=verlet"
  "c4-s5|--set kernel.type=wendland_c4 --set kernel.support=5 --set time.scheme=verlet"
  "c2-s2.5|--set kernel.type=wendland_c2 --set kernel.support=2.5 --set time.scheme=verlet"
)
# the wave's amplitude is 1e-5 of the depth: its nonlinearity departs from the linear
# solution by about 5 times the amplitude at t = 1 (5e-3 of the anomaly at 1e-3, 5e-5 here)
cases=(
  "wave|$root/experiments/inertia_gravity_wave.yaml|--set initial.params.amplitude=1e-5"
  "vortex|$root/experiments/demo.yaml|"
)
for c in "${cases[@]}"; do
  IFS='|' read -r cname cscen cextra <<< "$c"
  read -r -a cx <<< "$cextra"
  for n in ${COUNTS:-4096 16384}; do
    for s in "${settings[@]}"; do
      name=${s%%|*}
      read -r -a extra <<< "${s#*|}"
      echo "analytic: $cname N=$n $name" >&2
      run_to "$cname-n$n-$name" "$cscen" "$T" "$out/analytic" --set particles.count="$n" \
        "${cx[@]}" "${extra[@]}" --set loops=[] --set diagnostics.quality=false
    done
  done
done
"$SPHSWE" analyze "$out"/analytic/* --reference analytic --format csv > "$out/analytic.csv"
echo "$out/analytic.csv"

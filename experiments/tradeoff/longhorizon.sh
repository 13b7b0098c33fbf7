#!/usr/bin/env bash
# The long horizon: kernel order x width x masses x composition x N on three flows run for
# 24-30 inertial times, where particle noise, not the kernel's bias, decides:
#   vortex  the demo's gradient-wind vortex (experiments/demo.yaml) to t = 30/f0, against
#           its exact (steady) solution;
#   dipole  experiments/tradeoff/dipole.yaml to 24/f0, against the pseudo-spectral solver;
#   tight   experiments/tradeoff/dipole_tight.yaml to 24/f0 (the hard case: quality only).
# experiments/tradeoff/longhorizon.sh OUT writes OUT/longhorizon-{vortex,dipole,tight}.csv;
# longhorizon.py reads them and the runs' quality series.
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: longhorizon.sh OUT}
mkdir -p "$out/longhorizon"

# name: settings; "default" is sphswe's default (periodic_gaussian of order 8, width 3.5
# spacings, lattice masses by conditioning, blanes_moan4)
settings=(
  "default|"
  "default-n4096|--set particles.count=4096"
  "o8-w3.5-verlet|--set time.scheme=verlet"
  "o8-w3|--set kernel.width=3"
  "o8-w4.5|--set kernel.width=4.5"
  "o6-w2.5|--set kernel.order=6 --set kernel.width=2.5"
  "o6-w2.5-lattice|--set kernel.order=6 --set kernel.width=2.5 --set particles.masses=lattice"
  "o2-w1.5|--set kernel.order=2 --set kernel.width=1.5"
  "o2-w2.5|--set kernel.order=2 --set kernel.width=2.5"
  "gauss-o2-w1.5-verlet|--set kernel.type=gaussian --set time.scheme=verlet"
)
cases=(
  "vortex|$root/experiments/demo.yaml|5.0"
  "dipole|$here/dipole.yaml|4.0"
  "tight|$here/dipole_tight.yaml|4.0"
)
for c in "${cases[@]}"; do
  IFS='|' read -r cname cscen T <<< "$c"
  for s in "${settings[@]}"; do
    name=${s%%|*}
    read -r -a extra <<< "${s#*|}"
    echo "longhorizon: $cname $name" >&2
    # the diagnostics (every 10 steps) hold the quality series; the grid its last frame
    # (a setting a flow refuses, e.g. interpolated masses that would be negative, is left
    # out of its table, saying so)
    run_to "$cname-$name" "$cscen" "$T" "$out/longhorizon" "${extra[@]}" \
      --set diagnostics.quality=true --set output.trajectories=false \
      --set output.every_steps=100000 || echo "longhorizon: $cname $name refused" >&2
  done
done
"$SPHSWE" analyze "$out"/longhorizon/vortex-* --reference analytic --format csv \
  > "$out/longhorizon-vortex.csv"
ref="$out/longhorizon-dipole-reference.nc"
"$PY" "$here/spectral.py" "$out/longhorizon/dipole-default" -o "$ref" --n 128 >/dev/null
"$SPHSWE" analyze "$out"/longhorizon/dipole-* --reference "$ref" --format csv \
  > "$out/longhorizon-dipole.csv"
"$SPHSWE" analyze "$out"/longhorizon/tight-* --format csv > "$out/longhorizon-tight.csv"
echo "$out/longhorizon-vortex.csv $out/longhorizon-dipole.csv $out/longhorizon-tight.csv"

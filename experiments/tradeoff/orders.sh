#!/usr/bin/env bash
# Kernel order x width x evaluation x composition on the balanced vortex, against the
# spectral reference: experiments/tradeoff/orders.sh OUT. Writes OUT/orders.csv.
# (COUNTS overrides the particle counts, default "4096 16384".) The direct order-4 run
# takes the step of the default (a CFL number scaled by the support: 0.25 x 6/10).
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: orders.sh OUT}
mkdir -p "$out/orders"
scen=$here/vortex.yaml
T=1.6666666666666667

# name: settings (widths and supports in mean spacings)
settings=(
  "o2-w1.5-direct|"
  "o4-w2-direct|--set kernel.order=4 --set kernel.width=2 --set kernel.support=10 --set time.cfl=0.15"
  "o4-w2-spectral|--set kernel.type=periodic_gaussian --set kernel.order=4 --set kernel.width=2 --set kernel.tolerance=1e-6"
  "o4-w2-spectral-bm4|--set kernel.type=periodic_gaussian --set kernel.order=4 --set kernel.width=2 --set kernel.tolerance=1e-6 --set time.scheme=blanes_moan4"
  "o6-w2.5-spectral-bm4|--set kernel.type=periodic_gaussian --set kernel.order=6 --set kernel.width=2.5 --set kernel.tolerance=1e-6 --set time.scheme=blanes_moan4"
)
for n in ${COUNTS:-4096 16384}; do
  for s in "${settings[@]}"; do
    name=${s%%|*}
    read -r -a extra <<< "${s#*|}"
    echo "orders: N=$n $name" >&2
    run_to "n$n-$name" "$scen" "$T" "$out/orders" --set particles.count="$n" "${extra[@]}"
  done
done
first=$(ls -d "$out"/orders/*/ | head -n 1)
"$PY" "$here/spectral.py" "$first" -o "$out/orders-reference.nc" --n 64 >/dev/null
"$SPHSWE" analyze "$out"/orders/* --reference "$out/orders-reference.nc" --format csv \
  > "$out/orders.csv"
echo "$out/orders.csv"

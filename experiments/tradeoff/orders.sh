#!/usr/bin/env bash
# Kernel order x width x masses x evaluation x composition on the balanced vortex, against
# the spectral reference (128 x 128): experiments/tradeoff/orders.sh OUT. Writes
# OUT/orders.csv (docs/model.md §9). COUNTS overrides the particle counts (default
# "4096 16384"); the default setting also runs at 65,536 unless COUNTS is given. Every run
# takes the default's step; the direct order-4 run a CFL number scaled by its support
# (0.25 x 6/10).
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: orders.sh OUT}
mkdir -p "$out/orders"
scen=$here/vortex.yaml
T=1.6666666666666667
pg="--set kernel.type=periodic_gaussian"

# name: settings (widths and supports in mean spacings); "default" is sphswe's default
# (periodic_gaussian of order 8, width 3.5, lattice masses, blanes_moan4)
settings=(
  "default|"
  "o8-w4-lattice|--set kernel.width=4"
  "o6-w3-interpolate|--set kernel.order=6 --set kernel.width=3 --set particles.masses=interpolate"
  "o8-w3.5-verlet|--set time.scheme=verlet"
  "o8-w3.5-yoshida4|--set time.scheme=yoshida4"
  "o8-w3.5-bm4nystrom|--set time.scheme=blanes_moan4_nystrom"
  "o6-w2.5-bm4|--set kernel.order=6 --set kernel.width=2.5"
  "o4-w2-bm4|--set kernel.order=4 --set kernel.width=2"
  "o4-w2-verlet|--set kernel.order=4 --set kernel.width=2 --set time.scheme=verlet"
  "gauss-o4-w2-direct-verlet|--set kernel.type=gaussian --set kernel.order=4 --set kernel.width=2 --set kernel.support=10 --set time.cfl=0.15 --set time.scheme=verlet"
  "gauss-o2-w1.5-direct-verlet|--set kernel.type=gaussian --set time.scheme=verlet"
)
counts=${COUNTS:-4096 16384 65536}
for n in $counts; do
  for s in "${settings[@]}"; do
    name=${s%%|*}
    read -r -a extra <<< "${s#*|}"
    [ "$n" -gt 20000 ] && [ "$name" != default ] && continue
    echo "orders: N=$n $name" >&2
    [[ "$name" == gauss-* ]] && base=() || read -r -a base <<< "$pg"
    run_to "n$n-$name" "$scen" "$T" "$out/orders" --set particles.count="$n" \
      "${base[@]}" "${extra[@]}"
  done
done
# one reference per count: every run of a count ends at T with the same output times
for n in $counts; do
  "$PY" "$here/spectral.py" "$out/orders/n$n-default" -o "$out/orders-reference-$n.nc" \
    --n 128 >/dev/null
  "$SPHSWE" analyze "$out"/orders/n$n-* --reference "$out/orders-reference-$n.nc" \
    --format csv > "$out/orders-$n.csv"
done
"$PY" - "$out" $counts <<'PY'
import csv, sys
out, counts = sys.argv[1], sys.argv[2:]
rows, cols = [], []
for n in counts:
    with open(f"{out}/orders-{n}.csv") as f:
        for r in csv.DictReader(f):
            rows.append(r)
            cols += [c for c in r if c not in cols]
with open(f"{out}/orders.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=cols)
    w.writeheader()
    w.writerows(rows)
PY
echo "$out/orders.csv"
# the reference solver's own work-precision on the same case (against its 192 x 192 solve)
"$PY" "$here/reference_cost.py" "$out/orders/n16384-default" -o "$out/reference_cost.csv" \
  --n 16 24 32 48 64 96 --finest 192 >/dev/null
echo "$out/reference_cost.csv"

#!/usr/bin/env bash
# Noise control by remeshing (remesh.*; docs/model.md §11): what it buys and what it costs,
# with and without it, on three long flows of 16,384 particles:
#   vortex  the demo's gradient-wind vortex (experiments/demo.yaml) to 30/f0, against its
#           exact steady solution;
#   tight   experiments/tradeoff/dipole_tight.yaml to 24/f0, against the pseudo-spectral
#           solver (128 x 128);
#   shear   experiments/tradeoff/shear.yaml to 48/f0, through the roll-up, against it too.
# Each with one tracer loop, for what a remesh does to Kelvin's circulation. The settings:
# sphswe's defaults, and the narrow order-2 kernel whose noise rots these flows, each
# without remeshing and remeshed every 6/f0, 3/f0 and 1.5/f0 (masses 'auto': corrected for
# the default kernel, interpolated for the narrow one), and every 3/f0 with plain lattice
# masses. experiments/tradeoff/remesh.sh OUT writes OUT/remesh-{vortex,tight,shear}.csv
# and .json; remesh.py reads them.
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: remesh.sh OUT}
mkdir -p "$out/remesh"

settings=(
  "default|"
  "remesh6|--set remesh.every_time=1.0"
  "remesh3|--set remesh.every_time=0.5"
  "remesh1.5|--set remesh.every_time=0.25"
  "remesh3-lattice|--set remesh.every_time=0.5 --set remesh.masses=lattice"
  "o2-w1.5|--set kernel.order=2 --set kernel.width=1.5"
  "o2-w1.5-remesh3|--set kernel.order=2 --set kernel.width=1.5 --set remesh.every_time=0.5"
  "o2-w1.5-remesh1.5|--set kernel.order=2 --set kernel.width=1.5 --set remesh.every_time=0.25"
)
cases=(
  "vortex|$root/experiments/demo.yaml|5.0|[{kind: tracer, name: ring, radius: 0.15}]"
  "tight|$here/dipole_tight.yaml|4.0|[{kind: tracer, name: high, center: [0.4, 0.5], radius: 0.1}]"
  "shear|$here/shear.yaml|8.0|[{kind: tracer, name: layer, center: [0.5, 0.25], radius: 0.1}]"
)
for c in "${cases[@]}"; do
  IFS='|' read -r cname cscen T loop <<< "$c"
  for s in "${settings[@]}"; do
    name=${s%%|*}
    read -r -a extra <<< "${s#*|}"
    echo "remesh: $cname $name" >&2
    # (a remesh that cannot be made, e.g. an interpolated mass that would be negative,
    # stops its run as unstable; the tables say so)
    run_to "$cname-$name" "$cscen" "$T" "$out/remesh" "${extra[@]}" \
      --set "loops=$loop" --set output.trajectories=false \
      --set output.every_steps=100000 || echo "remesh: $cname $name stopped" >&2
  done
done
for cname in tight shear; do
  "$PY" "$here/spectral.py" "$out/remesh/$cname-default" --n 128 \
    -o "$out/remesh-$cname-reference.nc" >/dev/null
done
for cname in vortex tight shear; do
  ref=$([ "$cname" = vortex ] && echo analytic || echo "$out/remesh-$cname-reference.nc")
  for fmt in csv json; do
    "$SPHSWE" analyze "$out"/remesh/"$cname"-* --reference "$ref" --format "$fmt" \
      > "$out/remesh-$cname.$fmt" || true
  done
done
echo "$out/remesh-vortex.csv $out/remesh-tight.csv $out/remesh-shear.csv"

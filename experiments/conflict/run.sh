#!/usr/bin/env bash
# Reproduce the conflict table: four runs, then one `sphswe analyze` table.
# Usage: experiments/conflict/run.sh [OUTDIR] [extra sphswe run options...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-runs/conflict}"
shift || true
sphswe="${SPHSWE:-sphswe}"
mkdir -p "$out"
for momentum in 3.6 3.7; do
  "$sphswe" run "$here/conflict.yaml" -o "$out/m${momentum}_unequal" --overwrite -q \
    --set momentum="$momentum" "$@"
  "$sphswe" run "$here/conflict.yaml" -o "$out/m${momentum}_equal" --overwrite -q \
    --set momentum="$momentum" --set particles.masses=lattice "$@"
done
"$sphswe" analyze "$out"/m3.6_unequal "$out"/m3.7_unequal "$out"/m3.6_equal "$out"/m3.7_equal

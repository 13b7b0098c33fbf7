#!/usr/bin/env bash
# Reproduce the conflict table: four runs, then one `sphswe analyze` table.
# Usage: experiments/conflict/run.sh [OUTDIR] [extra sphswe run options...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-runs/conflict}"
shift || true
root="$(cd "$here/../.." && pwd)"
# the repository's environment (make demo builds it), else whatever sphswe is on PATH
if [ -n "${SPHSWE:-}" ]; then sphswe=$SPHSWE
elif [ -x "$root/.venv/bin/sphswe" ]; then sphswe=$root/.venv/bin/sphswe
elif command -v sphswe > /dev/null; then sphswe=sphswe
else echo "no sphswe: run 'make demo' first (or set SPHSWE)" >&2; exit 2; fi
mkdir -p "$out"
for momentum in 3.6 3.7; do
  "$sphswe" run "$here/conflict.yaml" -o "$out/m${momentum}_unequal" --overwrite -q \
    --set momentum="$momentum" "$@"
  "$sphswe" run "$here/conflict.yaml" -o "$out/m${momentum}_equal" --overwrite -q \
    --set momentum="$momentum" --set particles.masses=lattice "$@"
done
"$sphswe" analyze "$out"/m3.6_unequal "$out"/m3.7_unequal "$out"/m3.6_equal "$out"/m3.7_equal \
  --columns "momentum,particles.masses,status,loop0_max_rel_change,E_max_rel_change,H_max_rel_change"

#!/usr/bin/env bash
# Threads: the default vortex run with one and with two threads; same answer, less time.
# experiments/tradeoff/threads.sh OUT (after kernels.sh, whose reference it reuses).
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: threads.sh OUT}
mkdir -p "$out/threads"
T=1.6666666666666667
for t in 1 2; do
  dt=$(fit_dt "$here/vortex.yaml" "$T")
  "$SPHSWE" run "$here/vortex.yaml" -o "$out/threads/threads$t" -q --overwrite --threads "$t" \
    --set time.dt="$dt" --set time.steps=null --set time.t_end="$T" >/dev/null
done
"$SPHSWE" analyze "$out"/threads/* --reference "$out/vortex-reference.nc" --format csv \
  > "$out/threads.csv"
echo "$out/threads.csv"

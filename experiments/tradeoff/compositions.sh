#!/usr/bin/env bash
# Compositions x time step on a nonlinear rotating flow (the balanced vortex at ten times the
# amplitude, Rossby number 1), against a converged run: experiments/tradeoff/compositions.sh
# OUT. Writes OUT/compositions.csv (errors, energy errors, cost) and OUT/stability.csv (each
# composition's largest stable step on this lattice).
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: compositions.sh OUT}
mkdir -p "$out/compositions"
scen=$here/vortex.yaml
T=1.6666666666666667
flow=(--set particles.count="${COUNT:-4096}" --set initial.params.amplitude=-0.1)
schemes=(verlet yoshida4 blanes_moan4 blanes_moan4_nystrom rk4)

echo "scheme,largest_stable_dt,force_evaluations_per_step" > "$out/stability.csv"
for s in "${schemes[@]}"; do
  # the plan refuses an unstable step and names the largest stable one
  msg=$("$SPHSWE" validate "$scen" "${flow[@]}" --set time.scheme="$s" --set time.dt=1.0 \
        2>&1 >/dev/null || true)
  limit=$(sed -n 's/.*the largest stable dt for this scene is \([0-9.e+-]*\).*/\1/p' <<< "$msg")
  forces=$("$PY" -c "from sphswe_cli import core; print(core.SCHEMES['$s'].force_evaluations)")
  echo "$s,${limit:-nan},$forces" >> "$out/stability.csv"
done

# the reference: the optimised order-4 Nystrom scheme at 1/16 of the finest step below
run_to reference "$scen" "$T" "$out" "${flow[@]}" --set time.scheme=blanes_moan4_nystrom \
  --set time.cfl=0.005
for s in "${schemes[@]}"; do
  for cfl in 0.08 0.16 0.32 0.64 1.28; do
    if run_to "$s-cfl$cfl" "$scen" "$T" "$out/compositions" "${flow[@]}" \
         --set time.scheme="$s" --set time.cfl="$cfl" 2>/dev/null; then
      echo "compositions: $s cfl $cfl" >&2
    else
      echo "compositions: $s cfl $cfl refused or unstable" >&2
    fi
  done
done
"$SPHSWE" analyze "$out"/compositions/* --reference "$out/reference" --format csv \
  > "$out/compositions.csv"
echo "$out/compositions.csv"

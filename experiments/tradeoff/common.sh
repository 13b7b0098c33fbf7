# Shared by the tradeoff scripts: where sphswe is, and a run that ends exactly at T.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
SPHSWE=${SPHSWE:-$root/.venv/bin/sphswe}
PY=${PY:-$root/.venv/bin/python}
[ -x "$SPHSWE" ] || { echo "no $SPHSWE: run 'make demo' (or set SPHSWE)" >&2; exit 2; }

# the step the plan would take, shortened just enough that whole steps end at T
fit_dt() {  # fit_dt SCENARIO T [--set ...]
  local scen=$1 T=$2; shift 2
  "$SPHSWE" validate "$scen" --json "$@" | "$PY" -c \
    'import json, math, sys; T = float(sys.argv[1]); dt = json.load(sys.stdin)["plan"]["dt"]; print(repr(T / math.ceil(T / dt - 1e-9)))' "$T"
}

# run_to NAME SCENARIO T OUTDIR [--set ...]: run SCENARIO to exactly T into OUTDIR/NAME
run_to() {
  local name=$1 scen=$2 T=$3 out=$4; shift 4
  local dt
  dt=$(fit_dt "$scen" "$T" "$@")
  "$SPHSWE" run "$scen" -o "$out/$name" -q --overwrite "$@" \
    --set time.dt="$dt" --set time.steps=null --set time.t_end="$T" >/dev/null
}

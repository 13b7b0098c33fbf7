"""The predicted error beside the measured one on every case of `make tradeoff`.

    python experiments/tradeoff/predicted.py [RESULTS] [--docs docs/accuracy.md] [--csv OUT]

For each row of the short-horizon experiments' CSVs (kernels, orders, analytic,
compositions) the run's scenario is rebuilt from its settings, planned (nothing is run),
and its plan's ``accuracy.predicted_error`` set beside the run's measured depth error.
The compositions are measured against a converged run of the same particles, which
shares every error but the step's: there the prediction is its time term alone.
"""

import argparse
import csv
import math
import pathlib
import re
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from sphswe_cli.plan import make_plan  # noqa: E402
from sphswe_cli.scenario.resolve import load  # noqa: E402

T_VORTEX = 1.6666666666666667
#: experiment: (base scenario, end time, the settings every run of it adds)
EXPERIMENTS = {
    "kernels": (HERE / "vortex.yaml", T_VORTEX, []),
    "orders": (HERE / "vortex.yaml", T_VORTEX, []),
    "compositions": (
        HERE / "vortex.yaml",
        T_VORTEX,
        ["particles.count=4096", "initial.params.amplitude=-0.1"],
    ),
    "analytic": (None, 1.0, ["loops=[]", "diagnostics.quality=false"]),
}
ANALYTIC = {
    "wave": (ROOT / "experiments/inertia_gravity_wave.yaml", ["initial.params.amplitude=1e-5"]),
    "vortex": (ROOT / "experiments/demo.yaml", []),
}
#: the scenario keys a CSV row may carry
KEY = re.compile(r"^(kernel|particles|time|initial\.params|physics)\.")


def _settings(row):
    out = []
    for key, value in row.items():
        if not KEY.match(key) or value in ("", None) or key in ("time.dt",):
            continue
        out.append(f"{key}={value}")
    return out


def _fit(base, T, sets):
    """The settings with the run's own step: the plan's, shortened to end at T."""
    sc, params, _ = load(str(base), sets)
    dt = make_plan(sc, params).dt
    return sets + [
        f"time.dt={T / math.ceil(T / dt - 1e-9)!r}",
        "time.steps=null",
        f"time.t_end={T!r}",
    ]


def cases(results):
    """``(experiment, run, settings, base scenario, measured depth and velocity errors)``."""
    for name, (base, T, extra) in EXPERIMENTS.items():
        path = results / f"{name}.csv"
        if not path.exists():
            continue
        with open(path) as f:
            for row in csv.DictReader(f):
                run = pathlib.PurePath(row["run"]).name
                if not row.get("depth_err"):
                    continue
                b, more = base, []
                if name == "analytic":
                    b, more = ANALYTIC[run.split("-")[0]]
                sets = extra + more + _settings(row)
                m = re.match(r"n(\d+)-", run)
                if m and not any(s.startswith("particles.count=") for s in sets):
                    sets.append(f"particles.count={m.group(1)}")
                if name == "compositions":
                    sets = [s for s in sets if not s.startswith("time.cfl")]
                    sets += [f"time.dt={row['time.dt']}", "time.steps=null", f"time.t_end={T!r}"]
                elif row.get("time.dt"):
                    sets += [f"time.dt={row['time.dt']}", "time.steps=null", f"time.t_end={T!r}"]
                else:
                    sets = _fit(b, T, sets)
                velocity = float(row["velocity_err"]) if row.get("velocity_err") else math.nan
                yield name, run, sets, b, float(row["depth_err"]), velocity


def predicted(base, sets, only=None):
    """``(depth, its terms, velocity)`` predicted (``only``: one term of each)."""
    sc, params, _ = load(str(base), sets)
    plan = make_plan(sc, params, force=True)
    p = plan.accuracy.predicted_error
    d, v = p["depth"], p["velocity"] or {"total": math.nan, "terms": {}}
    if only:
        return d["terms"][only], d["terms"], v["terms"].get(only, math.nan)
    return d["total"], d["terms"], v["total"]


#: the analytic wave is the linear solution; the nonlinear flow departs from it by about
#: five times the amplitude at t = 1 (analytic.sh), an error of the reference the runs share
WAVE_REFERENCE = 5.0
BEGIN, END = "<!-- predicted:begin -->", "<!-- predicted:end -->"


def _reference_floor(name, run, sets):
    if name != "analytic" or not run.startswith("wave"):
        return 0.0
    amp = [float(s.split("=")[1]) for s in sets if s.startswith("initial.params.amplitude=")]
    return WAVE_REFERENCE * amp[-1] if amp else 0.0


def table(rows, worst):
    out = [
        BEGIN,
        "",
        "| experiment | run | predicted | measured | ratio | largest term |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        shown = f"{r['predicted']:.2g}" + (
            f" (+ reference {r['reference']:.1g})" if r["reference"] else ""
        )
        flag = " **(outside 3x)**" if not 1 / 3 <= r["ratio"] <= 3 else ""
        out.append(
            f"| {r['experiment']} | {r['run']} | {shown} | {r['measured']:.2g} | "
            f"{r['ratio']:.2f}{flag} | {r['dominant']} |"
        )
    inside = sum(1 / 3 <= r["ratio"] <= 3 for r in rows)
    vel = [r for r in rows if r["experiment"] != "analytic" or not r["run"].startswith("wave")]
    vel = [r for r in vel if r["velocity_ratio"] == r["velocity_ratio"]]
    vin = sum(1 / 3 <= r["velocity_ratio"] <= 3 for r in vel)
    out += [
        "",
        f"{inside} of {len(rows)} cases within a factor 3; the worst is {worst['experiment']} "
        f"{worst['run']} (predicted / measured = {worst['ratio']:.3g}). Generated by "
        "`python experiments/tradeoff/predicted.py --docs docs/accuracy.md` from "
        "experiments/tradeoff/results/*.csv.",
        "",
        f"The velocity's prediction (not an acceptance measure yet) is within a factor 3 on "
        f"{vin} of {len(vel)} of the same cases (the wave's velocity reference shares the "
        "depth's linearisation error and is left out); "
        "experiments/tradeoff/results/predicted.csv has both, case by case.",
        "",
        END,
    ]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", default=str(HERE / "results"))
    ap.add_argument("--csv", help="write the table as CSV here")
    ap.add_argument("--docs", help="replace the table between its markers in this Markdown file")
    args = ap.parse_args(argv)
    rows = []
    for name, run, sets, base, measured, velocity in cases(pathlib.Path(args.results)):
        only = "time" if name == "compositions" else None
        p, terms, pv = predicted(base, sets, only)
        ref = _reference_floor(name, run, sets)
        both = math.hypot(p, ref)
        ratio = both / measured if measured > 0 else math.inf
        big = "time" if only else max(terms, key=terms.get)
        rows.append(
            dict(
                experiment=name,
                run=run,
                predicted=p,
                reference=ref,
                measured=measured,
                ratio=ratio,
                dominant=big,
                velocity_predicted=pv,
                velocity_measured=velocity,
                velocity_ratio=pv / velocity if velocity > 0 else math.nan,
                **{f"term_{k}": v for k, v in terms.items()},
            )
        )
        print(
            f"{name:12s} {run:42s} pred {both:9.3g} meas {measured:9.3g} ratio {ratio:7.3g}  "
            + " ".join(f"{k[:4]}={v:.2g}" for k, v in terms.items()),
            flush=True,
        )
    worst = max(rows, key=lambda r: abs(math.log(r["ratio"])))
    print(f"worst: {worst['experiment']} {worst['run']} ratio {worst['ratio']:.3g}")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.docs:
        doc = pathlib.Path(args.docs)
        text = doc.read_text()
        if BEGIN not in text or END not in text:
            raise SystemExit(f"{doc}: no {BEGIN} ... {END} markers")
        head, rest = text.split(BEGIN, 1)
        doc.write_text(head + table(rows, worst) + rest.split(END, 1)[1])
    return 0


if __name__ == "__main__":
    sys.exit(main())

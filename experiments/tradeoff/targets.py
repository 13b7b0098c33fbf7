"""Does ``--target-error`` choose a run that reaches the target, and cheaply?

    python experiments/tradeoff/targets.py OUT [--docs docs/accuracy.md]

For three scenes (the tradeoff vortex, the analytic inertia-gravity wave and the random
balanced preset) it measures a front of settings (particle count x kernel x composition),
then for each target (1e-3, 1e-4) asks ``sphswe validate --target-error`` for its choice
and runs it. Every run ends exactly at the scene's T (its step shortened to divide T), so
one reference serves them all: the exact solution for the wave, the pseudo-spectral
solver (spectral.py, 128 x 128) for the others. All runs are measured in this one
process, one after another, with the same threads. Writes OUT/targets.csv, and with
``--docs`` the table between the ``<!-- targets:begin -->`` markers (checked before any run);
``--docs-only`` writes that table from an earlier run's OUT/targets.csv without running.
"""

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SPHSWE = str(ROOT / ".venv" / "bin" / "sphswe")
PY = sys.executable
TARGETS = (1e-3, 1e-4)
BEGIN, END = "<!-- targets:begin -->", "<!-- targets:end -->"

#: scene: (scenario, T, settings every run adds, reference)
SCENES = {
    "vortex": (HERE / "vortex.yaml", 1.6666666666666667, [], "spectral"),
    "wave": (
        ROOT / "experiments" / "inertia_gravity_wave.yaml",
        1.0,
        ["initial.params.amplitude=1e-5", "loops=[]", "diagnostics.quality=false"],
        "analytic",
    ),
    "random": (ROOT / "experiments" / "random_balanced.yaml", 2.0, [], "spectral"),
}
#: the front's settings: name and --set list (the count is added)
FRONT = (
    ("default", []),
    ("o6-w2.5", ["kernel.type=periodic_gaussian", "kernel.order=6", "kernel.width=2.5"]),
    ("o4-w2", ["kernel.type=periodic_gaussian", "kernel.order=4", "kernel.width=2"]),
    ("gauss-w1.5-direct", ["kernel.type=gaussian"]),
    ("default-verlet", ["time.scheme=verlet"]),
)
#: scenes that mix their particles within the run: the front remeshed too, every 0.25 (about
#: what the search chooses for the random balanced flow)
REMESHED = {"random"}
REMESH = ["remesh.every_time=0.25", "output.trajectories=false"]
COUNTS = (4096, 16384, 65536)
#: front points skipped: too slow for what they would show
SKIP = {("gauss-w1.5-direct", 65536), ("default-verlet", 65536), ("o4-w2", 65536)}
#: the keys of a choice that become --set options
KEYS = (
    "particles.count",
    "kernel.type",
    "kernel.order",
    "kernel.width",
    "kernel.support",
    "kernel.tolerance",
    "time.scheme",
    "time.cfl",
    "precision",
    "remesh.every_time",
    "remesh.masses",
    "output.trajectories",
)


def sets(items):
    return [a for s in items for a in ("--set", s)]


def validate(scen, items):
    out = subprocess.run(
        [SPHSWE, "validate", str(scen), "--json", *sets(items)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)


def run_to(name, scen, T, out, items):
    """Run to exactly T; returns the wall seconds (the whole ``sphswe run``)."""
    dt = validate(scen, items)["plan"]["dt"]
    dt = T / math.ceil(T / dt - 1e-9)
    args = [SPHSWE, "run", str(scen), "-o", str(out / name), "-q", "--overwrite", *sets(items)]
    args += sets([f"time.dt={dt!r}", "time.steps=null", f"time.t_end={T!r}"])
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - t0


def measure(run, reference):
    out = subprocess.run(
        [SPHSWE, "analyze", str(run), "--reference", str(reference), "--format", "json"],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)["runs"][0]["error"]["depth"]["rel_l2"]


def choice_settings(choice):
    s = choice["chosen"]["settings"]
    return [f"{k}={s[k]}" for k in KEYS if s.get(k) is not None]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--docs")
    ap.add_argument("--docs-only", action="store_true", help="the table from OUT/targets.csv")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    if args.docs:
        doc = pathlib.Path(args.docs)
        if not doc.is_file() or BEGIN not in doc.read_text() or END not in doc.read_text():
            sys.exit(f"targets: {doc} is not a file with the {BEGIN} and {END} markers")
    if args.docs_only:
        if not args.docs:
            sys.exit("targets: --docs-only needs --docs")
        with open(out / "targets.csv", newline="") as f:
            table = [_parsed(r) for r in csv.DictReader(f)]
        write_docs(table, doc)
        return 0
    rows, table = [], []
    for scene, (scen, T, extra, ref_kind) in SCENES.items():
        d = out / scene
        d.mkdir(parents=True, exist_ok=True)
        base = extra + [f"time.t_end={T!r}", "time.steps=null"]
        points = []
        front = list(FRONT)
        if scene in REMESHED:
            front += [(f"{n}-remesh", items + REMESH) for n, items in FRONT]
        for name, items in front:
            for n in COUNTS:
                if (name.removesuffix("-remesh"), n) in SKIP:
                    continue
                run = f"{name}-n{n}"
                print(f"targets: {scene} {run}", file=sys.stderr, flush=True)
                wall = run_to(run, scen, T, d, base + items + [f"particles.count={n}"])
                points.append({"run": run, "wall": wall})
        chosen = []
        for target in TARGETS:
            doc = validate(
                scen, base + ["particles.count=null", f"accuracy.target_error={target!r}"]
            )
            c = doc["scenario"]["accuracy"]["choice"]
            run = f"target-{target:g}"
            print(f"targets: {scene} {run}: {choice_settings(c)}", file=sys.stderr, flush=True)
            wall = run_to(run, scen, T, d, base + choice_settings(c))
            chosen.append({"run": run, "wall": wall, "target": target, "choice": c})
        if ref_kind == "analytic":
            reference = "analytic"
        else:
            reference = out / f"{scene}-reference.nc"
            first = d / points[0]["run"]
            subprocess.run(
                [PY, str(HERE / "spectral.py"), str(first), "-o", str(reference), "--n", "128"],
                check=True,
                capture_output=True,
            )
        for p in points + chosen:
            p["error"] = measure(d / p["run"], reference)
            rows.append({"scene": scene, **{k: v for k, v in p.items() if k != "choice"}})
        for c in chosen:
            front = [p for p in points + chosen if p["error"] <= c["target"]]
            cheapest = min(front, key=lambda p: p["wall"]) if front else None
            table.append(
                {
                    "scene": scene,
                    "target": c["target"],
                    "chosen": ", ".join(choice_settings(c["choice"])),
                    "predicted": c["choice"]["chosen"]["predicted_error"],
                    "measured": c["error"],
                    "error_ratio": c["error"] / c["target"],
                    "wall": c["wall"],
                    "cheapest": cheapest["run"] if cheapest else None,
                    "cheapest_wall": cheapest["wall"] if cheapest else None,
                    "cheapest_error": cheapest["error"] if cheapest else None,
                    "wall_ratio": c["wall"] / cheapest["wall"] if cheapest else None,
                }
            )
            print(json.dumps(table[-1]), file=sys.stderr, flush=True)
    with open(out / "targets-front.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["scene", "run", "wall", "error", "target"])
        w.writeheader()
        w.writerows(rows)
    with open(out / "targets.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    if args.docs:
        write_docs(table, doc)
    return 0


def _parsed(row):
    """A row of targets.csv with its numbers back as numbers (empty: None)."""
    numbers = {"target", "predicted", "measured", "error_ratio", "wall", "cheapest_wall"}
    numbers |= {"cheapest_error", "wall_ratio"}
    return {k: (float(v) if v else None) if k in numbers else (v or None) for k, v in row.items()}


def write_docs(table, doc):
    """The table between the markers of ``doc``."""
    lines = [
        BEGIN,
        "",
        "| scene | target | chosen | predicted | measured | measured / target | wall (s) "
        "| cheapest front point meeting the target | its wall (s) | wall ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        cheap = (
            f"{r['cheapest']} ({r['cheapest_error']:.2g}) | {r['cheapest_wall']:.3g} | "
            f"{r['wall_ratio']:.2f}"
            if r["cheapest"]
            else "none | | "
        )
        lines.append(
            f"| {r['scene']} | {r['target']:g} | {r['chosen']} | {r['predicted']:.2g} | "
            f"{r['measured']:.2g} | {r['error_ratio']:.2f} | {r['wall']:.3g} | {cheap} |"
        )
    lines += [
        "",
        "Generated by `python experiments/tradeoff/targets.py OUT --docs docs/accuracy.md` "
        "(every run in one process, 2 threads); the front is "
        + ", ".join(n for n, _ in FRONT)
        + " at "
        + ", ".join(f"{n:,}" for n in COUNTS)
        + " particles (the random balanced flow's also remeshed every 0.25: "
        "`-remesh`), and the chosen runs themselves.",
        "",
        END,
    ]
    text = doc.read_text()
    head, rest = text.split(BEGIN, 1)
    doc.write_text(head + "\n".join(lines) + rest.split(END, 1)[1])


if __name__ == "__main__":
    sys.exit(main())

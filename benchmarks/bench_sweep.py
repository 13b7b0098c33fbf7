"""What a sweep of many short runs costs beyond the runs: ``make bench-sweep``.

A sweep of ``--runs`` (default 1,000) runs of a 256-particle scenario (100 steps) on
``sphswe sweep --workers 2`` (a LocalCluster on this machine), timed from the command's
start to its end. Each run's share of the two workers' time is split, from the times the
summary records per run (``sweep.seconds``), into what ``sphswe run`` would spend on it in
a warm process (its planning, and the run: building the particles, the steps, the files,
the checks) and the sweep's overhead: the run's analyze report, and the rest (the
scheduler, the transfers, the workers' start, the client and the summary)::

    overhead = wall * workers / runs - mean(plan + run)

The runs' own wall time is also given as their files give it (``wall_time_s``, from the
particles' build to the files' close). For comparison, ``--process-runs`` runs of the
same scenario as ``sphswe run`` processes, one after another: what each process pays beyond
its run (the interpreter, the imports, loading the compiled core) is what a sweep of one
process per run would pay (sphswe's sweeps did that until 2026-12). The results go to
``benchmarks/sweep_results.json`` and, with ``--docs``, between the ``<!-- sweepbench:begin
-->`` and ``<!-- sweepbench:end -->`` markers of that page.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BASE = """\
particles:
  count: 256
initial:
  preset: inertia_gravity_wave
time:
  steps: 100
output:
  every_steps: 50
diagnostics:
  every_steps: 10
"""

BEGIN, END = "<!-- sweepbench:begin -->", "<!-- sweepbench:end -->"


def sweep_file(runs):
    """A grid of ``runs`` points (``physics.f0`` by ``physics.c0``)."""
    a = max(1, int(round(runs**0.5)))
    while runs % a:
        a -= 1
    b = runs // a
    f0 = [round(0.5 + 1.5 * i / max(a - 1, 1), 6) for i in range(a)]
    c0 = [round(0.8 + 0.4 * j / max(b - 1, 1), 6) for j in range(b)]
    return (
        "base: base.yaml\ngrid:\n  product:\n"
        f"    physics.f0: {json.dumps(f0)}\n    physics.c0: {json.dumps(c0)}\n"
        'name: "f0={physics.f0}_c0={physics.c0}"\n'
    )


def sphswe(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", *map(str, args)],
        capture_output=True,
        text=True,
        **kw,
    )


def measure_sweep(work, runs, workers):
    (work / "base.yaml").write_text(BASE)
    (work / "sweep.yaml").write_text(sweep_file(runs))
    t0 = time.perf_counter()
    res = sphswe("sweep", work / "sweep.yaml", "-o", work / "OUT", "--workers", workers)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        sys.exit(f"the sweep failed ({res.returncode}): {res.stderr[-2000:]}")
    summary = json.loads((work / "OUT" / "summary.json").read_text())
    walls = [r["cost"]["wall_seconds"] for r in summary["runs"]]
    assert len(walls) == runs and not summary["failures"], "runs missing from the summary"

    def mean(part):
        return sum(r["sweep"]["seconds"][part] for r in summary["runs"]) / runs

    run_mean = sum(walls) / len(walls)
    share = wall * workers / runs
    own = mean("plan") + mean("run")
    return {
        "runs": runs,
        "workers": workers,
        "wall_s": wall,
        "runs_per_s": runs / wall,
        "run_wall_mean_s": run_mean,
        "plan_mean_s": mean("plan"),
        "run_mean_s": mean("run"),
        "report_mean_s": mean("report"),
        "share_per_run_s": share,
        "overhead_per_run_s": share - own,
        "scheduler_per_run_s": share - own - mean("report"),
        "progress_last": [ln for ln in res.stderr.splitlines() if "sweep " in ln][-1],
    }


def measure_processes(work, count):
    (work / "base.yaml").write_text(BASE)
    sphswe("run", work / "base.yaml", "-o", work / "P-warm", "-q")  # numba's cache filled
    spent, walls = [], []
    for i in range(count):
        t0 = time.perf_counter()
        res = sphswe("run", work / "base.yaml", "-o", work / f"P{i}", "-q", "--threads", 1)
        spent.append(time.perf_counter() - t0)
        if res.returncode != 0:
            sys.exit(f"sphswe run failed: {res.stderr[-2000:]}")
        out = sphswe("analyze", work / f"P{i}", "--format", "json")
        walls.append(json.loads(out.stdout)["runs"][0]["cost"]["wall_seconds"])
    process_mean = sum(spent) / count
    run_mean = sum(walls) / count
    return {
        "processes": count,
        "process_wall_mean_s": process_mean,
        "run_wall_mean_s": run_mean,
        "overhead_per_process_s": process_mean - run_mean,
    }


def table(res):
    s, p = res["sweep"], res["processes"]
    return "\n".join(
        [
            f"Measured {res['date']} on {res['machine']} (`make bench-sweep`: "
            f"`python benchmarks/bench_sweep.py --runs {s['runs']} --workers {s['workers']}`).",
            "",
            f"| mean per run of {s['runs']} | seconds |",
            "|---|---|",
            f"| its share of the sweep ({s['wall_s']:.0f} s x {s['workers']} workers / "
            f"{s['runs']} runs) | {s['share_per_run_s']:.3f} |",
            f"| what `sphswe run` spends on it: planning | {s['plan_mean_s']:.3f} |",
            f"| ... and the run (build, steps, files; the files' `wall_time_s`: "
            f"{s['run_wall_mean_s']:.3f}) | {s['run_mean_s']:.3f} |",
            f"| **the sweep's overhead** | **{s['overhead_per_run_s']:.3f}** |",
            f"| ... of which the run's analyze report | {s['report_mean_s']:.3f} |",
            f"| ... and the scheduler, transfers, workers' start, summary | "
            f"{s['scheduler_per_run_s']:.3f} |",
            f"| a `sphswe run` process's own overhead (interpreter, imports, loading the "
            f"compiled core; mean of {p['processes']}) | {p['overhead_per_process_s']:.3f} |",
            "",
            f"The sweep ran {s['runs_per_s']:.2f} runs per second on {s['workers']} workers. "
            f"Its overhead per run, {s['overhead_per_run_s']:.3f} s, is "
            f"{s['overhead_per_run_s'] / s['run_wall_mean_s']:.2f} of the runs' own mean wall "
            f"time ({s['run_wall_mean_s']:.3f} s). One process per run would add "
            f"{p['overhead_per_process_s']:.2f} s to each: the sweep runs many runs in each "
            "worker's process instead, and plans each run once, in the workers.",
        ]
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--process-runs", type=int, default=10)
    ap.add_argument("--output", default="benchmarks/sweep_results.json")
    ap.add_argument("--docs", default=None, help="page whose sweepbench markers to rewrite")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sphswe-sweepbench-") as tmp:
        work = Path(tmp)
        procs = (
            measure_processes(work / "proc", args.process_runs)
            if (work / "proc").mkdir() is None
            else None
        )
        sweep = measure_sweep(work, args.runs, args.workers)
    res = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores",
        "sweep": sweep,
        "processes": procs,
    }
    Path(args.output).write_text(json.dumps(res, indent=2) + "\n")
    text = table(res)
    print(text)
    if args.docs:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "experiments" / "tradeoff"))
        import markers

        markers.rewrite(args.docs, BEGIN, END, text)


if __name__ == "__main__":
    main()

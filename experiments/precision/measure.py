"""What ``precision: float32`` costs in accuracy and gains in speed (``make precision``).

Runs, for each precision, the demo's balanced vortex (Gaussian kernel, 16k particles, exact
solution known) through ``sphswe run`` and ``sphswe analyze --reference analytic`` at the
default time step and at an eighth of it, and reads from the analysis: the energy error
``max |E/E0 - 1|``, the circulation error of the tracer loop (trapezoidal form), the
solution errors of depth and velocity against the exact solution, and the core's
particle-steps per second. Then, with the core alone, reversibility: 200 Störmer–Verlet
steps of a swirling jittered lattice, velocities flipped, 200 steps back, and the largest
distance from the start in mean spacings.

The energy and circulation errors of a splitting scheme fall like ``dt**2`` until rounding
stops them: the eighth step shows where that floor lies for each precision.

Writes a Markdown table to ``experiments/precision/results.md`` and, with ``--readme``,
between the ``<!-- precision:begin -->`` and ``<!-- precision:end -->`` markers of the
README. About 70 s on two cores.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "experiments" / "demo.yaml"
PRECISIONS = ("float64", "float32")
CFL = 0.25  # the default


def sphswe(*args):
    out = subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", *map(str, args)], capture_output=True, text=True
    )
    if out.returncode != 0:
        raise SystemExit(f"sphswe {' '.join(map(str, args))} failed:\n{out.stderr}")
    return out.stdout


def run_case(directory, precision, dt_factor):
    run = Path(directory) / f"{precision}-{dt_factor:g}"
    sphswe(
        "run",
        SCENARIO,
        "-o",
        run,
        "-q",
        "--threads",
        1,
        "--set",
        f"precision={precision}",
        "--set",
        f"time.cfl={CFL * dt_factor}",
        "--set",
        "output.trajectories=false",
    )
    r = json.loads(sphswe("analyze", run, "--reference", "analytic", "--format", "json"))["runs"][0]
    return {
        "precision": precision,
        "dt_factor": dt_factor,
        "steps": r["cost"]["steps"],
        "particles": r["cost"]["particles"],
        "energy": r["energy"]["E"]["max_rel_change"],
        "circulation": r["circulation"][0]["trapezoid"]["max_rel_change"],
        "depth_error": r["error"]["depth"]["rel_l2"],
        "velocity_error": r["error"]["velocity"]["rel_l2"],
        "rate": r["cost"]["particle_steps_per_second"],
    }


def reversibility(precision, steps=200):
    from sphswe_cli import core

    nx = ny = 40
    Lx, Ly = core.hex_box(nx, ny, 1.0)
    rng = np.random.default_rng(4)
    pos = core.hex_lattice(nx, ny, Lx, Ly)
    spacing = core.mean_spacing(pos.shape[0], Lx, Ly)
    pos = pos + 0.2 * spacing * rng.uniform(-1, 1, pos.shape)
    x, y = pos[:, 0] / Lx * 2 * np.pi, pos[:, 1] / Ly * 2 * np.pi
    vel = 0.3 * np.column_stack([np.sin(x) * np.cos(y), -np.cos(x) * np.sin(y)])
    kernel = core.make_kernel("wendland_c2", 2.5 * spacing)
    model = core.Model(Lx=Lx, Ly=Ly, kernel=kernel, c0=1.0, f0=0.8)
    state = core.State.from_arrays(
        pos, vel, np.full(pos.shape[0], Lx * Ly / pos.shape[0]), box=(Lx, Ly)
    ).astype(precision, box=(Lx, Ly))
    start = state.positions().astype(np.float64)
    dt = 0.1 * spacing
    core.Stepper(model, state, dt=dt).step(steps)
    state.u *= -1
    state.v *= -1
    core.Stepper(model.with_f0(-model.f0), state, dt=dt).step(steps)
    d = state.positions().astype(np.float64) - start
    d -= np.array([Lx, Ly]) * np.round(d / np.array([Lx, Ly]))
    return float(np.abs(d).max() / spacing)


def table(cases, rev):
    rows = [
        "| precision | dt | energy error max \\|E/E0 - 1\\| | circulation error | "
        "depth error (rel. L2) | velocity error (rel. L2) | particle-steps/s |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in cases:
        dt = "default" if c["dt_factor"] == 1 else f"default x {c['dt_factor']:g}"
        rows.append(
            f"| {c['precision']} | {dt} ({c['steps']} steps) | {c['energy']:.1e} | "
            f"{c['circulation']:.1e} | {c['depth_error']:.2e} | "
            f"{c['velocity_error']:.2e} | {c['rate']:.3g} |"
        )
    n = cases[0]["particles"]
    rows += [
        "",
        "Reversibility (200 steps forward, velocities and f0 flipped, 200 back; "
        "largest distance from the start, in mean spacings): "
        + ", ".join(f"{p} {rev[p]:.1e}" for p in PRECISIONS)
        + ".",
        "",
        f"The demo's vortex ({n:,} particles, Gaussian kernel at 6 spacings, 1 thread "
        f"per run on {_cpus()} CPUs); `python experiments/precision/measure.py`, "
        f"{time.strftime('%Y-%m-%d')}.",
    ]
    return "\n".join(rows)


def _cpus():
    import os

    return os.cpu_count()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=str(ROOT / "experiments" / "precision" / "results.md"))
    ap.add_argument("--readme", default=None)
    args = ap.parse_args(argv)
    cases = []
    with tempfile.TemporaryDirectory() as d:
        for dt_factor in (1, 0.125):
            for p in PRECISIONS:
                cases.append(run_case(d, p, dt_factor))
                print(cases[-1], file=sys.stderr)
    rev = {p: reversibility(p) for p in PRECISIONS}
    text = table(cases, rev)
    print(text)
    Path(args.output).write_text(text + "\n")
    Path(args.output).with_suffix(".json").write_text(
        json.dumps({"cases": cases, "reversibility": rev}, indent=2) + "\n"
    )
    if args.readme:
        path = Path(args.readme)
        s = path.read_text()
        begin, end = "<!-- precision:begin -->", "<!-- precision:end -->"
        if begin in s and end in s:
            head, rest = s.split(begin, 1)
            _, tail = rest.split(end, 1)
            path.write_text(head + begin + "\n" + text + "\n" + end + tail)


if __name__ == "__main__":
    main()

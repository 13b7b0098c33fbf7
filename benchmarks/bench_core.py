"""Benchmark of the numerical core (``make bench``).

Measures, for the issue-2 configuration (Wendland C2, support 2.5 mean spacings, about 19
neighbours, momentum (3.6), Störmer–Verlet, float64, jittered hexagonal lattice):

* particle-steps per second for N = 1e4, 1e5, 1e6 with 1 and 2 threads (median of blocks),
  against the reference loop run alternately;
* the pair throughput of every kernel, momentum form and rotation against Wendland C2;
* the gathers at points (grad h, the grid's fields) beside the particle gather;
* ``precision: float32`` against float64 at N = 1e5 and 1e6, alternately;
* the same step written with NumPy and SciPy's cKDTree, the baseline the core must beat;
* the spectral engine (a periodic Gaussian by NUFFTs) at each size and tolerances 1e-4, 1e-6
  and 1e-10, against the direct Wendland C2 step, and against the kernel's width beside the
  direct Gaussian of the same width;
* peak memory per particle: the resident-set high-water mark of 20 steps and a diagnostic
  at N = 1e6, less the resident set before the scene was built, over N (the high-water mark
  is reset after building, so the temporaries of the set-up do not count);
* start-up: import, compile or load and first step of a small scene, with a cold and a warm
  numba cache, each in a fresh process;
* the run overhead: a ``sphswe run`` of 1e5 particles and 100 steps at the default output and
  diagnostic cadences, its wall time split into core, diagnostics, output and the rest.

Results go to ``benchmarks/results.json``, and the constants of the cost model that
``accuracy.target_error`` prices runs with (``sphswe_cli/cost.py``) to
``sphswe_cli/cost_model.json``; ``--readme`` rewrites the table between the
``<!-- bench:begin -->`` and ``<!-- bench:end -->`` markers of the README. ``--only spectral``
(or any comma-separated parts of :data:`SECTIONS`) measures those parts again and keeps the
others from the results file.
"""

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SUPPORT_SPACINGS = 2.5


def scene(
    n_target,
    seed=0,
    kernel="wendland_c2",
    momentum="3.6",
    f0=0.0,
    support=None,
    precision="float64",
    evaluation=None,
    tolerance=None,
):
    """A jittered hexagonal lattice of about ``n_target`` particles with a gentle flow;
    ``support`` in mean spacings (default: the benchmark's 2.5 for Wendland C2, else the
    kernel's default), the state in ``precision``; ``evaluation`` (default: spectral for a
    periodic kernel, else direct) and the spectral ``tolerance`` as in a scenario."""
    from sphswe_cli import core

    nx = int(round(math.sqrt(n_target / (math.sqrt(3) / 2))))
    nx += nx % 2
    ny = int(round(n_target / nx))
    ny += ny % 2
    Lx, Ly = core.hex_box(nx, ny, 1.0)
    pos = core.hex_lattice(nx, ny, Lx, Ly)
    n = pos.shape[0]
    rng = np.random.default_rng(seed)
    pos = pos + 0.05 * rng.standard_normal(pos.shape)
    vel = 0.05 * rng.standard_normal(pos.shape)
    if support is None:
        support = SUPPORT_SPACINGS if kernel == "wendland_c2" else core.DEFAULT_SUPPORT[kernel]
    k = core.make_kernel(kernel, support * core.mean_spacing(n, Lx, Ly))
    if evaluation is None:
        evaluation = "spectral" if k.periodic else "direct"
    model = core.Model(
        Lx=Lx,
        Ly=Ly,
        kernel=k,
        c0=1.0,
        f0=f0,
        momentum=momentum,
        evaluation=evaluation,
        tolerance=tolerance,
    )
    mass = np.full(n, Lx * Ly / n) * (1.0 + 0.1 * rng.uniform(-1, 1, n))
    state = core.State.from_arrays(pos, vel, mass, box=(Lx, Ly))
    if precision != "float64":
        state = state.astype(precision, box=(Lx, Ly))
    return model, state


def warm_stepper(n_target, **config):
    """A stepper on :func:`scene` after two steps (compiled, caches warm) and the seconds a
    step took after that: ``model, state, stepper, per_step``."""
    from sphswe_cli import core

    model, state = scene(n_target, **config)
    stepper = core.Stepper(model, state, dt=0.1 * core.mean_spacing(state.n, model.Lx, model.Ly))
    stepper.step(2)
    t0 = time.perf_counter()
    stepper.step(2)
    return model, state, stepper, (time.perf_counter() - t0) / 2


def core_rate(n_target, threads, seconds=3.0, **config):
    """Median particle-steps per second of the numba core (a scene of :func:`scene`)."""
    import numba

    numba.set_num_threads(threads)
    model, state, stepper, per_step = warm_stepper(n_target, **config)
    block = max(1, int(0.3 / per_step))
    rates = []
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end or len(rates) < 5:
        t0 = time.perf_counter()
        stepper.step(block)
        rates.append(block * state.n / (time.perf_counter() - t0))
    out = {
        "n": state.n,
        "threads": threads,
        "particle_steps_per_s": float(np.median(rates)),
        "blocks": len(rates),
        "steps_per_block": block,
    }
    if model.evaluation == "spectral":
        out["modes"] = list(model.spectral_modes(state.n).shape)
    else:
        out["mean_neighbours"] = neighbour_count(model, state)
    return out


def reference_script():
    """The reference pair loop's script: ``SPHSWE_REFERENCE_LOOP``, else a
    ``perf/reference_rate.py`` in a folder beside the repository; ``None`` when neither is
    there."""
    if "SPHSWE_REFERENCE_LOOP" in os.environ:
        path = Path(os.environ["SPHSWE_REFERENCE_LOOP"])
        return path if path.is_file() else None
    return next(iter(sorted(ROOT.parent.glob("*/perf/reference_rate.py"))), None)


def reference_rate(script, n_target, threads, seconds=3.0):
    """The reference loop's median particle-steps per second, in a fresh process."""
    out = subprocess.run(
        [sys.executable, str(script), str(n_target), str(threads), str(seconds)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def pysph_interpreter():
    """The Python named by ``PYSPH_PY`` (one with PySPH installed), or ``None``."""
    path = os.environ.get("PYSPH_PY")
    return path if path else None


def pysph_rate(python, n_target, threads, seconds=3.0, check=None):
    """PySPH's median particle-steps per second for the same step (``pysph_rate.py``), in
    a fresh process of ``python``; with ``check`` (a path) it also saves its first
    accelerations there."""
    cmd = [
        python,
        str(ROOT / "benchmarks" / "pysph_rate.py"),
        str(n_target),
        str(threads),
        str(seconds),
    ] + ([str(check)] if check else [])
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def check_pysph_agrees(python, n_target=4000):
    """Largest difference between PySPH's (3.6) accelerations and the core's on PySPH's own
    positions and masses, relative to the largest acceleration."""
    from sphswe_cli import core

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "check.npz"
        pysph_rate(python, n_target, 1, 0.1, check=path)
        data = np.load(path)
        Lx, Ly = float(data["Lx"]), float(data["Ly"])
        model = core.Model(
            Lx=Lx, Ly=Ly, kernel=core.make_kernel("wendland_c2", float(data["support"])), c0=1.0
        )
        pos = np.column_stack([data["x"], data["y"]])
        state = core.State.from_arrays(pos, np.zeros_like(pos), data["m"], box=(Lx, Ly))
        ax, ay = core.acceleration(model=model, state=state)
        scale = max(np.abs(ax).max(), np.abs(ay).max())
        return float(max(np.abs(ax - data["au"]).max(), np.abs(ay - data["av"]).max()) / scale)


def versus_reference(sizes, seconds, rounds=None):
    """Core, reference loop and (with ``PYSPH_PY``) PySPH alternately (reference, core,
    PySPH, reference, core, ...) at each size and thread count: medians of each and the
    ratios."""
    script = reference_script()
    python = pysph_interpreter()
    out = []
    for n in sizes:
        for threads in (1, 2):
            core_runs, ref_runs, pysph_runs = [], [], []
            for _ in range(rounds or ROUNDS):
                if script is not None:
                    ref_runs.append(reference_rate(script, n, threads, seconds))
                core_runs.append(core_rate(n, threads, seconds))
                if python is not None:
                    pysph_runs.append(pysph_rate(python, n, threads, seconds))
            c = core_runs[-1]
            row = {
                "n": c["n"],
                "threads": threads,
                "mean_neighbours": c["mean_neighbours"],
                "core": float(np.median([r["particle_steps_per_s"] for r in core_runs])),
            }
            if ref_runs:
                row["reference"] = float(np.median([r["median"] for r in ref_runs]))
                row["reference_n"] = ref_runs[-1]["n"]
                row["ratio"] = row["core"] / row["reference"]
            if pysph_runs:
                row["pysph"] = float(np.median([r["median"] for r in pysph_runs]))
                row["pysph_ratio"] = row["core"] / row["pysph"]
            print(
                f"N={row['n']} threads={threads}: core {row['core']:.3g}"
                + (
                    f", reference {row['reference']:.3g}, ratio {row['ratio']:.2f}"
                    if ref_runs
                    else " (no reference loop: ratio skipped)"
                )
                + (
                    f", PySPH {row['pysph']:.3g}, core / PySPH {row['pysph_ratio']:.1f}"
                    if pysph_runs
                    else ""
                ),
                file=sys.stderr,
            )
            out.append(row)
    return out, script is not None


#: every kernel (at its default support), both momentum forms, with and without rotation
VARIANTS = [
    dict(kernel=k, momentum=m, f0=f0)
    for k in ("wendland_c2", "wendland_c4", "cubic_spline", "gaussian", "imq")
    for m, f0 in (("3.6", 0.0), ("3.7", 0.0), ("3.6", 1.0))
]


#: how many times over the comparisons that run whole configurations (the reference loop,
#: the spectral engine) are timed, alternately, each configuration keeping its fastest round
#: (or the median, against the reference loop): two left the spectral step's ratio to
#: Wendland C2 scattering by up to 0.4 from one make bench to the next on two threads
ROUNDS = 3


def keep_fastest(best, key, r, rate="particle_steps_per_s"):
    """Keep ``r`` as ``best[key]`` unless a faster round is there already (other work on a
    shared machine only ever slows a run down)."""
    if key not in best or r[rate] > best[key][rate]:
        best[key] = r


def interleaved_rates(n_target, threads, configs, passes=16, block_seconds=0.25):
    """Particle-steps/s of several configurations (each a :func:`scene`), timed in turn a
    block of about ``block_seconds`` (8 steps at least) each, ``passes`` times over: each
    keeps its fastest block. On a shared machine, whose other work comes and goes over
    seconds and only ever slows a run down, neighbours in time see the same machine, and the
    fastest of many short blocks is what each configuration does undisturbed."""
    import numba

    numba.set_num_threads(threads)
    runs = []
    for config in configs:
        model, state, stepper, per_step = warm_stepper(n_target, **config)
        # (at least 8 steps: a block's first step after another configuration's pays for
        # caches that the other one emptied, which at 1e6 particles and two threads, 4 or
        # 5 steps a block, cost float32 / float64 from 1.37 down to 1.0-1.29)
        block = max(8, int(block_seconds / per_step))
        runs.append(
            {
                "stepper": stepper,
                "block": block,
                "n": state.n,
                "best": 0.0,
                "model": model,
                "state": state,
            }
        )
    for _ in range(passes):
        for r in runs:
            t0 = time.perf_counter()
            r["stepper"].step(r["block"])
            r["best"] = max(r["best"], r["block"] * r["n"] / (time.perf_counter() - t0))
    # (counted at the end, as core_rate counts them: the jittered lattice's count drifts by
    # a neighbour or so in the first steps)
    return [
        {
            "n": r["n"],
            "threads": threads,
            "particle_steps_per_s": r["best"],
            "blocks": passes,
            "steps_per_block": r["block"],
            "mean_neighbours": neighbour_count(r["model"], r["state"]),
        }
        for r in runs
    ]


def pair_throughput(n_target, threads, passes=16):
    """Particle-steps/s times mean neighbours of every variant, relative to Wendland C2
    under (3.6) without rotation (the first variant), by :func:`interleaved_rates`. (Timed
    a whole configuration of 3 s at a time, the fastest of two or three rounds, Wendland
    C2's own (3.7) and rotation came out anywhere from 0.86 to 1.0 of its (3.6) on two
    threads, and the cubic spline from 0.74 to 0.88.)"""
    best = {}
    for v, r in zip(VARIANTS, interleaved_rates(n_target, threads, VARIANTS, passes)):
        r.update(v, pairs_per_s=r["particle_steps_per_s"] * r["mean_neighbours"])
        best[(v["kernel"], v["momentum"], v["f0"])] = r
    base = VARIANTS[0]
    yard = best[(base["kernel"], base["momentum"], base["f0"])]["pairs_per_s"]
    rows = [best[(v["kernel"], v["momentum"], v["f0"])] for v in VARIANTS]
    for r in rows:
        r["relative_pair_throughput"] = r["pairs_per_s"] / yard
        print(
            f"{r['kernel']:13s} {r['momentum']} f0={r['f0']:g}: "
            f"{r['particle_steps_per_s']:.3g} particle-steps/s x {r['mean_neighbours']:.0f} "
            f"neighbours = {r['relative_pair_throughput']:.2f} of Wendland C2 (3.6)",
            file=sys.stderr,
        )
    return rows


def precision_ratio(sizes, passes=16):
    """float32 against float64 at each size and thread count (the benchmark's scene), by
    :func:`interleaved_rates`: the fastest block of each and their ratio (medians of two or
    three rounds of 3 s had let one slowed float32 round put the ratio at 1.10 where the
    fastest rounds gave 1.28)."""
    out = []
    for n in sizes:
        for threads in (1, 2):
            r64, r32 = interleaved_rates(
                n, threads, [dict(precision="float64"), dict(precision="float32")], passes
            )
            row = {
                "n": r64["n"],
                "threads": threads,
                "blocks": passes,
                "float64": r64["particle_steps_per_s"],
                "float32": r32["particle_steps_per_s"],
            }
            row["ratio"] = row["float32"] / row["float64"]
            print(
                f"N={row['n']} threads={threads}: float64 {row['float64']:.3g}, float32 "
                f"{row['float32']:.3g}, ratio {row['ratio']:.2f}",
                file=sys.stderr,
            )
            out.append(row)
    return out


#: the spectral engine's tolerances, and its kernel's widths (mean spacings) in the sweep
SPECTRAL_TOLERANCES = (1e-4, 1e-6, 1e-10)
SPECTRAL_WIDTH = 3.0
SPECTRAL_WIDTHS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0)


def spectral_rates(sizes, seconds, rounds=None, sweep_n=100_000):
    """The spectral engine (periodic Gaussian, (3.6)): particle-steps/s at each size, thread
    count and tolerance at width :data:`SPECTRAL_WIDTH` mean spacings, the direct Wendland C2
    step timed alternately with it (each keeps its fastest round); then, at ``sweep_n``
    particles and tolerance 1e-6, against the width, beside the direct sum of the same
    Gaussian truncated at four widths (the ``gaussian`` kernel's default cut)."""
    table = []
    for n in sizes:
        for threads in (1, 2):
            best = {}
            for _ in range(rounds or ROUNDS):
                for tol in (None,) + SPECTRAL_TOLERANCES:
                    cfg = (
                        {}
                        if tol is None
                        else dict(
                            kernel="periodic_gaussian", support=4 * SPECTRAL_WIDTH, tolerance=tol
                        )
                    )
                    r = core_rate(n, threads, seconds, **cfg)
                    keep_fastest(best, tol, r)
            direct = best.pop(None)["particle_steps_per_s"]
            for tol, r in best.items():
                row = {
                    "n": r["n"],
                    "threads": threads,
                    "tolerance": tol,
                    "modes": r["modes"],
                    "spectral": r["particle_steps_per_s"],
                    "direct_wendland_c2": direct,
                    "cost_in_direct_steps": direct / r["particle_steps_per_s"],
                }
                print(
                    f"spectral N={row['n']} threads={threads} tol={tol:g} modes "
                    f"{row['modes'][0]} x {row['modes'][1]}: {row['spectral']:.3g} "
                    f"particle-steps/s, {row['cost_in_direct_steps']:.2f} direct Wendland "
                    "C2 steps",
                    file=sys.stderr,
                )
                table.append(row)
    widths = []
    for threads in (1, 2):
        best = {}
        for _ in range(rounds or ROUNDS):
            for w in SPECTRAL_WIDTHS:
                for engine in ("spectral", "direct"):
                    cfg = (
                        dict(kernel="periodic_gaussian", tolerance=1e-6)
                        if engine == "spectral"
                        else dict(kernel="gaussian")
                    )
                    r = core_rate(sweep_n, threads, seconds, support=4 * w, **cfg)
                    keep_fastest(best, (w, engine), r)
        for w in SPECTRAL_WIDTHS:
            sp, di = best[(w, "spectral")], best[(w, "direct")]
            row = {
                "n": sp["n"],
                "threads": threads,
                "width_spacings": w,
                "modes": sp["modes"],
                "modes_per_particle": math.prod(sp["modes"]) / sp["n"],
                "spectral": sp["particle_steps_per_s"],
                "direct": di["particle_steps_per_s"],
                "direct_neighbours": di["mean_neighbours"],
            }
            print(
                f"width {w:g} spacings, threads={threads}: spectral {row['spectral']:.3g} "
                f"({row['modes_per_particle']:.2f} modes a particle), direct "
                f"{row['direct']:.3g} ({row['direct_neighbours']:.0f} neighbours)",
                file=sys.stderr,
            )
            widths.append(row)
    return {
        "kernel": "periodic_gaussian",
        "width_spacings": SPECTRAL_WIDTH,
        "momentum": "3.6",
        "rounds": rounds or ROUNDS,
        "by_tolerance": table,
        "by_width": widths,
    }


def point_rates(n_target, threads, seconds=3.0, rounds=3):
    """Points per second of the gathers at points, on a regular grid of as many points as
    particles in row-major order (as the grid file has them): grad h (the tracers' force,
    the same two sums per point as a particle's (3.6) force) and the nine sums of the grid
    fields; beside the core's (3.6) force at the particles, timed alternately."""
    import numba

    from sphswe_cli import core

    numba.set_num_threads(threads)
    model, state = scene(n_target)
    stepper = core.Stepper(model, state, dt=0.1 * core.mean_spacing(state.n, model.Lx, model.Ly))
    stepper.step(16)  # into cell order, as a run is
    sums = stepper.sums
    nx = int(round(math.sqrt(state.n * model.Lx / model.Ly)))
    ny = int(round(state.n / nx))
    gx, gy = np.meshgrid(
        (np.arange(nx) + 0.5) * model.Lx / nx, (np.arange(ny) + 0.5) * model.Ly / ny
    )
    px, py = gx.ravel(), gy.ravel()
    out = (np.empty(state.n), np.empty(state.n))
    jobs = {
        "force": (state.n, lambda: sums.acceleration(out=out)),
        "grad_at_points": (px.size, lambda: sums.grad_depth_at(px, py)),
        "fields_at_points": (px.size, lambda: sums.fields_at(px, py, shepard=True)),
    }
    times = {k: [] for k in jobs}
    for f in jobs.values():
        f[1]()
    per_job = seconds / (rounds * len(jobs))
    for _ in range(rounds):
        for k, (_, f) in jobs.items():
            t_end = time.perf_counter() + per_job
            while True:
                t0 = time.perf_counter()
                f()
                times[k].append(time.perf_counter() - t0)
                if time.perf_counter() > t_end:
                    break
    row = {"n": state.n, "points": px.size, "threads": threads}
    for k, (count, _) in jobs.items():
        row[k] = count / float(np.median(times[k]))
    print(
        f"N={state.n} threads={threads}: force {row['force']:.3g}/s, grad at points "
        f"{row['grad_at_points']:.3g}/s, fields at points {row['fields_at_points']:.3g}/s",
        file=sys.stderr,
    )
    return row


def neighbour_count(model, state):
    from scipy.spatial import cKDTree

    pts = np.column_stack([state.x, state.y])[:20000]
    tree = cKDTree(np.column_stack([state.x, state.y]), boxsize=[model.Lx, model.Ly])
    counts = tree.query_ball_point(pts, model.kernel.support * (1 - 1e-12), return_length=True)
    return float(np.mean(counts) - 1)


def numpy_scipy_step(x, y, u, v, m, Lx, Ly, kernel, c0, dt, force):
    """One kick-drift-kick step with cKDTree pairs and NumPy sums (the baseline)."""
    from scipy.spatial import cKDTree

    u += 0.5 * dt * force[0]
    v += 0.5 * dt * force[1]
    x[:] = np.mod(x + dt * u, Lx)
    y[:] = np.mod(y + dt * v, Ly)
    x[x >= Lx] = 0.0
    y[y >= Ly] = 0.0
    tree = cKDTree(np.column_stack([x, y]), boxsize=[Lx, Ly])
    pairs = tree.query_pairs(kernel.support, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[i] - x[j]
    dy = y[i] - y[j]
    dx -= Lx * np.round(dx / Lx)
    dy -= Ly * np.round(dy / Ly)
    g = kernel.grad_factor(np.hypot(dx, dy))
    ax = -c0 * (np.bincount(i, m[j] * g * dx, x.size) - np.bincount(j, m[i] * g * dx, x.size))
    ay = -c0 * (np.bincount(i, m[j] * g * dy, x.size) - np.bincount(j, m[i] * g * dy, x.size))
    u += 0.5 * dt * ax
    v += 0.5 * dt * ay
    return ax, ay


def baseline_rate(n_target, steps):
    model, state = scene(n_target)
    x, y, u, v, m = state.x.copy(), state.y.copy(), state.u.copy(), state.v.copy(), state.mass
    force = (np.zeros(x.size), np.zeros(x.size))
    force = numpy_scipy_step(x, y, u, v, m, model.Lx, model.Ly, model.kernel, 1.0, 0.1, force)
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        force = numpy_scipy_step(x, y, u, v, m, model.Lx, model.Ly, model.kernel, 1.0, 0.1, force)
        times.append(time.perf_counter() - t0)
    return {
        "n": x.size,
        "threads": 1,
        "particle_steps_per_s": float(x.size / np.median(times)),
        "steps": steps,
    }


def check_baseline_agrees(n_target=4000):
    """The baseline computes the same step as the core (so the comparison is fair)."""
    from sphswe_cli import core

    model, state = scene(n_target)
    x, y, u, v, m = state.x.copy(), state.y.copy(), state.u.copy(), state.v.copy(), state.mass
    stepper = core.Stepper(model, state, dt=0.1, reorder_every=0)
    force = stepper.accelerations()
    force = (force[0].copy(), force[1].copy())
    for _ in range(5):
        force = numpy_scipy_step(x, y, u, v, m, model.Lx, model.Ly, model.kernel, 1.0, 0.1, force)
    stepper.step(5)
    return float(max(np.abs(state.u - u).max(), np.abs(state.v - v).max()))


_SUBPROCESS_MEMORY = textwrap.dedent("""
    import gc, json, sys
    sys.path.insert(0, {bench!r})
    import bench_core
    from sphswe_cli import core

    def status(key):
        for line in open("/proc/self/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1])

    model, state = bench_core.scene(2000)
    core.diagnostics(core.Stepper(model, state, dt=0.1))
    core.Stepper(model, state, dt=0.1).step(3)
    del model, state
    gc.collect()
    base = status("VmRSS")
    model, state = bench_core.scene({n})
    stepper = core.Stepper(model, state, dt=0.1)
    gc.collect()
    # reset the high-water mark, so that the peak is that of the run, not of building the scene
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    stepper.step(20)
    core.diagnostics(stepper)
    peak = status("VmHWM")
    print(json.dumps({{"n": state.n, "baseline_kib": base, "peak_kib": peak}}))
""")

_SUBPROCESS_START = textwrap.dedent("""
    import time
    t0 = time.perf_counter()
    import numpy as np
    from sphswe_cli import core
    t_import = time.perf_counter() - t0
    Lx, Ly = core.hex_box(16, 16, 1.0)
    pos = core.hex_lattice(16, 16, Lx, Ly)
    kernel = core.make_kernel("wendland_c2", 2.5)
    model = core.Model(Lx=Lx, Ly=Ly, kernel=kernel, c0=1.0, f0={f0})
    state = core.State.from_arrays(pos, 0 * pos, np.ones(len(pos)), box=(Lx, Ly))
    stepper = core.Stepper(model, state, dt=0.1)
    stepper.step(2)
    core.diagnostics(stepper)
    import json
    print(json.dumps({{"import_s": t_import, "total_s": time.perf_counter() - t0}}))
""")


def _run_rate(n, steps, extra, directory):
    """Particle-steps/s in the core of a ``sphswe run`` (the benchmark's kernel, diagnostics
    only), read from the run's files."""
    import xarray as xr

    run = Path(directory) / f"run-{n}-{'-'.join(extra) or 'default'}"
    scenario = Path(directory) / "empty.yaml"
    scenario.write_text("{}\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "run",
            str(scenario),
            "-o",
            str(run),
            "-q",
            "--overwrite",
            *extra,
            "--set",
            "initial.preset=gaussian_bump",
            "--set",
            f"particles.count={n}",
            "--set",
            "particles.masses=lattice",
            "--set",
            "kernel.type=wendland_c2",
            "--set",
            "kernel.support=2.5",
            "--set",
            f"time.steps={steps}",
            "--set",
            "time.scheme=verlet",
            "--set",
            "diagnostics.quality=false",
            "--set",
            "output.trajectories=false",
            "--set",
            "output.grid=false",
        ],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        return float(ds.attrs["particle_steps_per_second"]), int(ds.attrs["threads"])


def oversubscribed(sizes=(20_000, 200_000), particle_steps=1.5e8):
    """With one core kept busy by another process: the core speed of ``sphswe run`` with
    its default threads (the process's cores, adapted by the thread governor), with two
    threads given (``--threads 2``: no governor) and with one thread."""
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    out = []
    try:
        with tempfile.TemporaryDirectory() as d:
            for n in sizes:
                steps = int(particle_steps / n)
                row = {"n": n, "steps": steps}
                for label, extra in (
                    ("default", []),
                    ("two", ["--threads", "2"]),
                    ("one", ["--threads", "1"]),
                ):
                    row[label], row[f"{label}_threads"] = _run_rate(n, steps, extra, d)
                row["default_ratio"] = row["default"] / row["one"]
                row["two_ratio"] = row["two"] / row["one"]
                print(
                    f"one core busy, N={n}: default / one thread = {row['default_ratio']:.2f}"
                    f", two threads / one = {row['two_ratio']:.2f}",
                    file=sys.stderr,
                )
                out.append(row)
    finally:
        spinner.kill()
    return out


def memory_per_particle(n_target):
    code = _SUBPROCESS_MEMORY.format(bench=str(Path(__file__).parent), n=n_target)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    r = json.loads(out.stdout.strip().splitlines()[-1])
    r["bytes_per_particle"] = (r["peak_kib"] - r["baseline_kib"]) * 1024.0 / r["n"]
    return r


def start_times():
    """Import + compile (or cache load) + first steps in fresh processes."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            for f0, scene_name in ((0.0, "no_rotation"), (0.5, "rotation")):
                code = _SUBPROCESS_START.format(f0=f0)
                t0 = time.perf_counter()
                res = subprocess.run(
                    [sys.executable, "-c", code],
                    capture_output=True,
                    text=True,
                    check=True,
                    cwd=ROOT,
                    env=env,
                )
                wall = time.perf_counter() - t0
                r = json.loads(res.stdout.strip().splitlines()[-1])
                r["process_wall_s"] = wall
                out[f"{label}_{scene_name}"] = r
    return out


def run_overhead(n=100_000, steps=100, repeats=2):
    """Wall-time breakdown of a default-cadence run (the last of ``repeats``, so warm)."""
    from sphswe_cli import runner
    from sphswe_cli.plan import make_plan
    from sphswe_cli.scenario.resolve import resolve

    # the benchmark's kernel (Wendland C2 at 2.5 spacings, lattice masses), composition
    # (Verlet) and the settings of the earlier results (float32 output, no quality
    # measures), so that the figure compares with the core's rates above and with them;
    # the cadences are the defaults
    sc, params = resolve(
        {
            "initial": {"preset": "gaussian_bump"},
            "particles": {"count": n, "masses": "lattice"},
            "kernel": {"type": "wendland_c2", "support": 2.5},
            "time": {"steps": steps, "scheme": "verlet"},
            "output": {"dtype": "float32"},
            "diagnostics": {"quality": False},
        }
    )
    for _ in range(repeats):
        plan = make_plan(sc, params)
        with tempfile.TemporaryDirectory() as d:
            res = runner.start(sc, params, Path(d) / "RUN", plan=plan)
    b = dict(res.breakdown)
    b.update(
        n=plan.particles,
        steps=steps,
        output_every=plan.output_every,
        diagnostics_every=plan.diagnostics_every,
        grid=list(plan.grid_shape),
        outside_core_fraction=1.0 - b["core_s"] / b["total_s"],
    )
    return b


def readme_table(res):
    rows = [
        "| N | threads | sphswe core (particle-steps/s) | reference loop | core / reference "
        "| PySPH | core / PySPH | NumPy/cKDTree baseline | core / baseline |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    base = {b["n"]: b["particle_steps_per_s"] for b in res["baseline"]}
    for r in res["core"]:
        b = base.get(r["n"])
        ref = (
            f"{r['reference']:.3g} | {r['ratio']:.2f} |"
            if "ratio" in r
            else "skipped (no reference loop) | – |"
        )
        pysph = (
            f"{r['pysph']:.3g} | {r['pysph_ratio']:.1f}x |"
            if "pysph" in r
            else "skipped (no `PYSPH_PY`) | – |"
        )
        rows.append(
            f"| {r['n']:,} | {r['threads']} | {r['core']:.3g} | {ref} {pysph} "
            + (f"{b:.3g} | {r['core'] / b:.0f}x |" if b else "– | – |")
        )
    if res.get("pysph_max_rel_difference") is not None:
        rows += [
            "",
            f"PySPH ({res['pysph_version']}, `benchmarks/pysph_rate.py`, "
            "OpenMP threads) computes the same accelerations: largest difference "
            f"{res['pysph_max_rel_difference']:.1e} of the largest.",
        ]
    rows += [
        "",
        "Pair throughput (particle-steps/s x mean neighbours) relative to Wendland C2 "
        f"under (3.6) without rotation, N = {res['variants']['1'][0]['n']:,}, each kernel "
        "at its default support (all built at once and timed in turn, a quarter-second "
        f"block each, {res['variants']['1'][0]['blocks']} times over; each keeps its "
        "fastest block):",
        "",
        "| kernel | neighbours | (3.6) 1 thread | (3.7) 1 thread | (3.6) + rotation "
        "1 thread | (3.6) 2 threads | (3.7) 2 threads | (3.6) + rotation 2 threads |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i in range(0, len(res["variants"]["1"]), 3):
        one, two = res["variants"]["1"][i : i + 3], res["variants"]["2"][i : i + 3]
        rows.append(
            f"| {one[0]['kernel']} | {one[0]['mean_neighbours']:.0f} | "
            + " | ".join(f"{r['relative_pair_throughput']:.2f}" for r in one + two)
            + " |"
        )
    refs = {(r["n"], r["threads"]): r.get("reference") for r in res["core"]}
    rows += [
        "",
        "Gathers at points (a regular grid of as many points as particles, row-major "
        "as the grid file has them; points per second, the particle gather's (3.6) force "
        "timed alternately with them; the reference loop's particle-steps/s from the "
        "first table):",
        "",
        "| N | threads | (3.6) force at the particles | grad h at points (tracers) | "
        "grad h / reference loop | fields at points (9 sums, grid) |",
        "|---|---|---|---|---|---|",
    ]
    for r in res["points"]:
        ref = refs.get((r["n"], r["threads"]))
        rows.append(
            f"| {r['n']:,} | {r['threads']} | {r['force']:.3g} | "
            f"{r['grad_at_points']:.3g} | "
            + (f"{r['grad_at_points'] / ref:.2f}" if ref else "–")
            + f" | {r['fields_at_points']:.3g} |"
        )
    rows += [
        "",
        "`precision: float32` against float64 (same scene, timed in turn, a "
        "quarter-second block (8 steps at least) each, "
        f"{res['precision'][0].get('blocks', 2)} times over; each keeps its fastest "
        "block):",
        "",
        "| N | threads | float64 | float32 | float32 / float64 |",
        "|---|---|---|---|---|",
    ]
    rows += [
        f"| {r['n']:,} | {r['threads']} | {r['float64']:.3g} | {r['float32']:.3g} | "
        f"{r['ratio']:.2f} |"
        for r in res["precision"]
    ]
    if "spectral" in res:
        rows += [""] + spectral_table(res["spectral"])
    rows.append("")
    over = res["oversubscribed"]
    rows += [
        "With one of the two cores kept busy by another process, `sphswe run` (Wendland "
        "C2, diagnostics only) with its default threads (two here, adapted by the thread "
        "governor) and with two threads given, against one thread (core particle-steps/s "
        "ratio; below 1 is slower):",
        "",
        "| N | steps | default threads / one | `--threads 2` / one |",
        "|---|---|---|---|",
    ]
    rows += [
        f"| {r['n']:,} | {r['steps']} | {r['default_ratio']:.2f} | {r['two_ratio']:.2f} |"
        for r in over
    ]
    rows.append("")
    mem = res["memory"]
    st = res["start"]
    rows += [
        "",
        f"Peak memory {mem['bytes_per_particle']:.0f} bytes per particle at N = {mem['n']:,}. "
        f"Start-up (import, compile or load, two steps, one diagnostic) in a fresh process: "
        f"cold cache {st['cold_no_rotation']['total_s']:.1f} s, "
        f"warm cache {st['warm_no_rotation']['total_s']:.2f} s "
        f"(with rotation: {st['cold_rotation']['total_s']:.1f} s / "
        f"{st['warm_rotation']['total_s']:.2f} s; importing the core alone "
        f"{st['warm_no_rotation']['import_s']:.2f} s).",
        f"A `sphswe run` of {res['run']['n']:,} particles and {res['run']['steps']} steps at "
        f"the default cadences (output every {res['run']['output_every']} steps, "
        f"diagnostics every {res['run']['diagnostics_every']}): "
        f"{res['run']['total_s']:.2f} s, of which "
        f"{100 * res['run']['outside_core_fraction']:.1f}% outside the core (diagnostics "
        f"{res['run']['diagnostics_s']:.3f} s, output {res['run']['output_s']:.3f} s, other "
        f"{res['run']['other_s']:.3f} s).",
        f"Mean neighbours {res['core'][0]['mean_neighbours']:.1f} (the reference loop's "
        "square lattice about 19); "
        f"machine: {res['machine']['cpus']} CPUs, {res['machine']['processor']}; "
        f"{res['date']}.",
    ]
    return "\n".join(rows)


def spectral_table(sp):
    """The README's rows of :func:`spectral_rates`."""
    from sphswe_cli.core.spectral import POINTS_PER_THREAD

    rows = [
        f"The spectral engine (`kernel.evaluation: spectral`, a `periodic_gaussian` of width "
        f"{sp['width_spacings']:g} mean spacings, (3.6); finufft's OpenMP threads one "
        f"per {POINTS_PER_THREAD:,} particles, up to the thread count) against the direct "
        "Wendland C2 "
        "step of the first table's scene, timed alternately with it, each the fastest of "
        f"{sp.get('rounds', 2)} rounds (cost: how many direct steps one spectral step "
        "takes):",
        "",
        "| N | threads | tolerance | modes | spectral (particle-steps/s) | direct Wendland "
        "C2 | cost in direct steps |",
        "|---|---|---|---|---|---|---|",
    ]
    rows += [
        f"| {r['n']:,} | {r['threads']} | {r['tolerance']:g} | {r['modes'][0]} x "
        f"{r['modes'][1]} | {r['spectral']:.3g} | {r['direct_wendland_c2']:.3g} | "
        f"{r['cost_in_direct_steps']:.2f} |"
        for r in sp["by_tolerance"]
    ]
    n = sp["by_width"][0]["n"]
    rows += [
        "",
        f"Against the kernel's width (N = {n:,}, tolerance 1e-6): the spectral "
        "periodic Gaussian beside the direct Gaussian cut at four widths (support = 4 x "
        "width), particle-steps/s:",
        "",
        "| width (spacings) | threads | modes per particle | spectral | direct | direct "
        "neighbours | spectral / direct |",
        "|---|---|---|---|---|---|---|",
    ]
    rows += [
        f"| {r['width_spacings']:g} | {r['threads']} | {r['modes_per_particle']:.2f} | "
        f"{r['spectral']:.3g} | {r['direct']:.3g} | {r['direct_neighbours']:.0f} | "
        f"{r['spectral'] / r['direct']:.2f} |"
        for r in sp["by_width"]
    ]
    return rows


#: the parts of the benchmark ``--only`` can name (the others keep their last results)
SECTIONS = (
    "start",
    "core",
    "variants",
    "points",
    "precision",
    "baseline",
    "spectral",
    "oversubscribed",
    "run",
    "memory",
)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=str(ROOT / "benchmarks" / "results.json"))
    ap.add_argument("--readme", default=None, help="README to update between the markers")
    ap.add_argument("--sizes", default="1e4,1e5,1e6")
    ap.add_argument("--seconds", type=float, default=3.0, help="timing per configuration")
    ap.add_argument(
        "--variants-n",
        type=float,
        default=1e5,
        help="particles of the kernel / momentum / rotation comparison",
    )
    ap.add_argument(
        "--only",
        default=None,
        help="comma-separated parts to measure again ("
        + ", ".join(SECTIONS)
        + "), the others kept from --output ('' measures nothing: the README "
        "table is rewritten from the results file)",
    )
    args = ap.parse_args(argv)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    only = set(SECTIONS if args.only is None else filter(None, args.only.split(",")))
    if only - set(SECTIONS):
        ap.error(f"--only: unknown part(s) {', '.join(sorted(only - set(SECTIONS)))}")

    import numba

    res = json.loads(Path(args.output).read_text()) if args.only is not None else {}
    res.update(
        {
            "date": time.strftime("%Y-%m-%d"),
            "machine": {
                "cpus": os.cpu_count(),
                "processor": platform.processor() or platform.machine(),
                "python": platform.python_version(),
                "numpy": np.__version__,
                "numba": numba.__version__,
            },
            "config": {
                "kernel": "wendland_c2",
                "support_mean_spacings": SUPPORT_SPACINGS,
                "momentum": "3.6",
                "scheme": "verlet",
                "dtype": "float64",
                "lattice": "hex, jitter 0.05 spacing",
            },
        }
    )
    res.setdefault("measured_on", {}).update({part: res["date"] for part in only})
    if "start" in only:
        print("start-up times (fresh processes) ...", file=sys.stderr)
        res["start"] = start_times()
    if "core" in only:
        res["core"], res["reference_found"] = versus_reference(sizes, args.seconds)
    if "variants" in only:
        res["variants"] = {str(t): pair_throughput(args.variants_n, t) for t in (1, 2)}
    if "points" in only:
        res["points"] = [
            point_rates(n, t, args.seconds) for n in sizes if n >= 100_000 for t in (1, 2)
        ]
    if "precision" in only:
        res["precision"] = precision_ratio([n for n in sizes if n >= 100_000] or sizes)
    if "baseline" in only:
        res["baseline_max_velocity_difference"] = check_baseline_agrees()
        python = pysph_interpreter()
        res["pysph_max_rel_difference"] = check_pysph_agrees(python) if python else None
        res["pysph_version"] = (
            subprocess.run(
                [python, "-c", "import pysph; print('PySPH', pysph.__version__)"],
                capture_output=True,
                text=True,
            ).stdout.strip()
            if python
            else None
        )
        res["baseline"] = []
        for n in sizes:
            r = baseline_rate(n, steps=5 if n <= 100_000 else 2)
            print(f"baseline N={r['n']}: {r['particle_steps_per_s']:.3g}", file=sys.stderr)
            res["baseline"].append(r)
    if "spectral" in only:
        print("spectral engine ...", file=sys.stderr)
        res["spectral"] = spectral_rates(sizes, args.seconds)
    if "oversubscribed" in only:
        print("oversubscribed ...", file=sys.stderr)
        res["oversubscribed"] = oversubscribed()
    if "run" in only:
        print("run overhead ...", file=sys.stderr)
        res["run"] = run_overhead()
    if "memory" in only:
        print("memory ...", file=sys.stderr)
        res["memory"] = memory_per_particle(max(sizes))
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(json.dumps(res, indent=2) + "\n")
    # the cost model's constants (sphswe_cli/cost.py), fitted to these measurements
    from sphswe_cli import cost

    constants = cost.fit(res)
    (ROOT / "sphswe_cli" / cost.FILE).write_text(
        json.dumps(constants, indent=1, sort_keys=True) + "\n"
    )
    table = readme_table(res)
    print(table)
    if args.readme:
        path = Path(args.readme)
        text = path.read_text()
        begin, end = "<!-- bench:begin -->", "<!-- bench:end -->"
        if begin in text and end in text:
            head, rest = text.split(begin, 1)
            _, tail = rest.split(end, 1)
            path.write_text(head + begin + "\n" + table + "\n" + end + tail)


if __name__ == "__main__":
    main()

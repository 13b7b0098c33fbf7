"""The library's entry point: scenario -> plan -> scene -> simulation, in a run directory.

:func:`start` makes the plan (every check, before anything is built or written), builds
the scene, and runs a :class:`~.simulation.Simulation` whose writers fill ``RUN.partial/``
and whose checkpointer saves the state there; the directory becomes ``RUN/`` when the run
ends, however it ends (the files' ``run_status`` says how). :func:`resume` continues a
stopped or killed run from its last checkpoint, or extends a finished one, in place.

While a run steps, SIGINT and SIGTERM (when the run is in the main thread) ask it to stop
after the current block: it writes a checkpoint, closes every file valid with
``run_status = interrupted`` and raises :class:`~.errors.InterruptedRun`. A second signal
stops it at once (the last checkpoint stands). A wall-clock limit pauses a run the same
way, with ``run_status = paused``, and returns normally.
"""

import contextlib
import dataclasses
import fcntl
import json
import math
import os
import platform
import shutil
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import netCDF4
import numba
import numpy as np
import scipy

from . import checkpoint, core, layout, rundir
from ._version import __version__
from .build import build
from .errors import InputError, InterruptedRun, SphsweError, UnstableRunError
from .io import netcdf
from .plan import DISK_REFUSE, DISK_WARN, WHOLE_STEP_TOL, RunPlan, make_plan
from .progress import NullProgress
from .remesh import Remesher
from .scenario.resolve import parse_yaml, resolve, to_yaml
from .simulation import (
    Diagnostics,
    EnergyCheck,
    Every,
    Grid,
    LoopHealth,
    ProgressReport,
    Remesh,
    RemeshSchedule,
    Simulation,
    ThreadGovernor,
    WallClockLimit,
)
from .writers import DiagnosticsWriter, GridWriter, LoopsWriter, TrajectoryWriter

#: the scenario keys a resume may change: how long to run, and how often to checkpoint
RESUMABLE_KEYS = ("time.t_end", "time.steps", "checkpoint.")


@dataclass
class RunResult:
    run_dir: Path
    status: str
    message: str | None
    steps: int
    particles: int
    dt: float
    breakdown: dict
    force_evaluations: int


partial_of = rundir.partial_of
check_destination = rundir.check_destination
completed = rundir.completed


@contextlib.contextmanager
def _parents(run_dir):
    """Create the missing folders above ``run_dir``; remove them again (when still empty)
    if what follows fails before the run has written anything there."""
    parent = Path(run_dir).resolve().parent
    missing = [p for p in (parent, *parent.parents) if not p.exists()]
    parent.mkdir(parents=True, exist_ok=True)
    try:
        yield
    except BaseException:
        for p in missing:  # innermost first
            with contextlib.suppress(OSError):
                p.rmdir()
        raise


def check_space(run_dir, plan):
    """``plan``, with a warning added when its output would fill more than half the free
    space where ``run_dir`` goes; :class:`InputError` when it would not fit at all."""
    parent = Path(run_dir).resolve().parent
    try:
        free = shutil.disk_usage(parent).free
    except OSError:
        return plan
    need = plan.output_bytes
    what = (f"the run would write about {need / 2**30:.3g} GiB ({plan.steps // plan.output_every}"
            f" output frames of {plan.particles:,} particles and a {plan.grid_shape[0]} x "
            f"{plan.grid_shape[1]} grid, and its checkpoints) and {parent} has "
            f"{free / 2**30:.3g} GiB free")
    if need > DISK_REFUSE * free:
        raise InputError(f"{what}; write less (a larger output.every_steps, fewer "
                         "output.particle_fields, output.trajectories or output.grid false, "
                         "output.dtype float32) or write elsewhere")
    if need > DISK_WARN * free:
        return dataclasses.replace(plan, warnings=plan.warnings + (
            f"{what}: more than half of it",))
    return plan


#: what a cold start takes on a 2-core machine (measured: the demo's first
#: run with an empty cache took 27 s against 3.8 s warm; its warm-up alone 9.2 s)
COMPILE_SECONDS = 20


def _announce_compilation(progress, model, precision):
    """A notice before the core is compiled (numba's cache is empty); returns whether."""
    if core.compiled_cache_found(model.kernel.kind, model.momentum, model.rotating,
                                 precision, model.evaluation):
        return False
    progress.note(f"compiling the numerical core, once (about {COMPILE_SECONDS} s; numba "
                  "caches it for every later run)")
    return True


def _warm_up(stepper, scheme, progress, cold):
    """With a cold cache, compile what a step uses before any timer starts: the run's core
    time and particle-steps per second exclude compilation. (A warm cache only loads, in
    a fraction of a second: no copy of the state is stepped for it.)"""
    if not cold:
        return
    t0 = time.perf_counter()
    core.warm_up(stepper, scheme)
    progress.note(f"compiled in {time.perf_counter() - t0:.1f} s")


def _threads():
    return int(numba.get_num_threads())


def _library_versions(spectral=False):
    out = (f"python {platform.python_version()}, numpy {np.__version__}, "
           f"numba {numba.__version__}, netCDF4 {netCDF4.__version__}, "
           f"netcdf-c {netCDF4.__netcdf4libversion__}")
    if spectral:
        import finufft

        out += f", finufft {finufft.__version__}, scipy {scipy.__version__}"
    return out


def _summing_attrs(plan):
    """How the run's sums are evaluated, and for spectral ones what follows from the
    tolerance."""
    if plan.evaluation != "spectral":
        return {"evaluation": "direct"}
    return {"evaluation": "spectral", "spectral_tolerance": plan.tolerance,
            "spectral_modes": f"{plan.modes[0]} x {plan.modes[1]}",
            "nufft_tolerance": plan.nufft_tolerance}


def _attrs(sc, plan, command_line, scenario_yaml, run_id):
    return {
        "Conventions": "CF-1.11",
        "title": sc.name or f"sphswe run ({sc.initial.preset or 'expressions'})",
        "institution": "sphswe",
        "source": f"sphswe {__version__}: SPH for the rotating shallow water equations "
                  f"(momentum {sc.momentum}, kernel {sc.kernel.type}, scheme "
                  f"{sc.time.scheme}, {sc.precision})",
        "history": f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {command_line}",
        "references": "J. Frank and S. Reich, Conservation properties of smoothed particle "
                      "hydrodynamics applied to the shallow water equations, CWI "
                      "MAS-R0111 (2001)",
        "comment": "Doubly periodic box; model time starts at 0" + (
            " (the time origin 2000-01-01 is nominal)."
            if sc.output.time_coordinate == "calendar" else "."),
        "sphswe_version": __version__,
        "command_line": command_line,
        "library_versions": _library_versions(plan.evaluation == "spectral"),
        "threads": _threads(),
        layout.SCENARIO_ATTR: scenario_yaml,
        layout.PLAN_ATTR: plan.to_json(),
        "precision": sc.precision,
        **_summing_attrs(plan),
        "dt": plan.dt,
        "steps_planned": plan.steps,
        "particles": plan.particles,
        "warnings": "\n".join(plan.warnings) or "none",
        layout.STATUS_ATTR: "running",
        layout.RUN_ID_ATTR: run_id,
    }


def _simulation(sc, plan, stepper, loops, *, run_dir, progress, max_wall, command_line,
                run_id, adaptive_threads=False):
    """The simulation of a plan: writers, callbacks, checkpointer (nothing opened yet)."""
    st = stepper.state
    out_dtype = "f4" if sc.output.dtype == "float32" else "f8"
    grid = Grid(sc.domain.Lx, sc.domain.Ly, plan.grid_shape)
    diag_every, out_every = Every(plan.diagnostics_every), Every(plan.output_every)
    diagnostics = Diagnostics(stepper.model, depth_ref=plan.depth_max0,
                              omega_max_dt=plan.stability.omega_max_dt,
                              enstrophy=sc.diagnostics.enstrophy,
                              quality=sc.diagnostics.quality, grid=grid, loops=loops,
                              loop_names=[name for _, name in plan.loops],
                              area_tolerance=[lp.area_tolerance for lp in sc.loops],
                              quality_tolerance=sc.diagnostics.quality_tolerance)
    writers = [DiagnosticsWriter(diag_every, optional=diagnostics.optional, loops=plan.loops)]
    if loops is not None:
        writers.append(LoopsWriter(out_every, loops=loops, specs=plan.loops, dtype=out_dtype))
    if sc.output.trajectories:
        writers.append(TrajectoryWriter(out_every, fields=sc.output.particle_fields,
                                        ids=np.arange(st.n), mass=st.masses(),
                                        pv=st.pv_labels(), dtype=out_dtype))
    if sc.output.grid:
        writers.append(GridWriter(out_every, grid=grid, fields=sc.output.grid_fields,
                                  dtype=out_dtype))
    energy = "E" if sc.momentum == core.MOMENTUM_FORMS[0] else "H"
    callbacks = [EnergyCheck(diag_every, energy, sc.diagnostics.energy_tolerance),
                 ProgressReport(progress)]
    if loops is not None or diagnostics.quality_tolerance is not None:
        callbacks.append(LoopHealth(diag_every, progress.warn))
    if plan.remesh_every is not None:  # after the frame's readers, before the pause
        callbacks.append(Remesh(RemeshSchedule(plan.remesh_every),
                                Remesher(stepper.model, plan.lattice, plan.lattice_shape,
                                         plan.remesh_masses)))
    if max_wall is not None:
        callbacks.append(WallClockLimit(60.0 * max_wall))
    if adaptive_threads:
        callbacks.append(ThreadGovernor(_threads(), note=progress.note))
    ck = sc.checkpoint
    scenario_yaml = to_yaml(sc)
    checkpointer = checkpoint.Checkpointer(
        run_dir, every_steps=ck.every_steps, every_minutes=ck.every_minutes, keep=ck.keep,
        extra={"scenario": scenario_yaml, "plan": plan.to_json(), "run_id": run_id,
               "loop_specs_kind": [k for k, _ in (loops.specs if loops else [])],
               "loop_specs_index": [j for _, j in (loops.specs if loops else [])]})
    sim = Simulation(stepper, stop_step=plan.steps, diagnostics=diagnostics, writers=writers,
                     callbacks=callbacks, checkpointer=checkpointer)
    sim.units = netcdf.units(sc.domain.length_unit, sc.domain.time_unit,
                             calendar=sc.output.time_coordinate == "calendar")
    sim.attrs = _attrs(sc, plan, command_line, scenario_yaml, run_id)
    sim.run_id = run_id
    sim.out_dtype = out_dtype
    sim.compress = sc.output.compress
    return sim


_LOCK_TEXT = "sphswe process "


@contextlib.contextmanager
def run_lock(run_dir):
    """Hold the lock of ``run_dir`` (``RUN`` or ``RUN.partial``): a second process that
    would write the same run is refused with :class:`InputError` naming the holder. The lock
    is an ``flock`` on ``.RUN.lock`` beside the run, so the kernel drops it when its holder
    dies, however it dies; the file goes when the run ends."""
    p = rundir.strip_partial(run_dir)
    path = p.parent / f".{p.name}.lock"
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise InputError(f"cannot lock {p}: {path} is not a lock file sphswe wrote; it is "
                         "left alone")
    try:
        f = open(path, "a+")
    except OSError as exc:
        raise InputError(f"cannot write {p}: {exc}") from None
    f.seek(0)
    held = f.read(200)
    if held and not held.startswith(_LOCK_TEXT):  # a file of the user's by that name
        f.close()
        raise InputError(f"cannot lock {p}: {path} is not a lock file sphswe wrote; it is "
                         "left alone (rename it, or write the run elsewhere)")
    try:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            raise InputError(f"{p} is being written by {holder} (lock {path}); wait for it to "
                             "end, or stop it (SIGINT or SIGTERM), before writing there") \
                from None
        f.seek(0)
        f.truncate()
        f.write(f"{_LOCK_TEXT}{os.getpid()} on {platform.node()}")
        f.flush()
        try:
            yield
        finally:
            with contextlib.suppress(OSError):
                path.unlink()
    finally:
        f.close()


def start(scenario, params, run_dir, **options):
    """Run a scenario into ``run_dir``; returns a :class:`RunResult`.

    ``options``: ``overwrite``, ``command_line``, ``progress`` (a :mod:`.progress`
    display, whose ``warn`` also gets the loops' health warnings), ``max_wall`` (minutes),
    ``plan`` (the :class:`RunPlan`, if made already), ``adaptive_threads`` (the thread
    count was not chosen: a :class:`~.simulation.ThreadGovernor` may lower it while other
    work shares the cores). Holds the run's lock
    (:func:`run_lock`). Raises :class:`InputError` before anything is written,
    :class:`UnstableRunError` (files kept up to the last good frame) or
    :class:`InterruptedRun` (checkpointed, resumable).
    """
    check_destination(run_dir, options.get("overwrite", False),
                      options.get("protect", ()))  # the plain errors first
    with _parents(run_dir), run_lock(run_dir):
        return _start(scenario, params, run_dir, **options)


def _start(scenario, params, run_dir, *, overwrite=False, command_line="", progress=None,
           max_wall=None, plan=None, adaptive_threads=False, protect=()):
    run_dir, partial = check_destination(run_dir, overwrite, protect)
    plan = plan or check_space(run_dir, make_plan(scenario, params))
    progress = progress or NullProgress()
    cold = _announce_compilation(progress, plan.model(scenario), scenario.precision)
    scene = build(plan, scenario, params)
    for w in scene.warnings:
        progress.warn(w)
    stepper = core.Stepper(scene.model, scene.state, dt=plan.dt, scheme=scenario.time.scheme,
                           tracers=scene.loops.tracers if scene.loops else None,
                           chains=scene.loops.chains if scene.loops else None)
    _warm_up(stepper, scenario.time.scheme, progress, cold)
    if partial.exists():
        rundir.remove_run(partial)
    started = time.perf_counter()
    partial.mkdir(parents=True)
    run_id = rundir.new_run_id()
    rundir.write_marker(partial, run_id=run_id)
    sim = _simulation(scenario, plan, stepper, scene.loops, run_dir=partial, progress=progress,
                      max_wall=max_wall, command_line=command_line, run_id=run_id,
                      adaptive_threads=adaptive_threads)
    progress.start(sim.stop_step, sim.stepper.dt, sim.stepper.state.n)
    try:
        for w in sim.writers:
            w.create(partial, sim.attrs, sim.units, sim.out_dtype)
        sim.prime()
    except OSError as exc:
        raise _write_failed(sim, partial, run_dir, exc) from None
    except KeyboardInterrupt:  # before the first record: nothing to keep
        _close(sim, None)
        with contextlib.suppress(InputError, OSError):
            rundir.remove_run(partial)
        raise
    return _drive(sim, partial, run_dir, progress, previous_wall=0.0, started=started,
                  record_first=True)


def _find_resumable(path):
    """``(run_dir, directory holding the files)`` for ``RUN`` or ``RUN.partial``."""
    if not str(path).strip():
        raise InputError("--resume '': give the run directory to continue")
    p = rundir.strip_partial(path)
    partial = partial_of(p)
    for q in (p, partial):
        if q.is_symlink():
            raise InputError(f"--resume {path}: {q} is a symbolic link; give the run "
                             "directory it points to")
    if partial.is_dir() and p.exists():
        raise InputError(f"both {p} and {partial} exist; remove the one you do not want to "
                         "resume")
    if partial.is_dir():
        return p, partial
    if p.is_dir():
        return p, p
    raise InputError(f"--resume {path}: no run there (neither {p} nor {partial} exists)")


def resumable(run_dir):
    """Whether ``RUN`` (or ``RUN.partial``) is a run that sphswe wrote, stopped before its
    end (or at its end, before ``RUN.partial`` was renamed), with a checkpoint to continue
    from."""
    try:
        run, files = _find_resumable(run_dir)
    except InputError:
        return False
    return (files / layout.MARKER).is_file() and checkpoint.latest(files) is not None \
        and (files == partial_of(run) or not rundir.completed(files))


def _resumed_scenario(data, overrides, where):
    for item in overrides:
        key = item.split("=", 1)[0].strip()
        if not any(key == k or (k.endswith(".") and key.startswith(k))
                   for k in RESUMABLE_KEYS):
            raise InputError(f"--set {key}: a resumed run keeps its scenario; only "
                             "time.t_end, time.steps and checkpoint.* may change")

    stored = parse_yaml(checkpoint.text(data, "scenario"), where)
    if any(item.split("=", 1)[0].strip() == "time.t_end" for item in overrides):
        stored.setdefault("time", {})["steps"] = None
    if any(item.split("=", 1)[0].strip() == "time.steps" for item in overrides):
        stored.setdefault("time", {})["t_end"] = None
    return resolve(stored, overrides, where)


def resume(path, overrides=(), **options):
    """Continue the run at ``path`` (``RUN/`` or ``RUN.partial/``) from its last checkpoint.

    Records written after that checkpoint are dropped and written again; with the same
    thread count the result is bitwise the uninterrupted run's. ``overrides`` may extend a
    finished run (``time.t_end=...`` or ``time.steps=...``) or change the checkpoint
    cadence, nothing else. ``options``: ``command_line``, ``progress``, ``max_wall``,
    ``adaptive_threads`` (as for :func:`start`). Holds
    the run's lock (:func:`run_lock`).
    """
    _find_resumable(path)  # the plain errors first
    with run_lock(path):
        return _resume(path, overrides, **options)


def _files_attr(files, name):
    """A global attribute of the run's diagnostics file (``None`` where unreadable)."""
    return rundir.run_attribute(Path(files) / layout.DIAGNOSTICS, name)


def _trusted_checkpoint(path, files, progress):
    """The checkpoint to resume ``files`` from, after the checks of
    :func:`checkpoint.choose` (a sealed run's files first checked against its marker);
    each newer checkpoint passed over is named in a warning."""
    marker = rundir.read_marker(files)
    if marker is not None and marker["sealed"]:
        rundir.verify(files)
    scenario_text = _files_attr(files, layout.SCENARIO_ATTR)
    if scenario_text is None:
        raise InputError(f"--resume {path}: {Path(files) / layout.DIAGNOSTICS} cannot be read "
                         "(missing or damaged), so the run cannot be continued")
    ck_path, data, passed_over = checkpoint.choose(
        files, run_id=marker["run_id"] if marker else None, scenario_text=scenario_text)
    for why in passed_over:
        progress.warn(f"checkpoint {why}; it is passed over")
    if passed_over:
        progress.warn(f"resuming from the older checkpoint {ck_path}")
    return marker, ck_path, data


def _finish_renamed(run_dir, files, step, plan, marker):
    """A run that completed but was stopped before its directory was renamed: check its
    files, seal them and rename; the result of the run."""
    rundir.verify(files)
    run_id = marker["run_id"] if marker else rundir.new_run_id()
    rundir.write_marker(files, run_id=run_id, sealed=True)
    files.rename(run_dir)
    status = _files_attr(run_dir, layout.STATUS_ATTR)
    return RunResult(run_dir=run_dir, status=status, message=None, steps=step,
                     particles=int(plan.particles), dt=plan.dt,
                     breakdown={k: 0.0 for k in ("total_s", "core_s", "diagnostics_s",
                                                 "output_s", "other_s")},
                     force_evaluations=0)


def _resume(path, overrides=(), *, command_line="", progress=None, max_wall=None,
            adaptive_threads=False):
    run_dir, files = _find_resumable(path)
    progress = progress or NullProgress()
    marker, ck_path, data = _trusted_checkpoint(path, files, progress)
    sc, _ = _resumed_scenario(data, overrides, f"{ck_path} (stored scenario)")
    plan = RunPlan.from_json(checkpoint.text(data, "plan"))
    step = int(data["state_nstep"])
    if sc.time.steps is not None:
        steps = sc.time.steps
    else:
        steps = int(math.ceil(sc.time.t_end / plan.dt - WHOLE_STEP_TOL))
    if steps != plan.steps:
        plan = plan.with_steps(steps)
    status = _files_attr(files, layout.STATUS_ATTR)
    if plan.steps <= step and status in ("complete", layout.COMPLETE_WITH_WARNINGS):
        if files == partial_of(run_dir):  # stopped between its end and the rename
            return _finish_renamed(run_dir, files, step, plan, marker)
        raise InputError(f"--resume {path}: the run is already at step {step} of {plan.steps}"
                         f" (t = {step * plan.dt:.6g}); extend it with --set time.t_end=... "
                         "or --set time.steps=...")
    # (a run stopped at its last step, before it was closed as complete, is closed now)
    model = plan.model(sc)
    cold = _announce_compilation(progress, model, sc.precision)
    stepper = core.Stepper.restore(model, data, scheme=sc.time.scheme)
    _warm_up(stepper, sc.time.scheme, progress, cold)
    started = time.perf_counter()
    loops = None
    if "tracers_count" in data or "chains_count" in data:
        loops = core.LoopSet(stepper.tracers, stepper.chains,
                             zip(data["loop_specs_kind"].tolist(),
                                 data["loop_specs_index"].tolist()))
    run_id = marker["run_id"] if marker else rundir.new_run_id()
    rundir.write_marker(files, run_id=run_id)  # unsealed: the files change from here on
    if files != partial_of(run_dir):
        files.rename(partial_of(run_dir))
        files = partial_of(run_dir)
    sim = _simulation(sc, plan, stepper, loops, run_dir=files, progress=progress,
                      max_wall=max_wall, command_line=command_line, run_id=run_id,
                      adaptive_threads=adaptive_threads)
    sim.diagnostics.restore(data)
    sim.checkpointer.last_step = step
    try:
        for w in sim.writers:
            w.reopen(files, int(data[f"records_{w.filename}"]))
            w.set_attrs({layout.STATUS_ATTR: "running", layout.PLAN_ATTR: plan.to_json(),
                         layout.SCENARIO_ATTR: to_yaml(sc), "steps_planned": plan.steps,
                         layout.RUN_ID_ATTR: run_id,
                         "history": w.file.ds.getncattr("history") + "\n" +
                         f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} "
                         f"{command_line}"})
    except (OSError, KeyError, ValueError) as exc:
        _close(sim, None)
        raise SphsweError(f"cannot reopen the files of {files} to resume: {exc}") from None
    for key in sim.timers:
        sim.timers[key] = float(data.get(f"timers_{key}", 0.0))
    progress.start(sim.stop_step, sim.stepper.dt, sim.stepper.state.n)
    return _drive(sim, files, run_dir, progress,
                  previous_wall=float(data.get("timers_wall_s", 0.0)), started=started)


@contextlib.contextmanager
def _stop_on_signals(sim):
    """SIGINT/SIGTERM set ``sim.stop_signal``; a second one stops at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if sim.stop_signal is not None:
            raise KeyboardInterrupt
        sim.stop_signal = signum

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _breakdown(sim, wall):
    core_s = sim.timers["core_s"]
    diag_s = sim.timers["diagnostics_s"]
    out_s = sum(w.seconds for w in sim.writers)
    return {"total_s": wall, "core_s": core_s, "diagnostics_s": diag_s, "output_s": out_s,
            "other_s": wall - core_s - diag_s - out_s}


def _close(sim, status, extra=None):
    attrs = dict(extra or {})
    if status is not None:
        attrs[layout.STATUS_ATTR] = status
    for w in sim.writers:
        try:
            w.set_attrs(attrs, sync=False)  # closing writes them
        finally:
            w.close()


def _seal(sim, directory, progress):
    """Record the closed files' sizes and digests in the run's marker (a run whose marker
    cannot be written stays readable, its files checked by their structure only)."""
    try:
        rundir.write_marker(directory, run_id=sim.run_id, sealed=True)
    except OSError as exc:
        progress.warn(f"{directory / layout.MARKER} could not be sealed ({exc.strerror}): "
                      "its files will be checked by their structure only")


def _write_failed(sim, partial, run_dir, exc):
    """The error for a run whose files could not be written (a full disk, a file-size
    limit, a file system gone read-only): every file is closed with exactly the frames
    written before the failure, and nothing more is attempted there."""
    for w in sim.writers:
        w.abandon({layout.STATUS_ATTR: "failed", "error": str(exc), "steps": sim.step})
        if w.file is not None and rundir.run_attribute(partial / w.filename,
                                                         layout.STATUS_ATTR) != "failed":
            # no room to rewrite the header: the status is patched in place
            netcdf.patch_text_attribute(partial / w.filename, layout.STATUS_ATTR, "failed")
    with contextlib.suppress(OSError):
        rundir.write_marker(partial, run_id=sim.run_id, sealed=True)
    frames = ", ".join(f"{w.filename} {w.file.n}" for w in sim.writers if w.file is not None)
    last = sim.checkpointer.last_step
    how = (f"free some space, then continue from its checkpoint at step {last} with: sphswe "
           f"run --resume {run_dir}" if last else "free some space and start it again")
    return SphsweError(f"writing the run failed at step {sim.step}: {exc}. The files in "
                       f"{partial} are intact and hold the frames written before it "
                       f"({frames}); {how}")


def _drive(sim, partial, run_dir, progress, previous_wall, started, record_first=False):
    """Run ``sim``, checkpoint and close its files however it ends, rename the directory.

    ``started``: when this session of the run began (files opened, first records written);
    ``previous_wall``: the wall time of the run's earlier sessions."""
    t0 = started
    core_before = sim.timers["core_s"]
    steps_before = sim.step
    status, message = "interrupted", None
    sim.checkpointer.wall_offset = previous_wall
    sim.checkpointer.started = started
    try:
        with _stop_on_signals(sim):
            consistent = True
            try:
                status, message = sim.run(record_first=record_first)
            except KeyboardInterrupt:
                # a second signal, or Ctrl-C without a handler: the state may be between
                # two stages of a step, so the last checkpoint stands
                status, message = "interrupted", f"interrupted during step {sim.step + 1}"
                sim.stop_signal = sim.stop_signal or signal.SIGINT
                consistent = False
            if consistent and status != "unstable" and sim.checkpointer.last_step != sim.step:
                sim.checkpointer.save(sim)
    except OSError as exc:
        raise _write_failed(sim, partial, run_dir, exc) from None
    finally:
        progress.close()
    wall = previous_wall + time.perf_counter() - t0
    b = _breakdown(sim, wall)
    n = sim.stepper.state.n
    core_s = sim.timers["core_s"]
    run_core = core_s - core_before
    attrs = {"steps": sim.step, "wall_time_s": wall, "core_time_s": core_s,
             "particle_steps_per_second":
                 n * (sim.step - steps_before) / run_core if run_core > 0 else 0.0,
             "force_evaluations": sim.stepper.force_evaluations}
    if message:
        attrs["error" if status == "unstable" else "stop_reason"] = message
    if sim.diagnostics.loops is not None:
        attrs[layout.LOOP_HEALTH_ATTR] = "\n".join(sim.diagnostics.loop_events) or "healthy"
        if status == "complete" and sim.diagnostics.loops_flagged:
            status = layout.COMPLETE_WITH_WARNINGS
    if sim.diagnostics.quality:
        events = sim.diagnostics.quality_events
        attrs[layout.QUALITY_HEALTH_ATTR] = "\n".join(e["text"] for e in events) or \
            "within tolerance"
        attrs[layout.QUALITY_CROSSED_ATTR] = json.dumps(
            {e["measure"]: {k: e[k] for k in ("step", "time", "value")} for e in events})
        if status == "complete" and sim.diagnostics.quality_flagged:
            status = layout.COMPLETE_WITH_WARNINGS
    _close(sim, status, attrs)
    if status.startswith("complete") and sim.compress != "none":
        for w in sim.writers:
            try:
                netcdf.compress(partial / w.filename)
            except (OSError, RuntimeError) as exc:  # the netCDF-3 file stays, complete
                progress.warn(f"{w.filename} was not compressed: {exc}")
    _seal(sim, partial, progress)
    if run_dir.exists():
        try:
            rundir.remove_run(run_dir)
        except InputError as exc:
            raise SphsweError(f"the run ended ({status}) and its files are in {partial}, but "
                              f"{run_dir} cannot be replaced: {exc}") from None
    partial.rename(run_dir)
    result = RunResult(run_dir=run_dir, status=status, message=message, steps=sim.step,
                       particles=n, dt=sim.stepper.dt, breakdown=b,
                       force_evaluations=sim.stepper.force_evaluations)
    hint = f"resume with: sphswe run --resume {run_dir}"
    if status == "unstable":
        raise UnstableRunError(f"run stopped: numerically unstable: {message}; the files in "
                               f"{run_dir} hold every frame up to the last good one",
                               run_dir=run_dir)
    if status == "interrupted":
        raise InterruptedRun(f"run {message}; the files in {run_dir} hold every frame "
                             "written before it", run_dir=run_dir, hint=hint,
                             signum=sim.stop_signal or signal.SIGINT)
    return result

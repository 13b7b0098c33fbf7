"""The library's entry point: scenario -> plan -> scene -> simulation, in a run directory.

:func:`prepare` makes every check of a fresh run before anything is built or written (its
destination, its plan, the space it needs); :func:`start_prepared` builds the scene and the
stepper and runs it (:func:`start` does both). :func:`resume` restores the stepper from the
last checkpoint of a stopped or killed run, or of a finished one to extend, in place.
Either way the run then takes the one execution path, :func:`_execute`: the simulation is
assembled (:mod:`.assemble`), its writers fill ``RUN.partial/`` and its checkpointer saves
the state there; the directory becomes ``RUN/`` when the run ends, however it ends (the
files' ``run_status`` says how).

:mod:`.drive` runs the assembled simulation and closes the run however it ends (signals,
the last checkpoint, the files closed, sealed and renamed).
"""

import contextlib
import math
import time
from dataclasses import dataclass
from pathlib import Path

from . import assemble, checkpoint, core, layout, rundir
from .build import build
from .destination import check_space, find_resumable, parents, resumable, run_lock
from .drive import RunResult, drive, write_failed
from .errors import InputError, SphsweError
from .plan import WHOLE_STEP_TOL, RunPlan, make_plan
from .progress import NullProgress
from .writers import close_all

__all__ = [
    "Prepared",
    "RunResult",
    "check_space",
    "prepare",
    "resumable",
    "resume",
    "run_lock",
    "start",
    "start_prepared",
]

#: what a cold start takes on a 2-core machine (measured: the demo's first
#: run with an empty cache took 27 s against 3.8 s warm; its warm-up alone 9.2 s)
COMPILE_SECONDS = 20


@dataclass(frozen=True)
class Prepared:
    """A fresh run that passed every check made before anything is written: its
    destination ``run_dir`` and its ``plan`` (with the space it needs)."""

    scenario: object
    params: object
    run_dir: Path
    plan: RunPlan
    overwrite: bool = False
    protect: tuple = ()


@dataclass(frozen=True)
class _Session:
    """How a run is driven, fresh or resumed (the options of :func:`start_prepared`)."""

    command_line: str
    progress: object
    max_wall: float | None
    adaptive_threads: bool


def prepare(scenario, params, run_dir, *, overwrite=False, protect=(), force=False, plan=None):
    """Check a fresh run before anything is written: where it goes
    (:func:`.rundir.check_destination`; ``protect``: paths the run may not replace, the
    scenario's), and, unless ``plan`` is given, its plan (``force``: run a step the
    stability estimate refuses) and the space it needs (:func:`check_space`). Returns a
    :class:`Prepared`; raises :class:`InputError`."""
    run_dir, _ = rundir.check_destination(run_dir, overwrite, protect)
    if plan is None:
        plan = check_space(run_dir, make_plan(scenario, params, force=force))
    return Prepared(scenario, params, run_dir, plan, bool(overwrite), tuple(protect))


def start(
    scenario,
    params,
    run_dir,
    *,
    overwrite=False,
    protect=(),
    plan=None,
    command_line="",
    progress=None,
    max_wall=None,
    adaptive_threads=False,
):
    """Run a scenario into ``run_dir``: :func:`prepare`, then :func:`start_prepared`."""
    return start_prepared(
        prepare(scenario, params, run_dir, overwrite=overwrite, protect=protect, plan=plan),
        command_line=command_line,
        progress=progress,
        max_wall=max_wall,
        adaptive_threads=adaptive_threads,
    )


def start_prepared(
    prepared, *, command_line="", progress=None, max_wall=None, adaptive_threads=False
):
    """Run a :class:`Prepared` fresh run; returns a :class:`RunResult`.

    ``command_line``: recorded in the files; ``progress``: a :mod:`.progress` display,
    whose ``warn`` also gets the loops' health warnings; ``max_wall``: minutes after which
    the run pauses; ``adaptive_threads``: the thread count was not chosen, so a
    :class:`~.simulation.ThreadGovernor` may lower it while other work shares the cores.
    Holds the run's lock (:func:`run_lock`), and checks the destination again under it.
    Raises :class:`InputError` before anything is written, :class:`UnstableRunError`
    (files kept up to the last good frame) or :class:`InterruptedRun` (checkpointed,
    resumable).
    """
    p = prepared
    session = _Session(command_line, progress or NullProgress(), max_wall, adaptive_threads)
    with parents(p.run_dir), run_lock(p.run_dir):
        run_dir, partial = rundir.check_destination(p.run_dir, p.overwrite, p.protect)
        return _start(p, run_dir, partial, session)


def _compiled(progress, model, sc, make):
    """``make()``, the run's ``(stepper, loops)``, compiled: when numba's cache is empty,
    a notice first, and after it, before any timer starts, a warm-up that compiles what a
    step uses (so the run's core time excludes compilation; a warm cache only loads, in a
    fraction of a second, and no copy of the state is stepped for it)."""
    cold = not core.compiled_cache_found(
        model.kernel.kind, model.momentum, model.rotating, sc.precision, model.evaluation
    )
    if cold:
        progress.note(
            f"compiling the numerical core, once (about {COMPILE_SECONDS} s; "
            "numba caches it for every later run)"
        )
    stepper, loops = make()
    if cold:
        t0 = time.perf_counter()
        core.warm_up(stepper, sc.time.scheme)
        progress.note(f"compiled in {time.perf_counter() - t0:.1f} s")
    return stepper, loops


def _start(p, run_dir, partial, session):
    """A fresh run's stepper, from its scene, and a new ``RUN.partial``."""
    sc, plan, progress = p.scenario, p.plan, session.progress

    def make():
        scene = build(plan, sc, p.params)
        for w in scene.warnings:
            progress.warn(w)
        loops = scene.loops
        return core.Stepper(
            scene.model,
            scene.state,
            dt=plan.dt,
            scheme=sc.time.scheme,
            tracers=loops.tracers if loops else None,
            chains=loops.chains if loops else None,
        ), loops

    stepper, loops = _compiled(progress, plan.model(sc), sc, make)
    if partial.exists():
        rundir.remove_run(partial)
    started = time.perf_counter()
    partial.mkdir(parents=True)
    run_id = rundir.new_run_id()
    rundir.write_marker(partial, run_id=run_id)
    return _execute(
        sc,
        plan,
        stepper,
        loops,
        run_dir=run_dir,
        files=partial,
        run_id=run_id,
        started=started,
        session=session,
    )


def resume(
    path, overrides=(), *, command_line="", progress=None, max_wall=None, adaptive_threads=False
):
    """Continue the run at ``path`` (``RUN/`` or ``RUN.partial/``) from its last checkpoint.

    Records written after that checkpoint are dropped and written again; with the same
    thread count the result is bitwise the uninterrupted run's. ``overrides`` may extend a
    finished run (``time.t_end=...`` or ``time.steps=...``) or change the checkpoint
    cadence, nothing else. The other options are :func:`start_prepared`'s. Holds the
    run's lock (:func:`run_lock`).
    """
    find_resumable(path)  # the plain errors first
    session = _Session(command_line, progress or NullProgress(), max_wall, adaptive_threads)
    with run_lock(path):
        return _resume(path, overrides, session)


def _files_attr(files, name):
    """A global attribute of the run's diagnostics file (``None`` where unreadable)."""
    return rundir.run_attribute(Path(files) / layout.DIAGNOSTICS, name)


def _finish_renamed(run_dir, files, step, plan, marker):
    """A run that completed but was stopped before its directory was renamed: check its
    files, seal them and rename; the result of the run."""
    rundir.verify(files)
    run_id = marker["run_id"] if marker else rundir.new_run_id()
    rundir.write_marker(files, run_id=run_id, sealed=True)
    files.rename(run_dir)
    status = _files_attr(run_dir, layout.STATUS_ATTR)
    return RunResult(
        run_dir=run_dir,
        status=status,
        message=None,
        steps=step,
        particles=int(plan.particles),
        dt=plan.dt,
        breakdown={k: 0.0 for k in ("total_s", "core_s", "diagnostics_s", "output_s", "other_s")},
        force_evaluations=0,
    )


def _resume(path, overrides, session):
    """A resumed run's stepper, from its checkpoint, and its files in ``RUN.partial``."""
    run_dir, files = find_resumable(path)
    progress = session.progress
    marker, ck_path, data = checkpoint.trusted(path, files, progress.warn)
    sc, _ = checkpoint.resumed_scenario(data, overrides, f"{ck_path} (stored scenario)")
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
        if files == rundir.partial_of(run_dir):  # stopped between its end and the rename
            return _finish_renamed(run_dir, files, step, plan, marker)
        raise InputError(
            f"--resume {path}: the run is already at step {step} of {plan.steps}"
            f" (t = {step * plan.dt:.6g}); extend it with --set time.t_end=... "
            "or --set time.steps=..."
        )
    # (a run stopped at its last step, before it was closed as complete, is closed now)
    model = plan.model(sc)

    def make():
        stepper = core.Stepper.restore(model, data, scheme=sc.time.scheme)
        if "tracers_count" not in data and "chains_count" not in data:
            return stepper, None
        return stepper, core.LoopSet(
            stepper.tracers,
            stepper.chains,
            zip(data["loop_specs_kind"].tolist(), data["loop_specs_index"].tolist()),
        )

    stepper, loops = _compiled(progress, model, sc, make)
    started = time.perf_counter()
    run_id = marker["run_id"] if marker else rundir.new_run_id()
    rundir.write_marker(files, run_id=run_id)  # unsealed: the files change from here on
    if files != rundir.partial_of(run_dir):
        files.rename(rundir.partial_of(run_dir))
        files = rundir.partial_of(run_dir)
    return _execute(
        sc,
        plan,
        stepper,
        loops,
        run_dir=run_dir,
        files=files,
        run_id=run_id,
        started=started,
        session=session,
        restored=data,
    )


def _execute(sc, plan, stepper, loops, *, run_dir, files, run_id, started, session, restored=None):
    """The one execution path of fresh and resumed runs (``restored``: the checkpoint a
    resumed one continues from), once the stepper is ready and the files' directory is
    ``RUN.partial``: assemble the simulation, open its files (new, or continued after the
    records the checkpoint counted), step it, close it and rename the directory."""
    progress = session.progress
    spec = assemble.output_spec(
        sc, plan, command_line=session.command_line, run_id=run_id, resumed=restored is not None
    )
    sim = assemble.simulation(
        sc,
        plan,
        stepper,
        loops,
        spec,
        files=files,
        progress=progress,
        started=started,
        max_wall=session.max_wall,
        adaptive_threads=session.adaptive_threads,
        restored=restored,
    )
    try:
        for w in sim.writers:
            w.open(files, None if restored is None else int(restored[f"records_{w.filename}"]))
        if restored is None:
            sim.prime()
    except (OSError, KeyError, ValueError) as exc:
        if restored is not None:
            close_all(sim.writers, {})
            raise SphsweError(f"cannot reopen the files of {files} to resume: {exc}") from None
        if not isinstance(exc, OSError):
            raise
        raise write_failed(sim, spec, files, run_dir, exc) from None
    except KeyboardInterrupt:
        if restored is None:  # before the first record: nothing to keep
            close_all(sim.writers, {})
            with contextlib.suppress(InputError, OSError):
                rundir.remove_run(files)
        raise
    progress.start(sim.stop_step, stepper.dt, stepper.state.n)
    return drive(sim, spec, files, run_dir, progress, record_first=restored is None)

"""Driving an assembled run to its end, and closing it however it ends.

:func:`drive` runs the :class:`~.simulation.Simulation` of a run being written in
``RUN.partial/``. While it steps, SIGINT and SIGTERM (when the run is in the main thread)
ask it to stop after the current block: it writes a checkpoint, closes every file valid
with ``run_status = interrupted`` and raises :class:`~.errors.InterruptedRun`. A second
signal stops it at once (the last checkpoint stands). A wall-clock limit pauses a run the
same way, with ``run_status = paused``, and returns normally. However it ends, the files
get their closing attributes (the steps, the times, the health), a complete run is
compressed where asked, the marker is sealed with the files' digests, and ``RUN.partial/``
becomes ``RUN/``; a file that cannot be written ends the run ``failed`` with the frames
written before it.
"""

import contextlib
import signal
import threading
from dataclasses import dataclass
from pathlib import Path

from . import layout, rundir
from .errors import InputError, InterruptedRun, SphsweError, UnstableRunError
from .writers import abandon_all, close_all, compress_all

__all__ = ["RunResult", "drive", "write_failed"]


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


@contextlib.contextmanager
def _stop_on_signals(sim):
    """SIGINT/SIGTERM ask ``sim`` to stop (:meth:`~.simulation.Simulation.request_stop`);
    a second one stops it at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        sim.request_stop(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _seal(run_id, directory, progress):
    """Record the closed files' sizes and digests in the run's marker (a run whose marker
    cannot be written stays readable, its files checked by their structure only)."""
    try:
        rundir.write_marker(directory, run_id=run_id, sealed=True)
    except OSError as exc:
        progress.warn(
            f"{directory / layout.MARKER} could not be sealed ({exc.strerror}): "
            "its files will be checked by their structure only"
        )


def write_failed(sim, spec, partial, run_dir, exc):
    """The error for a run whose files could not be written (a full disk, a file-size
    limit, a file system gone read-only): every file is closed with exactly the frames
    written before the failure, and nothing more is attempted there."""
    abandon_all(
        sim.writers, partial, {layout.STATUS_ATTR: "failed", "error": str(exc), "steps": sim.step}
    )
    with contextlib.suppress(OSError):
        rundir.write_marker(partial, run_id=spec.run_id, sealed=True)
    frames = ", ".join(f"{w.filename} {w.file.n}" for w in sim.writers if w.file is not None)
    last = sim.checkpointer.last_step
    how = (
        f"free some space, then continue from its checkpoint at step {last} with: sphswe "
        f"run --resume {run_dir}"
        if last
        else "free some space and start it again"
    )
    return SphsweError(
        f"writing the run failed at step {sim.step}: {exc}. The files in "
        f"{partial} are intact and hold the frames written before it "
        f"({frames}); {how}"
    )


def drive(sim, spec, partial, run_dir, progress, record_first=False):
    """Run ``sim``, checkpoint and close its files however it ends, rename the directory."""
    core_before, steps_before = sim.timers["core_s"], sim.step
    status, message = "interrupted", None
    try:
        with _stop_on_signals(sim):
            consistent = True
            try:
                status, message = sim.run(record_first=record_first)
            except KeyboardInterrupt:
                # a second signal, or Ctrl-C without a handler: the state may be between
                # two stages of a step, so the last checkpoint stands
                status, message = "interrupted", f"interrupted during step {sim.step + 1}"
                consistent = False
            if consistent and status != "unstable" and sim.checkpointer.last_step != sim.step:
                sim.checkpointer.save(sim)
    except OSError as exc:
        raise write_failed(sim, spec, partial, run_dir, exc) from None
    finally:
        progress.close()
    wall = sim.checkpointer.wall_time()
    n = sim.stepper.state.n
    core_s = sim.timers["core_s"]
    run_core = core_s - core_before
    attrs = {
        "steps": sim.step,
        "wall_time_s": wall,
        "core_time_s": core_s,
        "particle_steps_per_second": n * (sim.step - steps_before) / run_core
        if run_core > 0
        else 0.0,
        "force_evaluations": sim.stepper.force_evaluations,
    }
    if message:
        attrs["error" if status == "unstable" else "stop_reason"] = message
    health, flagged = sim.diagnostics.health.attrs()
    attrs.update(health)
    if status == "complete" and flagged:
        status = layout.COMPLETE_WITH_WARNINGS
    close_all(sim.writers, {**attrs, layout.STATUS_ATTR: status})
    if status.startswith("complete") and spec.compress != "none":
        compress_all(sim.writers, partial, progress.warn)
    _seal(spec.run_id, partial, progress)
    if run_dir.exists():
        try:
            rundir.remove_run(run_dir)
        except InputError as exc:
            raise SphsweError(
                f"the run ended ({status}) and its files are in {partial}, but "
                f"{run_dir} cannot be replaced: {exc}"
            ) from None
    partial.rename(run_dir)
    result = RunResult(
        run_dir=run_dir,
        status=status,
        message=message,
        steps=sim.step,
        particles=n,
        dt=sim.stepper.dt,
        breakdown=sim.breakdown(wall),
        force_evaluations=sim.stepper.force_evaluations,
    )
    hint = f"resume with: sphswe run --resume {run_dir}"
    if status == "unstable":
        raise UnstableRunError(
            f"run stopped: numerically unstable: {message}; the files in "
            f"{run_dir} hold every frame up to the last good one",
            run_dir=run_dir,
        )
    if status == "interrupted":
        raise InterruptedRun(
            f"run {message}; the files in {run_dir} hold every frame written before it",
            run_dir=run_dir,
            hint=hint,
            signum=sim.stop_signal or signal.SIGINT,
        )
    return result

"""Checkpoints: the full float64 state of a run, written atomically, the last few kept.

A checkpoint is one ``.npz`` file (numpy arrays only, no pickles) in ``RUN/checkpoints/``,
named by its step. It holds what the next step depends on, so that a run resumed from it
continues bit for bit as the uninterrupted run (same thread count):

* the particles in storage order with their identities (positions, velocities, masses, PV
  labels), the step count and time, the stepper's cached force (first-same-as-last);
* tracer loops with their current points, velocities and forces; particle chains' members
  and unwrapped positions; the loops' order in the scenario;
* the reference energies of the relative changes, each file's record count, the time spent
  so far;
* the resolved scenario (YAML) and the run plan (JSON) it belongs to.

No random numbers are drawn while a run steps (the seed acts on the initial state only), so
there is no generator state to save; the seed is in the stored scenario.

Writing: a temporary file in the same directory, flushed and fsynced, then renamed over
the final name and the directory fsynced; a crash at any moment leaves the previous
checkpoints intact.
"""

import os
import re
import time
from pathlib import Path

import numpy as np

from . import layout

_NAME = re.compile(r"^step-(\d{10})\.npz$")


def checkpoint_dir(run_dir):
    return Path(run_dir) / layout.CHECKPOINTS


def list_checkpoints(run_dir):
    """The checkpoint files of a run, oldest first."""
    d = checkpoint_dir(run_dir)
    if not d.is_dir():
        return []
    found = sorted((int(m.group(1)), p) for p in d.iterdir() if (m := _NAME.match(p.name)))
    return [p for _, p in found]


def latest(run_dir):
    """The newest checkpoint file of a run, or ``None``."""
    found = list_checkpoints(run_dir)
    return found[-1] if found else None


def load(path):
    """A checkpoint as a dict of arrays."""
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def text(data, key):
    """A string saved in a checkpoint."""
    return str(data[key][()])


def _fsync_dir(directory):
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path, arrays):
    """Write ``arrays`` to ``path`` (npz) so that the file is either absent or complete."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:  # a full disk or a signal: no half-written file stays behind
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)
    _fsync_dir(path.parent)


class Checkpointer:
    """Saves a :class:`~.simulation.Simulation` every ``every_steps`` steps and/or every
    ``every_minutes`` of wall-clock time into ``run_dir/checkpoints``, keeping ``keep``.

    ``extra`` maps names to strings saved beside the state (the scenario and the plan).
    """

    def __init__(self, run_dir, *, every_steps=None, every_minutes=None, keep=2, extra=None):
        self.directory = checkpoint_dir(run_dir)
        self.every_steps = int(every_steps) if every_steps else None
        self.every_seconds = 60.0 * every_minutes if every_minutes else None
        self.keep = int(keep)
        self.extra = dict(extra or {})
        self.last_time = time.monotonic()
        self.last_step = None
        self.started = time.perf_counter()
        self.wall_offset = 0.0  # wall time of the run's earlier sessions

    def next_after(self, step):
        if self.every_steps is None:
            return float("inf")
        return (step // self.every_steps + 1) * self.every_steps

    def due(self, step):
        if step == self.last_step:
            return False
        if self.every_steps is not None and step % self.every_steps == 0:
            return True
        return self.every_seconds is not None and \
            time.monotonic() - self.last_time >= self.every_seconds

    def save(self, sim):
        """Write a checkpoint of ``sim`` at its current step; returns the file."""
        step = sim.step
        data = sim.checkpoint()
        data["timers_wall_s"] = np.float64(self.wall_offset + time.perf_counter() - self.started)
        for key, value in self.extra.items():
            data[key] = np.array(value)
        self.directory.mkdir(exist_ok=True)
        path = self.directory / f"step-{step:010d}.npz"
        write_atomic(path, data)
        self.last_step = step
        self.last_time = time.monotonic()
        for old in list_checkpoints(self.directory.parent)[:-self.keep]:
            old.unlink(missing_ok=True)
        return path

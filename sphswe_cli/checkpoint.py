"""Checkpoints: the full state of a run (in its precision), written atomically, the last
few kept, each verified before it is trusted.

A checkpoint is one ``.npz`` file (numpy arrays only, no pickles) in ``RUN/checkpoints/``,
named by its step. It holds what the next step depends on, so that a run resumed from it
continues bit for bit as the uninterrupted run (same thread count):

* the particles in storage order with their identities (positions, velocities, masses, PV
  labels), the step count and time, the stepper's cached force (first-same-as-last);
* tracer loops with their current points, velocities and forces; particle chains' members
  and unwrapped positions; the loops' order in the scenario;
* the reference energies of the relative changes, each file's record count, the time spent
  so far;
* the resolved scenario (YAML) and the run plan (JSON) it belongs to, and the run's
  identity (``run_id``, as in the run directory's marker);
* for each output file, the SHA-256 of the last record written (``last_record_FILE``);
* a SHA-256 of all of the above (``digest``).

:func:`choose` picks the newest checkpoint that passes every check (its digest, finite
state, the run's identity and scenario, each file holding the records it counted, the last
one unchanged) and names each one it passes over and why.

No random numbers are drawn while a run steps (the seed acts on the initial state only), so
there is no generator state to save; the seed is in the stored scenario.

Writing: a temporary file in the same directory, flushed and fsynced, then renamed over
the final name and the directory fsynced; a crash at any moment leaves the previous
checkpoints intact.
"""

import hashlib
import os
import re
import time
import zipfile
import zlib
from pathlib import Path

import netCDF4
import numpy as np

from . import layout, rundir
from .errors import InputError
from .io import netcdf
from .scenario import yaml12
from .scenario.resolve import parse_yaml, resolve
from .schedules import AnyOf, Every, WallTimeInterval

DIGEST = "digest"
#: the scenario keys a resume may change: how long to run, and how often to checkpoint
RESUMABLE_KEYS = ("time.t_end", "time.steps", "checkpoint.")
#: float entries that may hold NaN by design (a sentinel for "none")
_NAN_ALLOWED = ("refine_length",)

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


class BadCheckpoint(Exception):
    """A checkpoint that cannot be trusted; the message says why."""


def digest(data):
    """SHA-256 (hex) of a checkpoint's arrays (all but the digest itself), by name."""
    h = hashlib.sha256()
    for key in sorted(data):
        if key == DIGEST:
            continue
        a = np.asarray(data[key])
        if a.dtype.kind in "US":
            a = np.asarray(str(a[()]).encode("utf-8", "surrogatepass"))
        elif a.dtype.byteorder not in ("=", "|"):
            a = a.astype(a.dtype.newbyteorder("="))
        h.update(f"{key}:{a.dtype.str}:{a.shape};".encode("utf-8", "surrogatepass"))
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def load_verified(path):
    """A checkpoint as a dict of arrays, after checking that it reads whole, that its
    digest matches its contents and that its state is finite; :class:`BadCheckpoint`
    saying what is wrong."""
    try:
        data = load(path)
    except (
        OSError,
        ValueError,
        EOFError,
        KeyError,
        zipfile.BadZipFile,
        zlib.error,
        RuntimeError,
        UnicodeDecodeError,
    ) as exc:
        raise BadCheckpoint(f"it cannot be read ({type(exc).__name__}: {exc})") from None
    if DIGEST not in data:
        raise BadCheckpoint("it has no digest (written by an older sphswe, or not a checkpoint)")
    if text(data, DIGEST) != digest(data):
        raise BadCheckpoint(
            "its contents do not match its digest (changed or damaged since it was written)"
        )
    for key, a in data.items():
        if a.dtype.kind in "fc" and not key.endswith(_NAN_ALLOWED) and not np.all(np.isfinite(a)):
            raise BadCheckpoint(f"its {key} holds non-finite values")
    if "state_nstep" not in data or "plan" not in data or "scenario" not in data:
        raise BadCheckpoint("it lacks the state, the scenario or the plan")
    return data


def resumable_key(key):
    """Whether a resume may change the scenario's ``key`` (:data:`RESUMABLE_KEYS`)."""
    return any(key == k or (k.endswith(".") and key.startswith(k)) for k in RESUMABLE_KEYS)


def resumed_scenario(data, overrides, where):
    """The ``(scenario, params)`` a checkpoint's run continues with: its stored scenario
    with ``overrides`` of :data:`RESUMABLE_KEYS` only (a new ``time.t_end`` or
    ``time.steps`` replaces both)."""
    keys = [item.split("=", 1)[0].strip() for item in overrides]
    for key in keys:
        if not resumable_key(key):
            raise InputError(
                f"--set {key}: a resumed run keeps its scenario; only "
                "time.t_end, time.steps and checkpoint.* may change"
            )
    stored = parse_yaml(text(data, "scenario"), where)
    if "time.t_end" in keys:
        stored.setdefault("time", {})["steps"] = None
    if "time.steps" in keys:
        stored.setdefault("time", {})["t_end"] = None
    return resolve(stored, overrides, where)


def _comparable_scenario(scenario_text):
    """The scenario as a flat mapping, without the keys a resume may change."""
    try:
        data = yaml12.load(scenario_text) or {}
    except Exception:  # noqa: BLE001 - any unreadable text simply differs
        return {"<unreadable>": scenario_text}
    flat = {}

    def walk(d, prefix):
        for k, v in d.items() if isinstance(d, dict) else ():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                walk(v, key + ".")
            else:
                flat[key] = v

    walk(data, "")
    return {k: v for k, v in flat.items() if not resumable_key(k)}


def _check_run(data, run_id, scenario_text):
    if run_id is not None:
        mine = text(data, "run_id") if "run_id" in data else None
        if mine != run_id:
            raise BadCheckpoint(
                f"it belongs to another run (run_id {mine}, where this run is {run_id})"
            )
    if scenario_text is not None:
        a, b = _comparable_scenario(text(data, "scenario")), _comparable_scenario(scenario_text)
        if a != b:
            key = next(k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k))
            raise BadCheckpoint(
                f"its scenario differs from the run's files at {key} "
                f"({a.get(key)!r} against {b.get(key)!r})"
            )


def _check_records(data, files, cache):
    """Each output file holds the records the checkpoint counted, whole, the last one as
    it was when the checkpoint was written."""

    for key in sorted(data):
        if not key.startswith("records_"):
            continue
        name = key[len("records_") :]
        n = int(data[key])
        path = Path(files) / name
        if n == 0:
            continue
        if not path.is_file():
            raise BadCheckpoint(f"{path} is missing (the checkpoint counted {n} records)")
        short = netcdf.classic_shortfall(path, n)
        if short:
            raise BadCheckpoint(f"{path} is damaged: {short}")
        want = text(data, f"last_record_{name}") if f"last_record_{name}" in data else None
        if (name, n) not in cache:
            try:
                with netCDF4.Dataset(path) as ds:
                    tdim = netcdf._record_dimension(ds)
                    have = len(ds.dimensions[tdim])
                    if have < n:
                        cache[name, n] = f"it holds {have} records where {n} were written"
                    else:
                        tv = ds[tdim]
                        tv.set_auto_mask(False)
                        t = np.asarray(tv[:n], float)
                        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
                            cache[name, n] = "its time axis is not increasing"
                        else:
                            cache[name, n] = ("digest", netcdf.record_digest(ds, n - 1))
            except (OSError, RuntimeError, ValueError, KeyError, IndexError, StopIteration) as exc:
                cache[name, n] = f"it cannot be read ({exc})"
        got = cache[name, n]
        if isinstance(got, str):
            raise BadCheckpoint(f"{path} is damaged: {got}")
        if want is not None and got[1] != want:
            raise BadCheckpoint(
                f"record {n - 1} of {path} differs from the one the checkpoint saw written"
            )


def choose(files, *, run_id=None, scenario_text=None):
    """``(path, data, passed_over)``: the newest checkpoint of the run in ``files`` that can
    be trusted (:func:`load_verified`, the run's ``run_id`` and scenario, and the records
    of every file, see the module docstring); ``passed_over`` lists ``"file: why"`` for
    each newer one rejected. :class:`InputError` naming each checkpoint and why, where none
    can be trusted."""
    rejected, cache = [], {}
    for path in reversed(list_checkpoints(files)):
        try:
            data = load_verified(path)
            _check_run(data, run_id, scenario_text)
            _check_records(data, files, cache)
        except BadCheckpoint as exc:
            rejected.append(f"{path}: {exc}")
            continue
        return path, data, rejected
    if not rejected:
        raise InputError(
            f"{files} has no checkpoint to resume from (it stopped before its "
            "first one); start it again"
        )
    raise InputError(
        "no checkpoint of the run can be trusted, so it is not resumed: " + "; ".join(rejected)
    )


def trusted(path, files, warn):
    """``(marker, checkpoint path, data)``: what a resume of ``path`` (its files in
    ``files``) continues from, after the checks of :func:`choose` (a sealed run's files
    first checked against its marker); ``warn`` is told of each newer checkpoint passed
    over."""
    marker = rundir.read_marker(files)
    if marker is not None and marker["sealed"]:
        rundir.verify(files)
    scenario_text = rundir.run_attribute(Path(files) / layout.DIAGNOSTICS, layout.SCENARIO_ATTR)
    if scenario_text is None:
        raise InputError(
            f"--resume {path}: {Path(files) / layout.DIAGNOSTICS} cannot be read "
            "(missing or damaged), so the run cannot be continued"
        )
    ck_path, data, passed_over = choose(
        files, run_id=marker["run_id"] if marker else None, scenario_text=scenario_text
    )
    for why in passed_over:
        warn(f"checkpoint {why}; it is passed over")
    if passed_over:
        warn(f"resuming from the older checkpoint {ck_path}")
    return marker, ck_path, data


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
    """Saves a :class:`~.simulation.Simulation` into ``run_dir/checkpoints``, keeping the
    last ``keep``: one more activity of the run, on its ``schedule`` (every ``every_steps``
    steps, every ``every_minutes`` of wall-clock time, or any of the two).

    ``extra`` maps names to strings saved beside the state (the scenario and the plan).
    ``last_step``: the step of the checkpoint a resumed run starts from; ``started`` (a
    ``time.perf_counter``) and ``wall_offset``: when this session of the run began, and
    the wall time of its earlier sessions.
    """

    def __init__(
        self,
        run_dir,
        *,
        every_steps=None,
        every_minutes=None,
        keep=2,
        extra=None,
        last_step=None,
        started=None,
        wall_offset=0.0,
    ):
        self.directory = checkpoint_dir(run_dir)
        parts = []
        if every_steps:
            parts.append(Every(every_steps, at_stop=False))
        if every_minutes:
            parts.append(WallTimeInterval(60.0 * every_minutes))
        self.schedule = AnyOf(*parts)
        self.keep = int(keep)
        self.extra = dict(extra or {})
        self.last_step = last_step
        self.started = time.perf_counter() if started is None else float(started)
        self.wall_offset = float(wall_offset)

    def wall_time(self):
        """The run's wall time so far, all its sessions."""
        return self.wall_offset + time.perf_counter() - self.started

    def __call__(self, sim, frame):
        if sim.step != self.last_step:
            self.save(sim)

    def save(self, sim):
        """Write a checkpoint of ``sim`` at its current step; returns the file."""
        step = sim.step
        data = sim.checkpoint()
        data["timers_wall_s"] = np.float64(self.wall_time())
        for key, value in self.extra.items():
            data[key] = np.array(value)
        data[DIGEST] = np.array(digest(data))
        self.directory.mkdir(exist_ok=True)
        path = self.directory / f"step-{step:010d}.npz"
        write_atomic(path, data)
        self.last_step = step
        for old in list_checkpoints(self.directory.parent)[: -self.keep]:
            old.unlink(missing_ok=True)
        return path

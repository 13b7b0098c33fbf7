"""Run directories: where a run may go, the marker that shows sphswe wrote it, and the
checks its files pass before they are trusted.

A run directory ``RUN/`` (``RUN.partial/`` while it runs) carries :data:`layout.MARKER`,
a small JSON file written before anything else and rewritten when the run's files are
closed. It holds the run's identity (a random ``run_id``, also in every checkpoint), and,
once the files are closed (``"sealed": true``), each file's size and SHA-256. So:

* sphswe deletes only a directory that carries the marker and holds nothing but the files
  a run writes (:func:`check_destination`, :func:`remove_run`). Anything else, and the
  paths a typo can make dangerous (``.``, ``..``, ``/``, the working or home directory or
  an ancestor, a symbolic link, the scenario's own folder), is refused up front.
* A sealed run is read only if every file is exactly as it was closed; an unsealed one
  (running, or killed) only if every file's header, size and time axis are whole
  (:func:`verify`). A damaged file is an :class:`InputError` naming it, never a number.
"""

import contextlib
import hashlib
import json
import math
import os
import re
import uuid
from pathlib import Path

import netCDF4
import numpy as np

from . import layout
from ._version import __version__
from .errors import InputError
from .io import netcdf

MARKER_FORMAT = 1
_CHECKPOINT_NAME = re.compile(r"^\.?step-\d{10}\.npz(\.tmp)?$")
#: temporaries a run's own file operations leave for a moment beside its files
_TEMPORARY_SUFFIXES = (".truncating", ".compressing")


def strip_partial(path):
    """``RUN`` for ``RUN`` or ``RUN.partial``."""
    p = Path(path)
    if p.name.endswith(layout.PARTIAL_SUFFIX):
        return p.with_name(p.name[: -len(layout.PARTIAL_SUFFIX)])
    return p


def partial_of(run_dir):
    """``RUN.partial`` for ``RUN``."""
    run_dir = Path(run_dir)
    return run_dir.with_name(run_dir.name + layout.PARTIAL_SUFFIX)


# -- the marker ------------------------------------------------------------------------------


def file_digest(path, chunk=1 << 22):
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()


def _write_json_atomic(path, data):
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "w") as f:
            json.dump(data, f, indent=1, sort_keys=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def new_run_id():
    return uuid.uuid4().hex


def write_marker(directory, *, run_id, sealed=False):
    """Write (or rewrite) the marker of ``directory``; with ``sealed`` (the files are
    closed) the size and SHA-256 of every run file present is recorded."""
    directory = Path(directory)
    data = {
        "format": MARKER_FORMAT,
        "written_by": f"sphswe {__version__}",
        "run_id": run_id,
        "sealed": bool(sealed),
        "files": {},
    }
    if sealed:
        for name in layout.RUN_FILES:
            p = directory / name
            if p.is_file():
                data["files"][name] = {"bytes": p.stat().st_size, "sha256": file_digest(p)}
    data[_SELF] = _self_digest(data)
    _write_json_atomic(directory / layout.MARKER, data)
    return data


_SELF = "marker_sha256"


def _self_digest(data):
    """The marker's digest of its own contents (all but this key, canonical JSON)."""
    body = {k: v for k, v in data.items() if k != _SELF}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def read_marker(directory):
    """The marker of ``directory`` as a dict, ``None`` where there is none;
    :class:`InputError` naming the file where it is damaged."""
    path = Path(directory) / layout.MARKER
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path} is damaged ({exc}); the run's files cannot be verified") from None
    ok = (
        isinstance(data, dict)
        and data.get("format") == MARKER_FORMAT
        and isinstance(data.get("run_id"), str)
        and isinstance(data.get("files"), dict)
        and isinstance(data.get("sealed"), bool)
        and all(
            isinstance(v, dict)
            and isinstance(v.get("bytes"), int)
            and isinstance(v.get("sha256"), str)
            for v in data["files"].values()
        )
    )
    if not ok or data.get(_SELF) != _self_digest(data):
        raise InputError(
            f"{path} is damaged (not the marker sphswe wrote); the run's files cannot be verified"
        )
    return data


# -- where a run may be written, and what may be deleted -------------------------------------


def _protected():
    """Directories no run may replace, with why: the working and home directories (and so
    all their ancestors, the root among them)."""
    out = []
    with contextlib.suppress(OSError):
        out.append((Path.cwd().resolve(), "the working directory"))
    with contextlib.suppress(RuntimeError, OSError):
        out.append((Path.home().resolve(), "your home directory"))
    return out


def _is_within(inner, outer):
    return inner == outer or outer in inner.parents


def check_path(run_dir, *, what="output", protect=()):
    """Refuse an output path that no run may take, whatever the options: empty, ``.``,
    ``..``, the root, a symbolic link (dangling or not), the working or home directory or
    one of their ancestors, or a folder holding one of ``protect`` (the scenario). Returns
    the path."""
    text = str(run_dir)
    if not text.strip():
        raise InputError(f"{what} {text!r}: give the name of a folder for the run")
    p = Path(run_dir)
    if (
        p.name in ("", ".", "..")
        or text.rstrip("/").endswith(("/.", "/.."))
        or text.rstrip("/") in (".", "..")
    ):
        raise InputError(
            f"{what} {text!r} names an existing folder itself, not a run in "
            f"it; give a new folder for the run (e.g. {text.rstrip('/')}/run1)"
        )
    if p.is_symlink():
        raise InputError(
            f"{what} {text!r} is a symbolic link; sphswe writes a run only to "
            "a real folder (give the path it points to, or another name)"
        )
    target = p.resolve()
    for place, why in _protected():
        if _is_within(place, target):
            raise InputError(
                f"{what} {text!r} is {why} or contains it ({place}); give a new folder for the run"
            )
    for item in protect:
        with contextlib.suppress(OSError):
            item = Path(item).resolve()
            if _is_within(item, target):
                raise InputError(
                    f"{what} {text!r} holds the scenario {item}; give a new folder for the run"
                )
    return p


def _foreign_entries(directory):
    """What in ``directory`` a run does not write (names, sorted)."""
    known = set(layout.RUN_FILES) | {layout.MARKER, f".{layout.MARKER}.tmp"}
    out = []
    for entry in sorted(os.listdir(directory)):
        p = Path(directory) / entry
        if entry == layout.CHECKPOINTS and p.is_dir() and not p.is_symlink():
            out += [
                f"{entry}/{c}"
                for c in sorted(os.listdir(p))
                if not _CHECKPOINT_NAME.match(c) or not (p / c).is_file()
            ]
            continue
        name = entry
        for suffix in _TEMPORARY_SUFFIXES:
            name = name.removesuffix(suffix)
        if name not in known or p.is_symlink() or not p.is_file():
            out.append(entry)
    return out


def check_removable(directory):
    """Refuse (:class:`InputError`) to delete ``directory`` unless it is an empty folder or
    a run that sphswe wrote: the marker, and nothing but a run's own files."""
    d = Path(directory)
    if d.is_symlink() or not d.is_dir():
        raise InputError(f"{d} is not a folder that sphswe wrote; it is left alone")
    try:
        entries = os.listdir(d)
    except OSError as exc:
        raise InputError(f"cannot read {d}: {exc.strerror}") from None
    if not entries:
        return
    if not (d / layout.MARKER).is_file():
        raise InputError(
            f"{d} is not a sphswe run (it has no {layout.MARKER}); sphswe "
            "deletes only what it wrote, so --overwrite leaves it alone: "
            "remove it yourself, or write the run elsewhere"
        )
    foreign = _foreign_entries(d)
    if foreign:
        shown = ", ".join(foreign[:3]) + (
            f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        )
        raise InputError(
            f"{d} holds what no sphswe run writes ({shown}); sphswe deletes "
            "only what it wrote, so it is left alone: move those files out, or "
            "write the run elsewhere"
        )


def remove_run(directory):
    """Delete a run directory that :func:`check_removable` accepts, file by file (the
    marker last); nothing else is ever deleted."""
    d = Path(directory)
    check_removable(d)
    ck = d / layout.CHECKPOINTS
    if ck.is_dir():
        for c in os.listdir(ck):
            (ck / c).unlink(missing_ok=True)
        ck.rmdir()
    for entry in os.listdir(d):
        if entry != layout.MARKER:
            (d / entry).unlink(missing_ok=True)
    (d / layout.MARKER).unlink(missing_ok=True)
    d.rmdir()


def check_destination(run_dir, overwrite, protect=()):
    """Where a new run may be written: refuse what :func:`check_path` refuses; an existing
    ``RUN`` or ``RUN.partial`` without ``overwrite``; with it, one that is not a run sphswe
    wrote (:func:`check_removable`). The nearest existing folder above must be writable.
    Returns ``(run_dir, partial)``."""
    run_dir = check_path(run_dir, protect=protect)
    partial = partial_of(run_dir)
    if partial.is_symlink():  # (check_path refused a link at run_dir itself)
        raise InputError(f"{partial} is a symbolic link; sphswe writes a run only to a real folder")
    if run_dir.exists() and not run_dir.is_dir():
        raise InputError(f"output {run_dir} exists and is not a directory")
    if run_dir.exists() and not overwrite:
        raise InputError(
            f"output {run_dir} already exists; pass --overwrite to replace it "
            "(or --resume to continue it)"
        )
    if partial.exists() and not overwrite:
        raise InputError(
            f"{partial} exists (an interrupted or running run); pass "
            f"--resume {run_dir} to continue it or --overwrite to replace it"
        )
    if overwrite:
        for p in (run_dir, partial):
            if p.exists():
                check_removable(p)
    parent = run_dir.resolve().parent
    existing = next(p for p in (parent, *parent.parents) if p.exists())
    if not existing.is_dir():
        raise InputError(f"cannot write {run_dir}: {existing} is not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {run_dir}: the directory {existing} is not writable")
    return run_dir, partial


# -- finding and verifying runs --------------------------------------------------------------


def find_run(path):
    """The directory holding a run's files: RUN/, or RUN.partial/ if only that exists."""
    p = Path(path)
    if (p / layout.DIAGNOSTICS).is_file():
        return p
    partial = partial_of(p)
    if (partial / layout.DIAGNOSTICS).is_file():
        return partial
    suffix = "" if p.name.endswith(layout.PARTIAL_SUFFIX) else f" or in {partial}"
    raise InputError(f"{path} is not a sphswe run (no {layout.DIAGNOSTICS} in it{suffix})")


def is_run(path):
    """Whether ``path`` is a run directory (``RUN/`` or ``RUN.partial/``, or ``RUN`` of
    which only the partial directory exists)."""
    try:
        find_run(path)
        return True
    except InputError:
        return False


def completed(run_dir):
    """Whether ``run_dir`` holds a run that sphswe wrote and that ran to its end
    (``complete`` or ``complete_with_warnings``), its files intact."""
    run_dir = Path(run_dir)
    path = run_dir / layout.DIAGNOSTICS
    if run_dir.is_symlink() or not path.is_file() or not (run_dir / layout.MARKER).is_file():
        return False
    try:
        verify(run_dir)
        return _status(path) in ("complete", layout.COMPLETE_WITH_WARNINGS)
    except InputError:
        return False


def run_attribute(path, name):
    """A global attribute of a run file, ``None`` where it has none or cannot be read."""
    try:
        with netCDF4.Dataset(path) as ds:
            return ds.getncattr(name) if name in ds.ncattrs() else None
    except (OSError, RuntimeError):
        return None


def _status(path):
    return run_attribute(path, layout.STATUS_ATTR) or ""


def verify(files):
    """Check the files of a run before anything reads a number from them; returns the
    marker (``None`` for a run written before markers). Raises :class:`InputError` naming
    the damaged file.

    A sealed run (closed: complete, stopped, paused, failed): every file listed must have
    the size and SHA-256 recorded when it was closed, and no run file may be missing or
    added. An unsealed one (still running, or killed): each file must be a netCDF file
    whose data reach as far as its header says, and whose time axis is finite and
    increasing, and the files must agree on the times of the steps they share."""
    files = Path(files)
    marker = read_marker(files)
    present = [n for n in layout.RUN_FILES if (files / n).is_file()]
    if marker is not None and marker["sealed"]:
        listed = marker["files"]
        for name in sorted(set(present) | set(listed)):
            p = files / name
            if name not in listed:
                raise InputError(
                    f"{p} is not one of the files this run closed with "
                    f"({layout.MARKER} lists {', '.join(sorted(listed))}); it "
                    "is not read"
                )
            if name not in present:
                raise InputError(f"{p} is missing: the run closed with it ({layout.MARKER})")
            size = p.stat().st_size
            if size != listed[name]["bytes"]:
                raise InputError(
                    f"{p} is damaged: {size:,} bytes where the run closed it "
                    f"with {listed[name]['bytes']:,} (truncated or changed "
                    "since); it is not read"
                )
            if file_digest(p) != listed[name]["sha256"]:
                raise InputError(
                    f"{p} is damaged: its contents differ from what the run "
                    f"wrote (SHA-256 in {layout.MARKER}); it is not read"
                )
        return marker
    steps = {}
    for name in present:
        steps[name] = check_file(files / name)
    _check_shared_times(files, steps)
    return marker


_VERIFIED = {}


def _fingerprint(files):
    out = []
    for name in (*layout.RUN_FILES, layout.MARKER):
        with contextlib.suppress(OSError):
            st = (Path(files) / name).stat()
            out.append((name, st.st_size, st.st_mtime_ns))
    return tuple(out)


def verify_once(files):
    """:func:`verify`, skipped where the same files (by size and modification time) were
    verified already in this process."""
    key = str(Path(files).resolve())
    fp = _fingerprint(files)
    if _VERIFIED.get(key) == fp:
        return
    verify(files)
    _VERIFIED[key] = fp


#: the variables each run file has whatever the scenario
REQUIRED = {
    layout.DIAGNOSTICS: tuple(layout.DIAGNOSTIC_VARIABLES),
    layout.TRAJECTORIES: ("x", "y", "mass", "pv"),
    layout.GRID: ("x", "y"),
    layout.LOOPS: ("loop_x", "loop_y", layout.LOOP_NPOINTS),
}


def check_file(path):
    """Check one run file's structure (see :func:`verify`); returns ``{step: time}``."""
    path = Path(path)
    short = netcdf.classic_shortfall(path)
    if short:
        raise InputError(f"{path} is damaged: {short}; it is not read")
    try:
        with netCDF4.Dataset(path) as ds:
            if layout.SCENARIO_ATTR not in ds.ncattrs():
                raise InputError(
                    f"{path} is not a file of a sphswe run (it has no "
                    f"{layout.SCENARIO_ATTR} attribute)"
                )
            dim = next((n for n, d in ds.dimensions.items() if d.isunlimited()), None)
            if dim is None or dim not in ds.variables:
                raise InputError(f"{path} is not a file of a sphswe run (no time axis)")
            missing = [v for v in REQUIRED.get(path.name, ()) if v not in ds.variables]
            if missing:
                raise InputError(
                    f"{path} is not a {path.name} of a sphswe run (it has no "
                    f"{', '.join(missing[:4])})"
                )
            tv = ds[dim]
            tv.set_auto_mask(False)
            t = np.asarray(tv[:], dtype=float)
            step = None
            if layout.STEP in ds.variables:
                sv = ds[layout.STEP]
                sv.set_auto_mask(False)
                step = np.asarray(sv[:], dtype=np.int64)
    except (OSError, RuntimeError, ValueError, KeyError, IndexError) as exc:
        raise InputError(f"{path} cannot be read as a run file: {exc}") from None
    if t.size and not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        bad = (
            int(np.argmax(~np.isfinite(t)))
            if not np.all(np.isfinite(t))
            else int(np.argmax(np.diff(t) <= 0)) + 1
        )
        raise InputError(
            f"{path} is damaged: its time axis is not increasing at record {bad}"
            f" of {t.size} (time {t[bad]!r}); it is not read"
        )
    if step is not None and step.size and np.any(np.diff(step) <= 0):
        bad = int(np.argmax(np.diff(step) <= 0)) + 1
        raise InputError(
            f"{path} is damaged: its step axis is not increasing at record "
            f"{bad} of {step.size}; it is not read"
        )
    if step is None:
        return {}
    return dict(zip(step.tolist(), t.tolist()))


def _check_shared_times(files, steps):
    first = steps.get(layout.DIAGNOSTICS) or {}
    for name, other in steps.items():
        for k, t in other.items():
            if k in first and not math.isclose(first[k], t, rel_tol=1e-12, abs_tol=1e-300):
                raise InputError(
                    f"{files / name} and {files / layout.DIAGNOSTICS} disagree "
                    f"on the time of step {k} ({t!r} against {first[k]!r}); "
                    "the run is not read"
                )

"""Claiming a run directory for a run: the lock that keeps a second process out, the folders
made above it, the space its files need, and the run a ``--resume`` path names.

:mod:`.rundir` says where a run may go and what may be deleted; this module is what the
runner does with a directory it has been given.
"""

import contextlib
import dataclasses
import fcntl
import os
import platform
import shutil
from pathlib import Path

from . import checkpoint, layout, rundir
from .errors import InputError
from .plan import DISK_REFUSE, DISK_WARN


@contextlib.contextmanager
def parents(run_dir):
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
    what = (
        f"the run would write about {need / 2**30:.3g} GiB ({plan.steps // plan.output_every}"
        f" output frames of {plan.particles:,} particles and a {plan.grid_shape[0]} x "
        f"{plan.grid_shape[1]} grid, and its checkpoints) and {parent} has "
        f"{free / 2**30:.3g} GiB free"
    )
    if need > DISK_REFUSE * free:
        raise InputError(
            f"{what}; write less (a larger output.every_steps, fewer "
            "output.particle_fields, output.trajectories or output.grid false, "
            "output.dtype float32) or write elsewhere"
        )
    if need > DISK_WARN * free:
        return dataclasses.replace(
            plan, warnings=plan.warnings + (f"{what}: more than half of it",)
        )
    return plan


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
        raise InputError(
            f"cannot lock {p}: {path} is not a lock file sphswe wrote; it is left alone"
        )
    try:
        f = open(path, "a+")
    except OSError as exc:
        raise InputError(f"cannot write {p}: {exc}") from None
    f.seek(0)
    held = f.read(200)
    if held and not held.startswith(_LOCK_TEXT):  # a file of the user's by that name
        f.close()
        raise InputError(
            f"cannot lock {p}: {path} is not a lock file sphswe wrote; it is "
            "left alone (rename it, or write the run elsewhere)"
        )
    try:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            raise InputError(
                f"{p} is being written by {holder} (lock {path}); wait for it to "
                "end, or stop it (SIGINT or SIGTERM), before writing there"
            ) from None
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


def locked_by(run_dir):
    """Who holds the lock of ``run_dir`` (the text :func:`run_lock` wrote), or None when no
    live process does."""
    p = rundir.strip_partial(run_dir)
    path = p.parent / f".{p.name}.lock"
    if path.is_symlink() or not path.is_file():
        return None
    try:
        f = open(path)
    except OSError:
        return None
    with f:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return f.read(200).strip() or "another process"
        fcntl.flock(f, fcntl.LOCK_UN)
        return None


def find_resumable(path):
    """``(run_dir, directory holding the files)`` for ``RUN`` or ``RUN.partial``."""
    if not str(path).strip():
        raise InputError("--resume '': give the run directory to continue")
    p = rundir.strip_partial(path)
    partial = rundir.partial_of(p)
    for q in (p, partial):
        if q.is_symlink():
            raise InputError(
                f"--resume {path}: {q} is a symbolic link; give the run directory it points to"
            )
    if partial.is_dir() and p.exists():
        raise InputError(f"both {p} and {partial} exist; remove the one you do not want to resume")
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
        run, files = find_resumable(run_dir)
    except InputError:
        return False
    return (
        (files / layout.MARKER).is_file()
        and checkpoint.latest(files) is not None
        and (files == rundir.partial_of(run) or not rundir.completed(files))
    )

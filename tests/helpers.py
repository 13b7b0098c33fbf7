"""Helpers shared by the tests (fixtures stay in the conftest modules; the fuzz tests'
harness is :mod:`tests.fuzz.harness`).

Scenes: :func:`make_scene` builds a small lattice scene through the API, with the velocity
and mass fields :func:`swirl` and :func:`bumpy_mass`; :func:`periodic_diff` compares
positions. The CLI: :func:`cli` runs it in-process, :func:`cli_subprocess` in a fresh
interpreter, :data:`SMALL` is a scenario of 400 particles and 20 steps, :func:`tree` a
snapshot of a directory and :func:`wait_for_records` waits on another process's file.
"""

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
from click.testing import CliRunner

from sphswe_cli import core
from sphswe_cli.cli import main


def make_scene(
    nx=16,
    ny=16,
    *,
    kernel="wendland_c2",
    support=2.5,
    c0=1.0,
    f0=0.0,
    momentum="3.6",
    lattice="hex",
    mass=None,
    vel=None,
    jitter=0.0,
    seed=0,
    tolerance=None,
    **kernel_params,
):
    """A scene on a lattice of unit nearest spacing.

    ``support`` is in mean spacings; ``mass(x, y, Lx, Ly)`` gives each particle's depth
    factor (the mass is that times the cell area); ``vel(x, y, Lx, Ly)`` returns (u, v).
    A periodic kernel is summed spectrally, to ``tolerance``; any other directly.
    """
    if lattice == "hex":
        Lx, Ly = core.hex_box(nx, ny, 1.0)
        pos = core.hex_lattice(nx, ny, Lx, Ly)
    else:
        Lx, Ly = float(nx), float(ny)
        pos = core.square_lattice(nx, ny, Lx, Ly)
    n = pos.shape[0]
    spacing = core.mean_spacing(n, Lx, Ly)
    if jitter:
        pos = pos + jitter * spacing * np.random.default_rng(seed).uniform(-1, 1, pos.shape)
    cell = Lx * Ly / n
    m = np.full(n, cell) if mass is None else cell * mass(pos[:, 0], pos[:, 1], Lx, Ly)
    v = np.zeros((n, 2)) if vel is None else np.column_stack(vel(pos[:, 0], pos[:, 1], Lx, Ly))
    k = core.make_kernel(kernel, support * spacing, **kernel_params)
    model = core.Model(
        Lx=Lx,
        Ly=Ly,
        kernel=k,
        c0=c0,
        f0=f0,
        momentum=momentum,
        evaluation="spectral" if k.periodic else "direct",
        tolerance=tolerance,
    )
    state = core.State.from_arrays(pos, v, m, box=(Lx, Ly))
    return model, state


def swirl(amp=0.1):
    """A smooth, divergent and rotational periodic velocity field ``vel(x, y, Lx, Ly)``."""

    def vel(x, y, Lx, Ly):
        u = amp * (np.sin(2 * math.pi * y / Ly) + 0.5 * np.cos(2 * math.pi * x / Lx))
        v = amp * (np.cos(2 * math.pi * x / Lx) + 0.3 * np.sin(4 * math.pi * y / Ly))
        return u, v

    return vel


def bumpy_mass(ratio=4.0):
    """Depth factor varying smoothly between 1 and ``ratio`` (masses of that ratio)."""

    def mass(x, y, Lx, Ly):
        s = np.sin(2 * math.pi * x / Lx) * np.cos(2 * math.pi * y / Ly)
        return 1.0 + (ratio - 1.0) * 0.5 * (1.0 + s)

    return mass


def periodic_diff(a, b, Lx, Ly):
    """Minimum-image difference of two (N, 2) position arrays."""
    d = a - b
    d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
    d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
    return d


SMALL = """\
name: small test
particles:
  count: 400
time:
  steps: 20
output:
  every_steps: 10
diagnostics:
  every_steps: 5
"""


def cli(*args):
    """Run the CLI in-process; returns the click Result (stdout and stderr separate)."""
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=True)


def cli_subprocess(*args, cwd=None, timeout=300):
    env = dict(os.environ)
    return subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=env,
    )


def wait_for_records(path, n, timeout=120.0):
    """Wait until the netCDF file ``path`` (being written by another process) holds ``n``
    records; returns how many it holds."""
    deadline = time.time() + timeout
    size = 0
    while time.time() < deadline:
        try:
            with netCDF4.Dataset(path) as ds:
                size = ds.dimensions["time"].size
        except (OSError, FileNotFoundError):
            size = 0
        if size >= n:
            break
        time.sleep(0.2)
    return size


def tree(path):
    """A snapshot of a directory tree (names, sizes and mtimes) to show nothing changed."""
    path = Path(path)
    if not path.exists():
        return None
    return sorted(
        (str(p.relative_to(path)), p.stat().st_size, p.stat().st_mtime_ns) for p in path.rglob("*")
    )

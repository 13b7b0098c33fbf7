"""Shared builders for the tests: small hexagonal-lattice scenes, built through the API."""

import math
import os

# `make test` runs the suite in one process per core (pytest-xdist). Each worker steps on one
# thread unless a test asks for more (the tests that compare thread counts set their own, and
# the CLI reads OMP_NUM_THREADS), so that two workers' parallel loops do not oversubscribe
# the cores: a parallel loop waits for its slowest thread.
WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if WORKER:
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sphswe_cli import core  # noqa: E402


@pytest.fixture(autouse=True)
def _one_thread_per_worker():
    if WORKER:
        import numba

        numba.set_num_threads(1)


def make_scene(nx=16, ny=16, *, kernel="wendland_c2", support=2.5, c0=1.0, f0=0.0,
               momentum="3.6", lattice="hex", mass=None, vel=None, jitter=0.0, seed=0,
               tolerance=None, **kernel_params):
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
    model = core.Model(Lx=Lx, Ly=Ly, kernel=k, c0=c0, f0=f0, momentum=momentum,
                       evaluation="spectral" if k.periodic else "direct", tolerance=tolerance)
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


@pytest.fixture
def scene():
    return make_scene

"""Cell-list sums equal the all-pairs reference to 1e-12 (docs/model.md §2)."""

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core import forces
from sphswe_cli.core.neighbours import CellList, grid_shape

LX, LY = 10.0, 7.0


def positions(kind, n, rng):
    if kind == "random":
        return np.column_stack([rng.uniform(0, LX, n), rng.uniform(0, LY, n)])
    if kind == "lattice":
        side = int(np.sqrt(n))
        return core.square_lattice(side, side, LX, LY)
    if kind == "edges":  # crowd the four periodic edges and corners
        x = np.concatenate([rng.uniform(0, 0.3, n // 2), rng.uniform(LX - 0.3, LX, n - n // 2)])
        y = np.concatenate([rng.uniform(LY - 0.2, LY, n // 3), rng.uniform(0, 0.2, n - n // 3)])
        return np.column_stack([x, rng.permutation(y)])
    raise ValueError(kind)


def cell_sums(x, y, mass, kernel, c0):
    cl = CellList(x.size, kernel.support, LX, LY)
    cl.build(x, y, mass)
    a36 = np.empty(x.size), np.empty(x.size)
    a37 = np.empty(x.size), np.empty(x.size)
    h = np.empty(x.size)
    forces.accelerations(cl, kernel, c0, "3.6", mass, *a36)
    forces.accelerations(cl, kernel, c0, "3.7", mass, *a37)
    forces.depth_at_particles(cl, kernel, mass, h)
    return np.array(a36), np.array(a37), h


def direct_sums(x, y, mass, kernel, c0):
    kargs = (kernel.support, kernel.kind, kernel.params)
    a36 = np.empty(x.size), np.empty(x.size)
    a37 = np.empty(x.size), np.empty(x.size)
    h = np.empty(x.size)
    forces.accel_direct(x, y, mass, LX, LY, *kargs, c0, False, *a36)
    forces.accel_direct(x, y, mass, LX, LY, *kargs, c0, True, *a37)
    forces.depth_direct(x, y, mass, LX, LY, *kargs, h)
    return np.array(a36), np.array(a37), h


def rel_err(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("kind", ["random", "lattice", "edges"])
@pytest.mark.parametrize("support", [0.45, 1.3, 2.4, 2.9, 3.4999])  # the last: just under LY/2
@pytest.mark.parametrize(
    "kernel_name", ["wendland_c2", "wendland_c4", "cubic_spline", "gaussian", "imq"]
)
def test_cell_list_matches_all_pairs(kind, support, kernel_name):
    rng = np.random.default_rng(7)
    pos = positions(kind, 900, rng)
    x, y = pos[:, 0].copy(), pos[:, 1].copy()
    mass = rng.uniform(1.0, 4.0, x.size)  # unequal masses: (3.6) and (3.7) differ
    kernel = core.make_kernel(kernel_name, support)
    got = cell_sums(x, y, mass, kernel, c0=2.0)
    ref = direct_sums(x, y, mass, kernel, c0=2.0)
    for g, r in zip(got, ref):
        assert rel_err(g, r) < 1e-12
    assert rel_err(got[0], got[1]) > 1e-3  # the two forms really differ here


def test_cells_are_at_least_the_support_wide():
    assert grid_shape(3.4999, LX, LY) == (2, 2)  # a block lists each cell with two shifts
    assert grid_shape(1.0, LX, LY) == (10, 7)
    assert grid_shape(0.3, LX, LY) == (33, 23)
    with pytest.raises(ValueError, match="below half the shorter box side"):
        grid_shape(3.5, LX, LY)


def test_counting_sort_is_a_stable_permutation():
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, LX, 500), rng.uniform(0, LY, 500)
    cl = CellList(500, 1.0, LX, LY)
    cl.build(x, y, np.ones(500))
    assert np.array_equal(np.sort(cl.order), np.arange(500))
    cells = cl.cell_of[cl.order]
    assert np.all(np.diff(cells) >= 0)
    for c in np.unique(cells):  # stable inside every cell
        assert np.all(np.diff(cl.order[cells == c]) > 0)
    assert np.array_equal(cl.xs, x[cl.order])


@pytest.mark.parametrize("momentum", ["3.6", "3.7"])
@pytest.mark.parametrize(
    "kernel_name, precision",
    [
        ("wendland_c2", "float64"),
        ("gaussian", "float64"),
        ("cubic_spline", "float64"),
        ("wendland_c2", "float32"),
    ],
)
def test_a_nan_velocity_is_still_caught_under_the_gathers_fastmath(
    momentum, kernel_name, precision
):
    # the gathers are compiled with fastmath but without nnan/ninf: a NaN injected into one
    # velocity must reach the run's non-finite check (and spreads to the neighbours' sums,
    # not optimised away as "impossible")
    pos = core.hex_lattice(20, 20, *core.hex_box(20, 20, 1.0))
    Lx, Ly = core.hex_box(20, 20, 1.0)
    model = core.Model(
        Lx=Lx, Ly=Ly, kernel=core.make_kernel(kernel_name, 3.0), c0=1.0, momentum=momentum
    )
    state = core.State.from_arrays(pos, np.zeros_like(pos), np.ones(len(pos)), box=(Lx, Ly))
    state = state.astype(precision, box=(Lx, Ly))
    stepper = core.Stepper(model, state, dt=0.05)
    stepper.step(2)
    assert core.all_finite(state.x, state.y, state.u, state.v)
    state.u[7] = np.nan
    stepper.step(3)
    assert not core.all_finite(state.x, state.y, state.u, state.v)
    assert not core.all_finite(state.u) and not core.all_finite(state.x)
    assert 1 < np.count_nonzero(~np.isfinite(state.u)) < state.n  # a NaN force nearby
    assert not np.isfinite(core.diagnostics(stepper)["E"])  # the diagnostics' check too

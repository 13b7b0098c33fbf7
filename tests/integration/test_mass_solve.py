"""The interpolate-mass solve on a matrix that is not positive definite: the cubic spline at
4 spacings, whose Fourier transform changes sign, gives an indefinite kernel matrix, and
the solve (MINRES) must still return the exact masses. (Conjugate gradients stall there at
a relative residual of 1e-7.)"""

import numpy as np
import pytest

from sphswe_cli import initial
from sphswe_cli.plan import _kernel, make_plan
from sphswe_cli.scenario.resolve import resolve


@pytest.mark.parametrize("support,indefinite", [(2.4, False), (4.0, True)])
def test_interpolate_masses_solves_an_indefinite_kernel_matrix(support, indefinite):
    sc, params = resolve(
        {"particles": {"count": 900}, "kernel": {"type": "cubic_spline", "support": support}}
    )
    plan = make_plan(sc, params)
    kernel, _ = _kernel(sc, plan.spacing, plan.support)
    nx, ny = plan.lattice_shape
    pos = initial.lattice_points("hex", nx, ny, 1.0, 1.0)
    d = pos[:, None, :] - pos[None, :, :]
    d -= np.round(d)
    W = kernel.value(np.hypot(d[..., 0], d[..., 1]).ravel()).reshape(d.shape[:2])
    eig = np.linalg.eigvalsh(W)
    assert (eig.min() < 0) == indefinite  # the premise, measured
    rng = np.random.default_rng(1)
    area = 1.0 / pos.shape[0]
    exact = area * (1.0 + 0.3 * rng.uniform(-1, 1, pos.shape[0]))  # rough: every mode
    target = W @ exact
    m, _, residual = initial.interpolated_masses(
        plan.model(sc), pos, target, np.full_like(exact, area), 1e-10
    )
    assert residual < 1e-9
    # the error bound: relative residual times the condition number (1e5 at 4 spacings)
    cond = np.abs(eig).max() / np.abs(eig).min()
    assert np.max(np.abs(m - exact)) / area < max(1e-9, 10 * residual * cond)
    assert np.max(np.abs(m - exact)) / area < 1e-5


def _dense(kernel, pos):
    """The kernel matrix by all pairs (minimum image in the unit box), in numpy."""
    d = pos[:, None, :] - pos[None, :, :]
    d -= np.round(d)
    return kernel.value(np.hypot(d[..., 0], d[..., 1]).ravel()).reshape(d.shape[:2])


@pytest.mark.parametrize("lattice", ["hex", "square"])
@pytest.mark.parametrize(
    "kernel",
    [
        {"type": "cubic_spline", "support": 4.0},
        {"type": "gaussian", "order": 4, "width": 3.0, "support": 5.5},
        pytest.param({"type": "gaussian", "order": 8, "width": 1.5}, marks=pytest.mark.slow),
    ],
)
def test_the_lattice_solve_is_exact_where_minres_struggles(lattice, kernel):
    """On an unjittered lattice the kernel matrix is block-circulant: its FFT solve
    reproduces a known mass field (rough: every mode) against the dense matrix, including
    the wide and indefinite kernels whose matrices are nearly singular."""
    sc, params = resolve(
        {"particles": {"count": 900, "lattice": lattice}, "kernel": kernel, "time": {"cfl": 0.1}}
    )  # a high order's omega_max is higher
    plan = make_plan(sc, params)
    model = plan.model(sc)
    nx, ny = plan.lattice_shape
    pos = initial.lattice_points(lattice, nx, ny, 1.0, 1.0)
    W = _dense(model.kernel, pos)
    rng = np.random.default_rng(3)
    area = 1.0 / pos.shape[0]
    exact = area * (1.0 + 0.3 * rng.uniform(-1, 1, pos.shape[0]))
    target = W @ exact
    m, conditioning = initial.lattice_mass_solve(model, lattice, nx, ny, pos, target)
    eig = np.abs(np.linalg.eigvalsh(W))
    assert conditioning == pytest.approx(eig.min() / eig.max(), rel=1e-6)
    assert np.linalg.norm(W @ m - target) / np.linalg.norm(target) < 1e-13
    assert np.max(np.abs(m - exact)) / area < max(1e-12, 1e-14 / conditioning)


def test_the_lattice_solve_of_a_periodic_kernel_uses_its_exact_transform():
    """The periodic Gaussian of order 6, 3 spacings wide (MINRES on the spectral sums
    stalled at a relative residual of 8.6e-8 on the balanced vortex): the FFT solve's
    residual, measured by spectral sums to 1e-12, is at rounding."""
    from sphswe_cli import core

    sc, params = resolve(
        {
            "particles": {"count": 1024},
            "kernel": {"type": "periodic_gaussian", "order": 6, "width": 3.0, "tolerance": 1e-6},
        }
    )
    plan = make_plan(sc, params)
    model = plan.model(sc)
    nx, ny = plan.lattice_shape
    pos = initial.lattice_points("hex", nx, ny, 1.0, 1.0)
    target = 1.0 + 0.01 * np.sin(2 * np.pi * pos[:, 0]) * np.cos(4 * np.pi * pos[:, 1])
    m, conditioning = initial.lattice_mass_solve(model, "hex", nx, ny, pos, target)
    assert conditioning < 1e-6  # nearly singular: the premise
    tight = core.Model(
        Lx=1.0, Ly=1.0, kernel=model.kernel, c0=1.0, evaluation="spectral", tolerance=1e-12
    )
    state = core.State.from_arrays(pos, np.zeros_like(pos), m, box=(1.0, 1.0))
    h = core.make_sums(model=tight, state=state).depth_at_particles()
    assert np.linalg.norm(h - target) / np.linalg.norm(target) < 1e-10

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
    sc, params = resolve({"particles": {"count": 900},
                          "kernel": {"type": "cubic_spline", "support": support}})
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
    m, _, residual = initial.interpolated_masses(plan.model(sc), pos, target,
                                                          np.full_like(exact, area), 1e-10)
    assert residual < 1e-9
    # the error bound: relative residual times the condition number (1e5 at 4 spacings)
    cond = np.abs(eig).max() / np.abs(eig).min()
    assert np.max(np.abs(m - exact)) / area < max(1e-9, 10 * residual * cond)
    assert np.max(np.abs(m - exact)) / area < 1e-5

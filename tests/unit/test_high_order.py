"""The Gaussians of order 4, 6 and 8 (docs/model.md §9): a Gaussian times the Laguerre
polynomial ``L^(1)_{m-1}(r^2/l^2)``, whose transform is ``exp(-a) sum_{n<m} a^n/n!``.

Checked against what we did not write: scipy's generalised Laguerre polynomials and
quadrature, the closed-form transform, and, for the spectral sums, the image sum of the
untruncated kernel in numpy.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import eval_genlaguerre, j0

from sphswe_cli import core
from sphswe_cli.core import forces, spectral
from sphswe_cli.core.stability import dynamical_matrix

ORDERS = (4, 6, 8)


def closed_form(k, width, order):
    a = 0.25 * (np.asarray(k, float) * width) ** 2
    return np.exp(-a) * sum(a**n / math.factorial(n) for n in range(order // 2))


def laguerre_kernel(r, width, order):
    """The untruncated kernel, by scipy."""
    rho = (np.asarray(r, float) / width) ** 2
    return np.exp(-rho) * eval_genlaguerre(order // 2 - 1, 1, rho) / (math.pi * width**2)


@pytest.mark.parametrize("order", ORDERS)
def test_the_cut_kernel_is_the_laguerre_gaussian_normalised(order):
    width, support = 1.0, 7.0  # cut at 7 widths: the shifted-force terms are ~1e-19
    k = core.make_kernel("gaussian", support, width=width, order=order)
    assert k.order == order and k.kind == core.GAUSSIAN_KINDS[order]
    r = np.linspace(0.0, 4.0, 41)
    assert np.allclose(k.value(r), laguerre_kernel(r, width, order), rtol=0, atol=1e-13)
    total = quad(lambda x: 2 * math.pi * x * k.value(np.array([x]))[0], 0, support, limit=200)[0]
    assert abs(total - 1.0) < 1e-12
    # vanishing moments up to order 2m - 1: the second (and fourth, sixth) radial moments
    for p in range(2, order, 2):
        moment = quad(
            lambda x, p=p: 2 * math.pi * x ** (p + 1) * k.value(np.array([x]))[0],
            0,
            support,
            limit=200,
        )[0]
        assert abs(moment) < 1e-10 * math.factorial(p // 2), (p, moment)  # vs a Gaussian's
    # the derivative is the value's
    x = np.array([0.2, 0.9, 1.7, 3.1, 5.0])
    h = 1e-6
    assert np.allclose(k.dvalue(x), (k.value(x + h) - k.value(x - h)) / (2 * h), atol=1e-9)
    assert np.allclose(k.grad_factor(x), k.dvalue(x) / x, rtol=1e-12)
    # its transform (the core's table, and scipy's quadrature) is the closed form
    kk = np.array([0.0, 0.4, 1.0, 2.0, 3.5])
    want = closed_form(kk, width, order)
    assert np.abs(spectral.transform(k, kk) - want).max() < 1e-12
    got = [
        quad(
            lambda x, q=q: 2 * math.pi * x * k.value(np.array([x]))[0] * j0(q * x),
            0,
            support,
            limit=400,
        )[0]
        for q in kk
    ]
    assert np.abs(np.array(got) - want).max() < 1e-10


@pytest.mark.parametrize("order", ORDERS)
def test_the_bias_is_of_the_order(order):
    """``1 - What`` falls like ``a^m / m!`` as the width shrinks; the transform stays
    positive (the energy a positive-definite form)."""
    pg = core.make_kernel("periodic_gaussian", 6.0, width=1.0, order=order)
    assert pg.order == order
    a = np.array([1e-2, 5e-3])
    k = 2 * np.sqrt(a)
    bias = 1.0 - spectral.transform(pg, k)
    m = order // 2
    assert np.allclose(bias, a**m / math.factorial(m), rtol=0.02)
    assert np.all(spectral.transform(pg, np.linspace(0, 40, 400)) > 0)
    with pytest.raises(ValueError, match="order"):
        core.make_kernel("gaussian", 6.0, order=3)


@pytest.mark.parametrize("order", ORDERS)
def test_direct_and_spectral_sums_of_every_order_agree_to_the_tolerance(order):
    """1,000 random particles: the cut kernel of each order summed over all pairs and by its
    transform's series (NUFFTs) agree to the tolerance's contract; and the periodic kernel
    of the order equals the image sum of the untruncated kernel."""
    rng = np.random.default_rng(order)
    L, n, tol = 30.0, 1000, 1e-7
    pos = rng.uniform(0, L, (n, 2))
    state = core.State.from_arrays(
        pos, rng.standard_normal((n, 2)), rng.uniform(0.5, 1.5, n), box=(L, L)
    )
    hbar = state.mass.sum() / L**2
    cut = core.make_kernel("gaussian", 6.0, width=1.0, order=order)
    ax0, ay0, h0 = np.empty(n), np.empty(n), np.empty(n)
    forces.accel_direct(
        state.x, state.y, state.mass, L, L, cut.support, cut.kind, cut.params, 1.0, False, ax0, ay0
    )
    forces.depth_direct(state.x, state.y, state.mass, L, L, cut.support, cut.kind, cut.params, h0)
    model = core.Model(Lx=L, Ly=L, kernel=cut, c0=1.0, evaluation="spectral", tolerance=tol)
    h = np.empty(n)
    ax, ay = core.make_sums(model=model, state=state).acceleration(depth=h)
    G = model.spectral_modes(n).grad_scale
    assert np.abs(h - h0).max() < tol * hbar
    assert max(np.abs(ax - ax0).max(), np.abs(ay - ay0).max()) < tol * hbar * G
    # the periodic kernel against the untruncated kernel's image sum (3 x 3 boxes suffice
    # for a width of 1 in a box of 30)
    pg = core.make_kernel("periodic_gaussian", 6.0, width=1.0, order=order)
    model = core.Model(Lx=L, Ly=L, kernel=pg, c0=1.0, evaluation="spectral", tolerance=tol)
    h = np.empty(n)
    core.make_sums(model=model, state=state).acceleration(depth=h)
    img = np.zeros(n)
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            dx = state.x[:, None] - state.x[None, :] + i * L
            dy = state.y[:, None] - state.y[None, :] + j * L
            img += (state.mass[None, :] * laguerre_kernel(np.hypot(dx, dy), 1.0, order)).sum(axis=1)
    assert np.abs(h - img).max() < tol * hbar


@pytest.mark.parametrize("order", ORDERS)
def test_the_lattice_sees_the_order_in_real_and_fourier_space(order):
    """The hexagonal lattice's dynamical matrix of the cut kernel (a sum over lattice
    vectors) equals that of the periodic kernel (a sum over the reciprocal lattice)."""
    a1, a2 = np.array([1.0, 0.0]), np.array([0.5, math.sqrt(3.0) / 2])
    k = np.array([[0.3, 0.1], [1.2, -0.7], [math.pi, 0.0], [2.0, 2.5]])
    cut = core.make_kernel("gaussian", 9.0, width=1.3, order=order)
    pg = core.make_kernel("periodic_gaussian", 9.0, width=1.3, order=order)
    d_real = dynamical_matrix(cut, a1, a2, k, 1.0)
    d_four = dynamical_matrix(pg, a1, a2, k, 1.0)
    assert np.abs(d_real - d_four).max() < 1e-7 * np.abs(d_four).max()


def test_kernel_order_in_the_scenario():
    """``kernel.order`` reaches the plan's kernel; another order, or another kernel, is
    refused naming the key."""
    from sphswe_cli.errors import InputError
    from sphswe_cli.plan import make_plan
    from sphswe_cli.scenario.resolve import resolve

    for kind in ("gaussian", "periodic_gaussian"):
        sc, params = resolve(
            {
                "particles": {"count": 400},
                "kernel": {"type": kind, "order": 6, "support": 6.0},
                "time": {"cfl": 0.1},
            }
        )
        plan = make_plan(sc, params)
        assert plan.kernel_params["order"] == 6 and plan.model(sc).kernel.order == 6
    for bad, key in (
        ({"order": 3}, "kernel.order"),
        ({"type": "wendland_c2", "order": 4}, "kernel.order"),
    ):
        with pytest.raises(InputError, match=key):
            resolve({"kernel": bad})

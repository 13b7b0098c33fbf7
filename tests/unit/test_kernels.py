"""Normalisation, derivatives and compact support of every kernel (docs/model.md §2)."""

import math

import numba
import numpy as np
import pytest
from scipy.integrate import quad

from sphswe_cli import core

SUPPORT = 1.7
KERNELS = [
    ("wendland_c2", {}),
    ("wendland_c4", {}),
    ("cubic_spline", {}),
    ("gaussian", {}),
    ("gaussian", {"width": 0.5}),
    ("imq", {}),
    ("imq", {"R": 0.3, "c": 0.5}),
]


@pytest.fixture(params=KERNELS, ids=lambda p: f"{p[0]}{p[1] or ''}")
def kernel(request):
    name, params = request.param
    return core.make_kernel(name, SUPPORT, **params)


def test_integrates_to_one(kernel):
    s = kernel.support
    total, err = quad(
        lambda r: 2 * math.pi * r * kernel.value(np.array([r]))[0],
        0.0,
        s,
        points=[0.5 * s],
        epsabs=1e-13,
        epsrel=1e-12,
        limit=200,
    )
    assert abs(total - 1.0) < 1e-10, (total, err)


def test_derivative_matches_finite_differences(kernel):
    s = kernel.support
    r = np.linspace(0.01, 0.99, 97) * s
    step = 1e-6 * s
    fd = (kernel.value(r + step) - kernel.value(r - step)) / (2 * step)
    exact = kernel.dvalue(r)
    scale = np.max(np.abs(exact))
    assert np.max(np.abs(fd - exact)) < 1e-7 * scale
    # grad_factor is W'/r and stays finite at the origin
    assert np.allclose(kernel.grad_factor(r) * r, exact, rtol=1e-13, atol=1e-16 * scale)
    assert np.isfinite(kernel.grad_factor(np.array([0.0]))[0])


def test_support_is_exact_and_cutoff_continuous(kernel):
    s = kernel.support
    outside = np.array([s, s * (1 + 1e-15), 1.5 * s, 10 * s])
    assert np.all(kernel.value(outside) == 0.0)
    assert np.all(kernel.dvalue(outside) == 0.0)
    # W and W' tend to zero at the cut-off (shifted-force truncation for the global kernels)
    eps = 1e-4
    inside = np.array([s * (1 - eps)])
    w0 = kernel.value(np.array([0.0]))[0]
    assert abs(kernel.value(inside)[0]) < 1e-6 * w0
    assert abs(kernel.dvalue(inside)[0]) < 1e-3 * w0 / s


def test_kernels_are_positive_and_decreasing(kernel):
    r = np.linspace(0.0, 0.999, 500) * kernel.support
    w = kernel.value(r)
    assert np.all(w > 0)
    assert np.all(np.diff(w) <= 0)


def test_imq_docstring_states_it_is_an_approximation():
    doc = core.make_kernel("imq", 1.0).description
    assert "approximation" in doc and "Fourier" in doc


def test_unknown_kernel_and_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="unknown kernel 'wendland'"):
        core.make_kernel("wendland", 1.0)
    with pytest.raises(ValueError, match="support must be positive"):
        core.make_kernel("wendland_c2", 0.0)
    with pytest.raises(ValueError, match="width"):
        core.make_kernel("gaussian", 1.0, width=-1.0)


@pytest.mark.parametrize("precision, tol", [("float64", 1e-13), ("float32", 3e-5)])
def test_the_vectorisable_exponential_and_reciprocal_are_accurate(precision, tol):
    # exp_neg and reciprocal_half_1 replace library calls inside the pair loops; checked
    # against 40-digit decimal arithmetic over their whole ranges
    from decimal import Decimal, getcontext

    import numba

    from sphswe_cli.core.kernels import FLOAT_TYPES, exp_neg, reciprocal_half_1

    F = FLOAT_TYPES[precision]

    @numba.njit
    def apply(fun, x):
        out = np.empty(x.size, x.dtype)
        for i in range(x.size):
            out[i] = fun(x[i], F)
        return out

    getcontext().prec = 40
    x = np.linspace(0.0, 64.0, 2001).astype(precision)
    exact = np.array([float((-Decimal(float(v))).exp()) for v in x])
    assert np.abs(apply(exp_neg, x) / exact - 1.0).max() < tol
    u = np.linspace(0.5, 1.0, 2001).astype(precision)

    @numba.njit
    def negative(s, F):
        return reciprocal_half_1(s, F, F(-1.0))

    @numba.njit
    def positive(s, F):
        return reciprocal_half_1(s, F, F(1.0))

    for sign, fun in ((1.0, positive), (-1.0, negative)):
        rel = np.abs(sign * apply(fun, u).astype(np.float64) * u.astype(np.float64) - 1.0)
        assert rel.max() < (4.5e-16 if precision == "float64" else 2.5e-7)


def test_the_cubic_splines_derivative_is_the_quotient_to_rounding():
    # the pair loops' w'(q)/q (reciprocal without a division, constants folded, the choice
    # of piece as a masked product) against the textbook formula with a true division, in
    # 40-digit decimal arithmetic at the same q^2 (the loops' input): within a few ulp, plus
    # near the support's edge what rounding q itself moves the value by (an ulp of q times
    # the slope, 48 N (1 - q) at most; (1 - q)^2 is tiny there)
    from decimal import Decimal, getcontext

    from sphswe_cli.core.kernels import kernel_f

    getcontext().prec = 40
    k = core.make_kernel("cubic_spline", 1.0)
    q = np.concatenate(
        [
            np.linspace(0.0, 1.0, 4001),
            [0.5 - 1e-12, 0.5, 0.5 + 1e-12],
            np.nextafter(1.0, 0.0) - np.arange(5) * 1e-9,
        ]
    )
    q2 = q * q

    @numba.njit
    def apply(kind, q2, p):
        out = np.empty(q2.size)
        for i in range(q2.size):
            out[i] = kernel_f(kind, q2[i], p, np.float64)
        return out

    n = Decimal(40) / (Decimal(7) * Decimal(np.pi))
    exact = []
    for v in q2:
        d = Decimal(float(v)).sqrt()
        exact.append(
            float(-6 * n * (2 - 3 * d) if d < Decimal("0.5") else -6 * n * (1 - d) ** 2 / d)
        )
    exact = np.array(exact)
    got = apply(k.kind, q2, k.params)
    slack = 2 * np.spacing(1.0) * 48 * float(n) * (1.0 - q)
    assert np.all(np.abs(got - exact) <= 8 * np.spacing(np.abs(exact)) + slack)
    assert apply(k.kind, np.array([1.0, 2.25]), k.params).tolist() == [0.0, 0.0]

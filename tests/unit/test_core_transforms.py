"""The kernels' Fourier transforms have one implementation (:mod:`sphswe_cli.core.transforms`),
which the spectral sums and the stability theory share; here it is checked against an
independent quadrature written out in the test."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core import spectral, stability, transforms

COMPACT = [
    ("wendland_c2", 2.5, {}),
    ("wendland_c4", 5.0, {}),
    ("cubic_spline", 2.4, {}),
    ("gaussian", 6.0, {}),
    ("gaussian", 6.0, {"width": 1.5, "order": 6}),
    ("imq", 5.0, {}),
]


def independent_transform(kernel, k):
    """``2 pi int_0^s W(r) J0(k r) r dr``: composite Gauss–Legendre in ``r`` (eight panels of
    48 nodes, a break at ``s/2`` for the spline) and the midpoint rule for ``J0(x) = (1/pi)
    int_0^pi cos(x cos phi) dphi``, exponentially accurate there (no scipy)."""
    k = np.atleast_1d(np.asarray(k, float))
    s = kernel.support
    xg, wg = np.polynomial.legendre.leggauss(48)
    edges = np.linspace(0.0, s, 9)
    r = np.concatenate([0.5 * (b - a) * xg + 0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:])])
    wr = np.concatenate([0.5 * (b - a) * wg for a, b in zip(edges[:-1], edges[1:])])
    nphi = int(max(64, 2 * np.max(k) * s + 32))
    phi = math.pi * (np.arange(nphi) + 0.5) / nphi
    j0 = np.mean(np.cos(k[:, None, None] * r[None, :, None] * np.cos(phi)[None, None, :]), axis=2)
    return 2.0 * math.pi * (j0 * (kernel.value(r) * r * wr)[None, :]).sum(axis=1)


@pytest.mark.parametrize("name, support, params", COMPACT)
def test_the_transform_equals_an_independent_quadrature(name, support, params):
    kernel = core.make_kernel(name, support, **params)
    k = np.linspace(0.0, 30.0 / support, 61)
    got = transforms.transform(kernel, k)
    assert abs(got[0] - 1.0) < 1e-13
    assert np.abs(got - independent_transform(kernel, k)).max() < 1e-12
    assert np.abs(got - transforms.hankel(kernel, k)).max() < 1e-13


def test_the_stability_theory_and_the_spectral_sums_share_it():
    for name, support, params in COMPACT + [
        ("periodic_gaussian", 6.0, {}),
        ("periodic_imq", 5.0, {}),
    ]:
        kernel = core.make_kernel(name, support, **params)
        k = np.linspace(0.0, 4.0, 33)
        want = transforms.transform(kernel, k)
        assert np.array_equal(stability.kernel_transform(kernel, k), want)
        assert np.array_equal(spectral.transform(kernel, k), want)
    # a scalar wave number: kernel_transform gives a 1-D array, transform a 0-d one
    kernel = core.make_kernel("wendland_c2", 1.0)
    assert stability.kernel_transform(kernel, 0.5).shape == (1,)
    assert transforms.transform(kernel, 0.5).shape == ()


def test_the_table_keeps_the_shape_of_its_wave_numbers():
    kernel = core.make_kernel("cubic_spline", 2.0)
    k = np.linspace(0.0, 12.0, 24).reshape(4, 6)
    table = transforms.HankelTable(kernel, float(k.max()))
    assert table.evaluate(k).shape == (4, 6)
    assert np.abs(table.evaluate(k).ravel() - transforms.hankel(kernel, k.ravel())).max() < 1e-13


def test_the_reach_bounds_a_periodic_transform():
    for kernel in (
        core.make_kernel("periodic_gaussian", 6.0),
        core.make_kernel("periodic_gaussian", 6.0, width=1.5, order=8),
        core.make_kernel("periodic_imq", 5.0),
    ):
        reach = transforms.fourier_reach(kernel)
        assert abs(transforms.transform(kernel, np.array([reach]))[0]) < 1e-17
        assert stability.fourier_reach is transforms.fourier_reach

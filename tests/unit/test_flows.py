"""The exact sub-flows against their closed forms (docs/model.md §3)."""

import numpy as np
import pytest

from sphswe_cli.core.flows import drift, drift_rotating, kick, rotation_coefficients, wrap

L = 1e6  # a box large enough that no wrapping interferes


def exact(z0, w0, f0, t):
    """Complex closed form z(t), w(t) of dX/dt = U, dU/dt = -f0 U_perp."""
    if f0 == 0:
        return z0 + w0 * t, w0
    e = np.exp(-1j * f0 * t)
    return z0 + w0 * (1 - e) / (1j * f0), w0 * e


@pytest.mark.parametrize("theta", [0.0, 1e-12, 3e-7, 9.99e-4, 1.001e-3, 0.3, 1.0, np.pi, 10.0])
def test_rotating_drift_is_exact(theta):
    rng = np.random.default_rng(1)
    n, t = 64, 0.7
    f0 = theta / t
    x, y = rng.uniform(1e3, 2e3, n), rng.uniform(1e3, 2e3, n)
    u, v = rng.normal(size=n), rng.normal(size=n)
    z, w = exact(x + 1j * y, u + 1j * v, f0, t)
    drift_rotating(x, y, u, v, *rotation_coefficients(f0, t), L, L)
    assert np.allclose(x + 1j * y, z, rtol=0, atol=1e-12 * 2e3)
    assert np.allclose(u + 1j * v, w, rtol=0, atol=1e-14)


def test_series_and_closed_form_agree_at_the_switch():
    below = np.array(rotation_coefficients(1.0, 0.999999e-3))
    above = np.array(rotation_coefficients(1.0, 1.000001e-3))
    assert np.allclose(below, above, rtol=1e-5, atol=0)


def test_zero_rotation_is_a_plain_drift():
    assert rotation_coefficients(0.0, 0.25) == (1.0, 0.0, 0.25, 0.0)
    x, y = np.array([0.9, 0.1]), np.array([0.5, 0.05])
    u, v = np.array([0.2, -0.3]), np.array([0.0, -0.1])
    drift(x, y, u, v, 1.0, 1.0, 1.0)
    assert np.allclose(x, [0.1, 0.8]) and np.allclose(y, [0.5, 0.95])


def test_kick_and_wrap():
    u, v = np.zeros(3), np.ones(3)
    kick(u, v, np.arange(3.0), -np.ones(3), 0.5)
    assert np.array_equal(u, [0.0, 0.5, 1.0]) and np.array_equal(v, [0.5, 0.5, 0.5])
    assert wrap(-1e-18, 1.0) == 0.0 or 0.0 <= wrap(-1e-18, 1.0) < 1.0
    assert 0.0 <= wrap(-1e-17, 3.0) < 3.0
    assert wrap(7.25, 3.0) == pytest.approx(1.25)

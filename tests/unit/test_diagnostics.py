"""The diagnostics as core functions, called directly on small states against brute-force
sums written out here: E, H, both momenta, enstrophies, the quality measures, circulation."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import bumpy_mass, make_scene, swirl


def brute_sums(model, state, px, py):
    """Depth, velocity sums and their gradients at points, all pairs, minimum image."""
    dx = px[:, None] - state.x[None, :]
    dy = py[:, None] - state.y[None, :]
    dx -= model.Lx * np.round(dx / model.Lx)
    dy -= model.Ly * np.round(dy / model.Ly)
    r = np.hypot(dx, dy)
    k = model.kernel
    w = np.where(r < k.support, k.value(r), 0.0) * state.mass
    g = np.where(r < k.support, k.grad_factor(r), 0.0) * state.mass
    h = w.sum(1)
    return {
        "h": h,
        "hu": w @ state.u,
        "hv": w @ state.v,
        "hq": w @ state.pv,
        "hx": (g * dx).sum(1),
        "hy": (g * dy).sum(1),
        "huy": (g * dy) @ state.u,
        "hvx": (g * dx) @ state.v,
    }


@pytest.fixture
def small():
    model, state = make_scene(
        10, 10, mass=bumpy_mass(3.0), vel=swirl(0.2), jitter=0.2, c0=2.0, f0=0.7
    )
    state.pv = np.linspace(0.5, 1.5, state.n)
    return model, state


def test_energies_momenta_and_mass(small):
    model, state = small
    depth = core.depth_at(state.x, state.y, model=model, state=state)
    assert np.allclose(depth, brute_sums(model, state, state.x, state.y)["h"], rtol=1e-12)
    d = core.summary(model, state, depth)
    m, u, v = state.mass, state.u, state.v
    assert d["E"] == pytest.approx(
        0.5 * np.sum(m * (u**2 + v**2)) + 0.5 * 2.0 * np.sum(m * depth), rel=1e-13
    )
    assert d["H"] == pytest.approx(0.5 * np.sum(u**2 + v**2) + 0.5 * 2.0 * np.sum(depth), rel=1e-13)
    assert np.allclose(d["momentum_mass"], [np.sum(m * u), np.sum(m * v)], rtol=1e-13)
    assert np.allclose(d["momentum"], [np.sum(u), np.sum(v)], rtol=1e-13)
    assert d["mass"] == pytest.approx(np.sum(m), rel=1e-14)
    assert (d["depth_min"], d["depth_max"]) == (depth.min(), depth.max())
    assert core.energy_E(model, state, depth) == d["E"]
    assert core.energy_H(model, state, depth) == d["H"]


def test_enstrophies(small):
    model, state = small
    q, q2 = core.enstrophy(state)
    assert q == pytest.approx(np.sum(state.mass * state.pv), rel=1e-14)
    assert q2 == pytest.approx(np.sum(state.mass * state.pv**2), rel=1e-14)


def test_quality_measures_against_brute_force(small):
    model, state = small
    gx, gy = np.meshgrid(
        np.linspace(0, model.Lx, 7, endpoint=False), np.linspace(0, model.Ly, 5, endpoint=False)
    )
    uU, hq = core.quality(
        sums=core.Sums(model=model, state=state), grid_x=gx, grid_y=gy, f0=model.f0
    )
    at = brute_sums(model, state, state.x, state.y)
    mismatch = np.sqrt(
        np.mean((state.u - at["hu"] / at["h"]) ** 2 + (state.v - at["hv"] / at["h"]) ** 2)
    )
    assert uU == pytest.approx(mismatch / np.sqrt(np.mean(state.u**2 + state.v**2)), rel=1e-10)
    g = brute_sums(model, state, gx.ravel(), gy.ravel())
    u, v = g["hu"] / g["h"], g["hv"] / g["h"]
    zeta = ((g["hvx"] - v * g["hx"]) - (g["huy"] - u * g["hy"])) / g["h"]
    expect = np.sqrt(np.mean((g["hq"] - zeta - model.f0) ** 2)) / np.sqrt(np.mean(zeta**2))
    assert hq == pytest.approx(expect, rel=1e-10)


def test_quality_of_a_uniform_flow_is_zero():
    model, state = make_scene(
        10,
        10,
        mass=bumpy_mass(2.0),
        jitter=0.3,
        vel=lambda x, y, Lx, Ly: (0.3 + 0 * x, -0.2 + 0 * y),
    )
    gx, gy = np.meshgrid(np.arange(6) + 0.5, np.arange(4) + 0.5)
    uU, _ = core.quality(sums=core.Sums(model=model, state=state), grid_x=gx, grid_y=gy, f0=0.0)
    assert uU < 1e-14


def regular_polygon(n, r, c=(3.0, 4.0)):
    th = 2 * math.pi * np.arange(n) / n
    return c[0] + r * np.cos(th), c[1] + r * np.sin(th), 0.5 * n * r * r * math.sin(2 * math.pi / n)


@pytest.mark.parametrize("f0", [0.0, 1.3])
def test_circulation_of_solid_body_rotation_is_exact(f0):
    # U = Omega (X - c)_perp at the vertices of a regular polygon: both sums give
    # (2 Omega + f0) A exactly, A the polygon's area
    omega = 0.4
    x, y, area = regular_polygon(40, 1.5)
    u, v = -omega * (y - 4.0), omega * (x - 3.0)
    left, trap, rel, a = core.circulation(x, y, u, v, f0)
    assert a == pytest.approx(area, rel=1e-13)
    assert rel == pytest.approx(2 * omega * area, rel=1e-13)
    assert trap == pytest.approx((2 * omega + f0) * area, rel=1e-13)
    # the left sum's rotation term f0/2 sum X_perp . dX is f0 A as well; its velocity part
    # about the centre equals the trapezoid's for this field
    assert left == pytest.approx((2 * omega + f0) * area, rel=1e-12)
    # clockwise: everything changes sign
    back = core.circulation(x[::-1], y[::-1], u[::-1], v[::-1], f0)
    assert back[1] == pytest.approx(-trap, rel=1e-13) and back[3] == pytest.approx(-a)


def test_loopset_reports_every_loop(small):
    model, state = small
    x, y, area = regular_polygon(16, 1.0)
    tracer = core.TracerLoop(x, y, np.zeros(16), np.zeros(16), max_points=64)
    ids = np.arange(0, 40, 4)
    chains = core.ParticleChains([ids], state, model.Lx, model.Ly)
    loops = core.LoopSet(
        core.Tracers([tracer], model.c0, model.f0), chains, [("tracer", 0), ("particles", 0)]
    )
    c = loops.circulations(state, model.f0)
    assert c["loop_npoints"].tolist() == [16, 10]
    assert c["loop_area"][0] == pytest.approx(area, rel=1e-13)
    assert c["circulation_trapezoid"][0] == pytest.approx(model.f0 * area, rel=1e-13)
    px, py, pu, pv = loops.points(state)[1]
    expect = core.circulation(px, py, pu, pv, model.f0)
    assert c["circulation_left"][1] == expect[0]
    assert loops.capacity() == 64  # the tracer's limit, above the chain's 10

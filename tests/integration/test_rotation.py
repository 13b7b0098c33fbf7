"""Rotation (docs/model.md §3): the exact inertial oscillation, a balanced vortex at
``f0 dt = 1``, and the growth inside a resonance band near ``f0 dt = pi``."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core.stability import LatticeModes
from tests.helpers import make_scene, periodic_diff

NX = 24


@pytest.mark.parametrize("f0_dt", [0.3, 1.0, 10.0])
@pytest.mark.parametrize("scheme", ["verlet", "yoshida4", "blanes_moan4"])
def test_uniform_flow_is_an_exact_inertial_oscillation(f0_dt, scheme):
    u0, v0 = 0.3, -0.2
    model, state = make_scene(
        NX, NX, f0=f0_dt / 0.1, vel=lambda x, y, Lx, Ly: (np.full_like(x, u0), np.full_like(x, v0))
    )
    stepper = core.Stepper(model, state, dt=0.1, scheme=scheme)
    for _ in range(5):
        stepper.step(37)
        w = state.u + 1j * state.v
        exact = (u0 + 1j * v0) * np.exp(-1j * model.f0 * state.t)
        assert np.max(np.abs(np.angle(w / exact))) < 1e-12
        assert np.max(np.abs(np.abs(w) - abs(exact))) < 1e-12


def geostrophic_vortex(x, y, Lx, Ly, c0=1.0, f0=1.0, amp=0.1, radius=4.0):
    r2 = (x - Lx / 2) ** 2 + (y - Ly / 2) ** 2
    g = amp * np.exp(-r2 / radius**2)
    dhdx = -2 * (x - Lx / 2) / radius**2 * g
    dhdy = -2 * (y - Ly / 2) / radius**2 * g
    return 1.0 + g, (-c0 * dhdy / f0, c0 * dhdx / f0)


def test_balanced_vortex_at_f0_dt_one_keeps_E_bounded():
    f0, dt = 1.0, 1.0
    model, state = make_scene(
        NX,
        NX,
        f0=f0,
        mass=lambda x, y, Lx, Ly: geostrophic_vortex(x, y, Lx, Ly, f0=f0)[0],
        vel=lambda x, y, Lx, Ly: geostrophic_vortex(x, y, Lx, Ly, f0=f0)[1],
    )
    stepper = core.Stepper(model, state, dt=dt)
    E = [core.diagnostics(stepper)["E"]]
    for _ in range(200):
        stepper.step(10)
        E.append(core.diagnostics(stepper)["E"])
    err = np.array(E) / E[0] - 1
    q = len(err) // 4
    assert np.max(np.abs(err)) < 1e-4
    assert np.max(np.abs(err[-q:])) <= 2.0 * np.max(np.abs(err[:q]))


def test_resonance_band_near_pi_grows_as_predicted():
    dt = 0.9
    f0 = 3.1 / dt  # inside the band below f0 dt = pi, where the bound on (omega dt)^2 is 0.13
    model, state = make_scene(NX, NX, f0=f0)
    a1, a2 = core.lattice_vectors("hex", model.Lx, model.Ly, NX, NX)
    modes = LatticeModes(model.kernel, a1, a2, model.c0, state.mass.sum() / model.area)
    est = modes.estimate(dt, f0)
    assert not est.stable and est.omega_max_dt < 2.0  # stable without rotation
    assert modes.estimate(dt, 0.0).stable
    x0 = state.positions()
    eps = 1e-9
    rng = np.random.default_rng(5)
    state.x += eps * rng.standard_normal(state.n)
    state.y += eps * rng.standard_normal(state.n)
    stepper = core.Stepper(model, state, dt=dt)
    amps = []
    for _ in range(40):
        stepper.step(5)
        amps.append(np.abs(periodic_diff(state.positions(), x0, model.Lx, model.Ly)).max())
    amps = np.array(amps)
    steps = 5 * np.arange(1, 41)
    linear = (amps > 100 * eps) & (amps < 1e-3)  # grown out of the noise, still linear
    assert linear.sum() >= 5
    rate = np.polyfit(steps[linear], np.log(amps[linear]), 1)[0]
    assert rate == pytest.approx(est.growth_rate_per_step, rel=0.2)
    assert math.log(amps[-1] / eps) > 10

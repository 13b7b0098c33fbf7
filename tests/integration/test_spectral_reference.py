"""The pseudo-spectral reference solver (``experiments/tradeoff/spectral.py``) against exact
solutions of the rotating shallow water equations: the linear inertia-gravity wave and the
steady gradient-wind vortex.

The solver is imported from its file and called directly (no sphswe run): it is the
independent method that ``sphswe analyze --reference`` compares runs with, so it is checked
here against solutions written out in this file or taken from the presets' own formulas.
"""

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sphswe_cli.presets import balanced_vortex, inertia_gravity_wave

SOLVER = Path(__file__).resolve().parents[2] / "experiments" / "tradeoff" / "spectral.py"


@pytest.fixture(scope="module")
def solver():
    spec = importlib.util.spec_from_file_location("tradeoff_spectral_reference", SOLVER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _scene(Lx, Ly, c0, f0):
    """What a preset reads of a scenario."""
    return SimpleNamespace(
        domain=SimpleNamespace(Lx=Lx, Ly=Ly), physics=SimpleNamespace(c0=c0, f0=f0)
    )


def _wave(A, kx, ky, H, c0, f0, t):
    """The exact linear inertia-gravity wave at time ``t``: ``h = H + A cos(k.x - omega t)``
    with ``omega^2 = f0^2 + c0 H |k|^2``, the velocity along ``k`` ``omega A / (H |k|)
    cos(...)`` and across it (the left normal) ``f0 A / (H |k|) sin(...)``."""
    k = math.hypot(kx, ky)
    omega = math.sqrt(f0 * f0 + c0 * H * k * k)

    def depth(x, y):
        return H + A * np.cos(kx * x + ky * y - omega * t)

    def velocity(x, y):
        phase = kx * x + ky * y - omega * t
        along = omega * A / (H * k) * np.cos(phase)
        across = f0 * A / (H * k) * np.sin(phase)
        return (along * kx - across * ky) / k, (along * ky + across * kx) / k

    return depth, velocity, omega


def test_the_reference_runs_the_linear_inertia_gravity_wave_at_its_exact_frequency(solver):
    """A wave of one period along each side of a 1 x 1.5 box (f0 = 1, c0 = H = 1), depth
    amplitude 1e-8, on a 32 x 32 grid, after one period ``2 pi / omega``: depth and velocity
    within 1e-6 of their amplitudes at the solver's step (cfl 0.2), within 1e-7 at half of
    it.

    Measured: 2.9e-7 (depth) and 2.4e-7 (velocity) at cfl 0.2, mostly RK4's phase error
    (an amplitude of 1e-6 adds 4.7e-6 of nonlinearity, 4.7 times the amplitude, hence 1e-8
    here); 5.6e-8 and 5.0e-8 at cfl 0.1, where the step's error has fallen to a sixteenth
    (fourth order) and what is left is the floor: the depth's rounding (5.6e-16, 2.5 units
    in the last place of H = 1) and the nonlinearity's 4.7e-8."""
    Lx, Ly, c0, f0 = 1.0, 1.5, 1.0, 1.0
    p = inertia_gravity_wave.Params(amplitude=1e-8, mode_x=1, mode_y=1)
    depth0, velocity0 = inertia_gravity_wave.fields(p, _scene(Lx, Ly, c0, f0))
    kx, ky = 2 * math.pi / Lx, 2 * math.pi / Ly
    _, _, omega = _wave(p.amplitude, kx, ky, p.H, c0, f0, 0.0)
    # the preset's initial state is the exact wave at t = 0
    x, y = np.meshgrid(np.linspace(0, Lx, 7), np.linspace(0, Ly, 5))
    d, v, _ = _wave(p.amplitude, kx, ky, p.H, c0, f0, 0.0)
    assert np.allclose(depth0(x, y), d(x, y), rtol=0, atol=1e-15)
    assert np.allclose(velocity0(x, y), v(x, y), rtol=0, atol=1e-15)

    period = 2 * math.pi / omega
    depth, velocity, _ = _wave(p.amplitude, kx, ky, p.H, c0, f0, period)
    speed = omega * p.amplitude / (p.H * math.hypot(kx, ky))
    errors = {}
    for cfl in (0.2, 0.1):
        sp, (_, end) = solver.solve(
            depth0, velocity0, Lx=Lx, Ly=Ly, c0=c0, f0=f0, times=[0.0, period], n=32, cfl=cfl
        )
        u, v = velocity(sp.X, sp.Y)
        errors[cfl] = (
            np.abs(end["depth"] - depth(sp.X, sp.Y)).max() / p.amplitude,
            max(np.abs(end["u"] - u).max(), np.abs(end["v"] - v).max()) / speed,
        )
    assert max(errors[0.2]) < 1e-6, errors
    assert max(errors[0.1]) < 1e-7, errors


def test_the_reference_keeps_the_gradient_wind_vortex_steady(solver):
    """The balanced_vortex preset's gradient-wind vortex (a low of 0.1, radius 0.1 of the
    unit box, f0 = c0 = H = 1), an exact steady state, on a 64 x 64 grid to t = 0.5 (its
    core turns by 2 radians): depth within 1e-6 of the amplitude and velocity within 1e-5 of
    the largest speed of the initial state. The geostrophic vortex of the same depth, not a
    steady state, moves by more than a tenth of the amplitude in that time.

    Measured: 1.4e-7 (depth) and 2.3e-6 (velocity); the geostrophic vortex 4.8 and 0.37.
    The error is the grid's: the gradient-wind velocity is a square root of the Gaussian
    (its spectrum falls more slowly than the depth's), and at t = 2 pi the depth's error is
    9.2e-5 on 32 x 32, 2.4e-6 on 48 x 48, 2.4e-7 on 64 x 64 and 1.9e-9 on 96 x 96."""
    scene = _scene(1.0, 1.0, 1.0, 1.0)
    moved = {}
    for balance in ("gradient_wind", "geostrophic"):
        p = balanced_vortex.Params(balance=balance)
        depth, velocity = balanced_vortex.fields(p, scene)
        sp, (_, end) = solver.solve(
            depth, velocity, Lx=1.0, Ly=1.0, c0=1.0, f0=1.0, times=[0.0, 0.5], n=64
        )
        if balance == "gradient_wind":  # the exact solution at t: the initial state
            depth, velocity = balanced_vortex.solution(p, scene)(0.5)
        u, v = velocity(sp.X, sp.Y)
        speed = np.hypot(u, v).max()
        moved[balance] = (
            np.abs(end["depth"] - depth(sp.X, sp.Y)).max() / abs(p.amplitude),
            max(np.abs(end["u"] - u).max(), np.abs(end["v"] - v).max()) / speed,
        )
    steady, adjusting = moved["gradient_wind"], moved["geostrophic"]
    assert steady[0] < 1e-6 and steady[1] < 1e-5, moved
    assert adjusting[0] > 0.1, moved  # the check can tell a steady state from one that is not

"""Long-time checks (pytest -m slow; CI runs them): the energy of a symplectic run has a
bounded error with no drift over 1e5 steps.

The particle flow is chaotic, so the O(dt^2) error wanders a little around its mean (the mean
of each quarter of this run moves by about 3% of the error's size); a drift from something
non-symplectic (a cut-off jump, an inexact Coriolis step, a varying dt) would grow steadily
and soon exceed the oscillation itself.
"""

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import bumpy_mass, make_scene, swirl


def energy_error(kernel, support, momentum, key, records, steps_per_record, dt=0.05):
    """``key`` (E or H) relative to its start, and the times, every ``steps_per_record``
    steps of the swirling scene with masses varying 1 to 2 (12 x 12 hex lattice, f0 0.3)."""
    model, state = make_scene(
        12,
        12,
        momentum=momentum,
        kernel=kernel,
        support=support,
        mass=bumpy_mass(2.0),
        vel=swirl(0.05),
        f0=0.3,
    )
    stepper = core.Stepper(model, state, dt=dt)
    e0 = core.diagnostics(stepper)[key]
    values, times = [], []
    for _ in range(records):
        stepper.step(steps_per_record)
        values.append(core.diagnostics(stepper)[key])
        times.append(state.t)
    return np.array(values) / e0 - 1.0, np.array(times)


@pytest.mark.slow
@pytest.mark.parametrize("momentum,key", [("3.6", "E"), ("3.7", "H")])
def test_no_energy_drift_over_1e5_steps(momentum, key):
    err, times = energy_error("wendland_c4", 3.0, momentum, key, 200, 500)
    size = np.max(np.abs(err))
    slope = np.polyfit(times, err, 1)[0]
    span = times[-1] - times[0]
    assert size < 2e-5  # bounded, O(dt^2)
    assert abs(slope * span) < 0.05 * size  # no drift over the 1e5 steps
    quarters = np.array_split(err, 4)
    assert np.max(np.abs(quarters[-1])) <= 1.5 * np.max(np.abs(quarters[0]))


@pytest.mark.slow
@pytest.mark.parametrize("momentum,key", [("3.6", "E"), ("3.7", "H")])
def test_the_paper_kernel_summed_spectrally_keeps_its_energy_over_1e4_steps(momentum, key):
    """The periodic inverse multiquadric (R = 2 spacings), summed by NUFFTs to the default
    tolerance: the energy its forces conserve has a bounded O(dt^2) error with no trend.

    Measured (dt = 0.05, to t = 500; ``docs/spectral.md``): max |E/E0 - 1| 3.0e-7 under
    (3.6), max |H/H0 - 1| 1.0e-7 under (3.7) (the truncated ``imq`` at support 5: 3.5e-6 and
    8.4e-7). The error settles in the first quarter of the run (the swirl's adjustment);
    over the other three its linear trend is 0.048 (E) and 0.063 (H) of its size. A drift
    would grow steadily to the error's own size; the bounds allow three times the scatter."""
    err, times = energy_error("periodic_imq", 5.0, momentum, key, 100, 100)
    size = np.max(np.abs(err))
    assert size < (1e-6 if key == "E" else 3e-7)  # bounded, O(dt^2)
    settled, t = err[25:], times[25:]
    slope = np.polyfit(t, settled, 1)[0]
    assert abs(slope * (t[-1] - t[0])) < 0.15 * size  # no trend once settled
    means = [part.mean() for part in np.array_split(settled, 3)]
    assert np.ptp(means) < 0.15 * size


@pytest.mark.slow
@pytest.mark.parametrize("order", [4, 6, 8])
def test_the_high_order_gaussians_keep_energy_and_momentum_over_1e4_steps(order):
    """The Gaussians of order 4 to 8 (negative lobes, a positive transform) under (3.6):
    E bounded with no trend over 1e4 steps, the mass-weighted momentum (turned back by the
    rotation) at round-off."""
    model, state = make_scene(
        12, 12, kernel="gaussian", support=5.0, order=order, mass=bumpy_mass(2.0), vel=swirl(0.05)
    )
    stepper = core.Stepper(model, state, dt=0.05)
    d0 = core.diagnostics(stepper)
    errs, times, moms = [], [], []
    for _ in range(100):
        stepper.step(100)
        d = core.diagnostics(stepper)
        errs.append(d["E"] / d0["E"] - 1.0)
        times.append(state.t)
        moms.append(float(np.abs(d["momentum_mass"] - d0["momentum_mass"]).max()))
    err, times = np.array(errs), np.array(times)
    size = np.max(np.abs(err))
    assert size < 1e-3  # bounded, O(dt^2)
    settled, t = err[25:], times[25:]
    slope = np.polyfit(t, settled, 1)[0]
    assert abs(slope * (t[-1] - t[0])) < 0.15 * size
    assert max(moms) < 1e-12 * np.sum(state.mass)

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

from ..conftest import bumpy_mass, make_scene, swirl


@pytest.mark.slow
@pytest.mark.parametrize("momentum,key", [("3.6", "E"), ("3.7", "H")])
def test_no_energy_drift_over_1e5_steps(momentum, key):
    model, state = make_scene(12, 12, momentum=momentum, kernel="wendland_c4", support=3.0,
                              mass=bumpy_mass(2.0), vel=swirl(0.05), f0=0.3)
    stepper = core.Stepper(model, state, dt=0.05)
    e0 = core.diagnostics(stepper)[key]
    values, times = [], []
    for _ in range(200):
        stepper.step(500)
        d = core.diagnostics(stepper)
        values.append(d[key])
        times.append(state.t)
    err = np.array(values) / e0 - 1.0
    size = np.max(np.abs(err))
    slope = np.polyfit(times, err, 1)[0]
    span = times[-1] - times[0]
    assert size < 2e-5  # bounded, O(dt^2)
    assert abs(slope * span) < 0.05 * size  # no drift over the 1e5 steps
    quarters = np.array_split(err, 4)
    assert np.max(np.abs(quarters[-1])) <= 1.5 * np.max(np.abs(quarters[0]))

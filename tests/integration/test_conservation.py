"""What (3.6) and (3.7) conserve (docs/model.md §2 table)."""

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import bumpy_mass, make_scene, swirl


def run(model, state, dt, steps, every):
    stepper = core.Stepper(model, state, dt=dt)
    rows = [core.diagnostics(stepper)]
    for _ in range(steps // every):
        stepper.step(every)
        rows.append(core.diagnostics(stepper))
    return stepper, rows


def test_equal_masses_make_the_two_forms_coincide():
    runs = []
    for momentum in ("3.6", "3.7"):
        model, state = make_scene(14, 14, momentum=momentum, vel=swirl(0.3), jitter=0.1)
        stepper = core.Stepper(model, state, dt=0.05)
        traj = []
        for _ in range(100):
            stepper.step()
            traj.append(state.positions())
        runs.append(np.array(traj))
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-12


def rel_series(rows, key):
    v = np.array([r[key] for r in rows])
    return v / v[0] - 1.0


def assert_bounded_without_trend(err):
    """Bounded: the error of the last quarter is no larger than twice the first quarter's."""
    q = len(err) // 4
    assert np.max(np.abs(err[-q:])) <= 2.0 * np.max(np.abs(err[:q]))


@pytest.mark.parametrize(
    "momentum,kept,lost,pkey",
    [
        ("3.6", "E", "H", "momentum_mass"),
        ("3.7", "H", "E", "momentum"),
    ],
)
def test_unequal_masses_each_form_keeps_its_own_energy(momentum, kept, lost, pkey):
    model, state = make_scene(20, 20, momentum=momentum, mass=bumpy_mass(5.0), vel=swirl(0.3))
    assert state.mass.max() / state.mass.min() >= 4.0
    stepper, rows = run(model, state, dt=0.05, steps=2000, every=10)
    err_kept = rel_series(rows, kept)
    change_lost = rel_series(rows, lost)
    assert_bounded_without_trend(err_kept)
    assert np.max(np.abs(err_kept)) < 1e-4
    assert np.max(np.abs(err_kept)) * 100 < np.max(np.abs(change_lost))
    # the matching momentum, relative to the sum of the magnitudes that make it
    p = np.array([r[pkey] for r in rows])
    weight = state.mass if pkey == "momentum_mass" else 1.0
    scale = np.sum(weight * np.hypot(state.u, state.v))
    assert np.max(np.abs(p - p[0])) < 1e-13 * scale
    # and the total mass, trivially
    assert rows[-1]["mass"] == pytest.approx(rows[0]["mass"], rel=1e-15)

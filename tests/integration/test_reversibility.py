"""Symmetric compositions are time-reversible (docs/model.md §3)."""

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import make_scene, periodic_diff, swirl

SYMMETRIC = [name for name, s in core.SCHEMES.items() if s.symmetric]


def test_every_splitting_scheme_but_rk4_is_symmetric():
    assert set(SYMMETRIC) == set(core.SCHEMES) - {"rk4"}


@pytest.mark.parametrize("f0", [0.0, 0.8])
@pytest.mark.parametrize("scheme", SYMMETRIC)
def test_forward_flip_back_returns_to_the_start(scheme, f0):
    model, state = make_scene(12, 12, f0=f0, vel=swirl(0.3), jitter=0.2, seed=4)
    start = state.positions()
    stepper = core.Stepper(model, state, dt=0.04, scheme=scheme, reorder_every=7)
    stepper.step(200)
    moved = np.max(np.abs(periodic_diff(state.positions(), start, model.Lx, model.Ly)))
    assert moved > 0.5  # the flow really went somewhere
    state.u *= -1.0
    state.v *= -1.0
    back = core.Stepper(model.with_f0(-f0), state, dt=0.04, scheme=scheme, reorder_every=7)
    back.step(200)
    err = np.max(np.abs(periodic_diff(state.positions(), start, model.Lx, model.Ly)))
    spacing = core.mean_spacing(state.n, model.Lx, model.Ly)
    assert err < 1e-10 * spacing

"""Measured orders of every scheme against a small-step reference (docs/model.md §3)."""

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import make_scene, periodic_diff, swirl

T = 2.0


def final_state(scheme, steps, f0):
    # Wendland C4: smooth enough at its support for order-4 error expansions to hold
    model, state = make_scene(
        12, 12, kernel="wendland_c4", support=3.0, f0=f0, vel=swirl(0.2), jitter=0.1, seed=2
    )
    core.Stepper(model, state, dt=T / steps, scheme=scheme).step(steps)
    return model, state.positions(), state.velocities()


@pytest.fixture(scope="module", params=[0.0, 1.0], ids=["f0=0", "f0=1"])
def reference(request):
    return request.param, final_state("blanes_moan4_nystrom", 1280, request.param)


@pytest.mark.parametrize("scheme", list(core.SCHEMES))
def test_measured_order(scheme, reference):
    f0, (model, pos_ref, vel_ref) = reference
    order = core.SCHEMES[scheme].order
    steps = [20, 40, 80] if order == 2 else [10, 20, 40]
    errors = []
    for n in steps:
        _, pos, vel = final_state(scheme, n, f0)
        dpos = periodic_diff(pos, pos_ref, model.Lx, model.Ly)
        errors.append(max(np.abs(dpos).max(), np.abs(vel - vel_ref).max()))
    measured = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] > 1e-12  # well above round-off, so the slope is meaningful
    assert abs(measured[-1] - order) < 0.2, (errors, measured)

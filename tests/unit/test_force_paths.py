"""The force at the particles comes out the same bits whether or not the depth (and the
number density) is asked with it, for both engines and both momentum forms: a resumed run
recomputes the force its checkpoint left without the depth, where the uninterrupted run
had it with the depth, and must go on bit for bit (docs/running.md, "Reproducibility")."""

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import make_scene, swirl


@pytest.mark.parametrize("momentum", ["3.6", "3.7"])
@pytest.mark.parametrize("kernel,support", [("periodic_gaussian", 6.0), ("wendland_c2", 2.5)])
def test_the_force_is_the_same_bits_with_or_without_the_depth(kernel, support, momentum):
    model, state = make_scene(
        20, 20, kernel=kernel, support=support, f0=1.0, vel=swirl(), jitter=0.2, momentum=momentum
    )
    stepper = core.Stepper(model, state, 0.01, scheme="verlet")
    stepper.step(3)
    n = state.n
    stepper.sums.invalidate()
    alone = [a.copy() for a in stepper.sums.acceleration(out=(np.empty(n), np.empty(n)))]
    stepper.sums.invalidate()
    depth, ndens = np.empty(n), np.empty(n)
    fused = stepper.sums.acceleration(out=(np.empty(n), np.empty(n)), depth=depth, ndens=ndens)
    assert all(np.array_equal(a, b) for a, b in zip(alone, fused))
    # and the depth and number density asked alone are those the force's pass gave
    assert np.array_equal(depth, stepper.sums.depth_at_particles())
    assert np.array_equal(ndens, stepper.sums.number_density())

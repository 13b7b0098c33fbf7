"""One and two threads give the same results (docs/performance.md)."""

import numba
import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import bumpy_mass, make_scene, swirl


def run(threads, momentum):
    numba.set_num_threads(threads)
    try:
        model, state = make_scene(
            24, 24, momentum=momentum, mass=bumpy_mass(3.0), vel=swirl(0.3), f0=0.4, jitter=0.2
        )
        stepper = core.Stepper(model, state, dt=0.05, reorder_every=5)
        stepper.step(60)
        d = core.diagnostics(stepper)
        return np.hstack([state.positions(), state.velocities()]), d["E"], d["H"]
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_one_and_two_threads_agree():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two threads")
    for momentum in ("3.6", "3.7"):
        a, ea, ha = run(1, momentum)
        b, eb, hb = run(2, momentum)
        assert np.max(np.abs(a - b)) <= 1e-12
        assert abs(ea - eb) <= 1e-12 * abs(ea) and abs(ha - hb) <= 1e-12 * abs(ha)

"""The suite's fixtures: one thread per xdist worker, and the ``scene`` builder (the helpers
themselves are in :mod:`tests.helpers`)."""

import os

# `make test` runs the suite in one process per core (pytest-xdist). Each worker steps on one
# thread unless a test asks for more (the tests that compare thread counts set their own, and
# the CLI reads OMP_NUM_THREADS), so that two workers' parallel loops do not oversubscribe
# the cores: a parallel loop waits for its slowest thread.
WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if WORKER:
    os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest  # noqa: E402

from tests.helpers import make_scene  # noqa: E402


@pytest.fixture(autouse=True)
def _one_thread_per_worker():
    if WORKER:
        import numba

        numba.set_num_threads(1)


@pytest.fixture
def scene():
    return make_scene

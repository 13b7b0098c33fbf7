"""The fuzz tests' fixture: one CLI worker process a session (:mod:`tests.fuzz.harness`)."""

import pytest

from tests.fuzz.harness import Worker


@pytest.fixture(scope="session")
def worker():
    """The session's CLI worker process, warmed up before the first example (so that no
    example's deadline pays for the imports and the JIT)."""
    w = Worker()
    w.start()
    yield w
    w.close()

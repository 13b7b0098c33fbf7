"""The CLI tests' fixtures (the helpers are in :mod:`tests.helpers`)."""

import pytest

from tests.helpers import SMALL


@pytest.fixture
def small_yaml(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL)
    return p

"""Helpers for driving the CLI end to end."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from sphswe_cli.cli import main

SMALL = """\
name: small test
particles:
  count: 400
time:
  steps: 20
output:
  every_steps: 10
diagnostics:
  every_steps: 5
"""


@pytest.fixture
def small_yaml(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL)
    return p


def cli(*args):
    """Run the CLI in-process; returns the click Result (stdout and stderr separate)."""
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=True)


def cli_subprocess(*args, cwd=None, timeout=300):
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "sphswe_cli.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=timeout, env=env)


def wait_for_records(path, n, timeout=120.0):
    """Wait until the netCDF file ``path`` (being written by another process) holds ``n``
    records; returns how many it holds."""
    import time

    import netCDF4

    deadline = time.time() + timeout
    size = 0
    while time.time() < deadline:
        try:
            with netCDF4.Dataset(path) as ds:
                size = ds.dimensions["time"].size
        except (OSError, FileNotFoundError):
            size = 0
        if size >= n:
            break
        time.sleep(0.2)
    return size


def tree(path):
    """A snapshot of a directory tree (names, sizes and mtimes) to show nothing changed."""
    path = Path(path)
    if not path.exists():
        return None
    return sorted((str(p.relative_to(path)), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in path.rglob("*"))

"""A full or read-only disk: a clear message, no traceback, and every frame written before
the failure intact (the files open, hold finite data, and say the run failed)."""

import json
import os
import resource
import shutil
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from tests.helpers import cli

LONG = """\
particles:
  count: 4000
time:
  steps: 400
output:
  every_steps: 10
diagnostics:
  every_steps: 10
initial:
  preset: gaussian_bump
"""
FSIZE = 3_000_000  # bytes: trajectories.nc reaches it after about 24 of its 41 frames


def _run_limited(tmp_path, script_args, fsize=FSIZE, code=None):
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    args = ["-c", code, *script_args] if code else ["-m", "sphswe_cli.cli", *script_args]
    return subprocess.run(
        [sys.executable, *args],
        capture_output=True,
        text=True,
        preexec_fn=limit,
        timeout=300,
        cwd=tmp_path,
    )


def _frames_intact(partial):
    counts = {}
    for name in ("trajectories.nc", "grid.nc", "diagnostics.nc"):
        with xr.open_dataset(partial / name, decode_times=False) as ds:
            counts[name] = ds.sizes["time"]
            assert ds.sizes["time"] >= 2
            for v in ds.data_vars:
                if ds[v].dtype.kind == "f":
                    assert np.all(np.isfinite(ds[v].values)), (name, v)
            assert np.all(np.diff(ds["time"].values) > 0)
    return counts


def test_a_full_disk_stops_the_run_with_a_message_and_intact_frames(tmp_path):
    (tmp_path / "long.yaml").write_text(LONG)
    res = _run_limited(tmp_path, ["run", "long.yaml", "-o", "RUN", "-q"])
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert "no room for frame" in res.stderr and "intact" in res.stderr
    partial = tmp_path / "RUN.partial"
    counts = _frames_intact(partial)
    assert 2 <= counts["trajectories.nc"] < 41
    for name in counts:
        with xr.open_dataset(partial / name, decode_times=False) as ds:
            assert ds.attrs["run_status"] == "failed"
            assert "no room" in ds.attrs["error"]
    assert f"trajectories.nc {counts['trajectories.nc']}" in res.stderr
    assert not list(partial.glob("**/*.tmp"))


# the write itself fails (a disk filled by another process between the check and the
# write): the room check is switched off, and netCDF-C meets the limit mid-frame
UNCHECKED = """\
import sys
from sphswe_cli.io import netcdf
netcdf.room = lambda path: 1 << 60
from sphswe_cli.cli import main
sys.argv = ["sphswe"] + sys.argv[1:]
main()
"""


def test_a_write_that_fails_midway_keeps_the_frames_before_it(tmp_path):
    (tmp_path / "long.yaml").write_text(LONG)
    res = _run_limited(tmp_path, ["run", "long.yaml", "-o", "RUN", "-q"], code=UNCHECKED)
    assert res.returncode == 1, res.stderr  # not a crash (139) at exit
    assert "Traceback" not in res.stderr
    assert "File too large" in res.stderr and "intact" in res.stderr
    counts = _frames_intact(tmp_path / "RUN.partial")
    for name, n in counts.items():
        assert f"{name} {n}" in res.stderr


def test_output_larger_than_the_free_space_is_refused_up_front(tmp_path, monkeypatch):
    (tmp_path / "long.yaml").write_text(LONG)
    real = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real(p)._replace(free=2_000_000))
    res = cli("run", tmp_path / "long.yaml", "-o", tmp_path / "RUN", "-q")
    assert res.exit_code == 2, res.output
    assert "would write about" in res.stderr and "output.every_steps" in res.stderr
    assert sorted(os.listdir(tmp_path)) == ["long.yaml"]  # nothing written


def test_output_near_the_free_space_is_warned_about(tmp_path, monkeypatch):
    (tmp_path / "long.yaml").write_text(LONG)
    res = cli("validate", tmp_path / "long.yaml", "--json")
    free = int(1.5 * json.loads(res.stdout)["plan"]["output_bytes"])
    real = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda p: real(p)._replace(free=free))
    res = cli("run", tmp_path / "long.yaml", "-o", tmp_path / "RUN", "-q")
    assert res.exit_code == 0, res.output
    assert "warning" in res.stderr and "more than half of it" in res.stderr
    with xr.open_dataset(tmp_path / "RUN" / "grid.nc", decode_times=False) as ds:
        assert "more than half of it" in ds.attrs["warnings"]


@pytest.fixture
def read_only_dir(tmp_path):
    """A directory the process cannot write: a read-only tmpfs as root (where permissions do
    not bind), a mode-555 directory otherwise."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() != 0:
        d.chmod(0o555)
        yield d
        d.chmod(0o755)
        return
    if (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(d)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("root without mount: no way to make a read-only directory here")
    try:
        yield d
    finally:
        subprocess.run(["umount", str(d)], capture_output=True)


def test_a_read_only_destination_is_refused_before_anything_runs(read_only_dir, small_yaml):
    res = cli("run", small_yaml, "-o", read_only_dir / "RUN", "-q")
    assert res.exit_code == 2
    assert "not writable" in res.stderr and "Traceback" not in res.output
    assert os.listdir(read_only_dir) == []

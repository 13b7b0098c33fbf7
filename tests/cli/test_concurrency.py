"""Two processes and one run directory: the second is refused (a lock) and the first goes on
unharmed; the lock goes with its holder, however the holder ends."""

import signal
import subprocess
import sys

import numpy as np
import xarray as xr

from tests.helpers import cli, wait_for_records

LONG = """\
particles:
  count: 4000
time:
  steps: 100000
output:
  every_steps: 5
  grid: false
initial:
  preset: gaussian_bump
checkpoint:
  every_steps: 20
"""


def test_a_second_run_into_the_same_directory_is_refused(tmp_path):
    scen = tmp_path / "long.yaml"
    scen.write_text(LONG)
    run = tmp_path / "RUN"
    first = subprocess.Popen(
        [sys.executable, "-m", "sphswe_cli.cli", "run", str(scen), "-o", str(run), "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for_records(tmp_path / "RUN.partial" / "trajectories.nc", 3)
        for args in (
            ["run", scen, "-o", run, "-q", "--overwrite"],
            ["run", "--resume", run, "-q"],
            ["run", "--resume", tmp_path / "RUN.partial", "-q"],
        ):
            res = cli(*args)
            assert res.exit_code == 2, (args, res.output)
            assert "is being written by sphswe process" in res.stderr
            assert "Traceback" not in res.output
        assert first.poll() is None  # the first run goes on
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 130, err
    with xr.open_dataset(run / "trajectories.nc") as ds:
        assert ds.attrs["run_status"] == "interrupted"
        assert ds.sizes["time"] >= 3 and np.all(np.isfinite(ds["x"].values))
        reached = int(ds["step"].values[-1])  # however fast the run went
    assert not (tmp_path / ".RUN.lock").exists()
    # the holder is gone: the run can be continued (a few steps past where it stopped)
    res = cli("run", "--resume", run, "-q", "--set", f"time.steps={reached + 20}")
    assert res.exit_code == 0, res.output


def test_the_lock_of_a_killed_run_does_not_outlive_it(tmp_path):
    scen = tmp_path / "long.yaml"
    scen.write_text(LONG)
    run = tmp_path / "RUN"
    first = subprocess.Popen(
        [sys.executable, "-m", "sphswe_cli.cli", "run", str(scen), "-o", str(run), "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    wait_for_records(tmp_path / "RUN.partial" / "trajectories.nc", 2)
    first.kill()
    first.wait(timeout=60)
    assert (tmp_path / ".RUN.lock").exists()  # left behind, but no longer held
    res = cli("run", scen, "-o", run, "-q", "--overwrite", "--set", "time.steps=10")
    assert res.exit_code == 0, res.output

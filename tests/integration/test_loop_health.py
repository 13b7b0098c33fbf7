"""Loop health: a loop that reaches its point limit, folds or changes its area too much is
flagged in diagnostics.nc (loop_status), on stderr (even with -q), by analyze, and the run
ends complete_with_warnings; a healthy loop is not flagged."""

import json
from pathlib import Path

import numpy as np
import xarray as xr

from sphswe_cli import layout
from tests.helpers import cli

ROOT = Path(__file__).resolve().parents[2]

# the case of the issue: a narrow Gaussian (support 4 spacings, width 1) shakes the tracers
# of a strong balanced vortex until the loop folds, grows and runs out of points
UNHEALTHY = """\
particles:
  count: 4096
kernel:
  type: gaussian
  support: 4
initial:
  preset: balanced_vortex
physics:
  f0: 1.0
time:
  steps: null
  t_end: 1.0
  dt: 0.005
output:
  every_steps: 100
  grid: false
  trajectories: false
diagnostics:
  every_steps: 10
loops:
  - kind: tracer
    name: ring
    radius: 0.15
    max_points: 1024
"""


def test_an_unhealthy_loop_is_flagged_everywhere(tmp_path):
    scen = tmp_path / "loop.yaml"
    scen.write_text(UNHEALTHY)
    run = tmp_path / "RUN"
    res = cli("run", scen, "-o", run, "-q")
    assert res.exit_code == 0, res.output
    assert "warning: loop 0 (ring) crosses itself" in res.stderr
    assert "warning: loop 0 (ring) reached its point limit" in res.stderr
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        status = ds[layout.LOOP_STATUS].values[:, 0]
        assert status[0] == 0 and status[-1] & layout.LOOP_FLAGS["point_limit_reached"]
        assert np.any(status & layout.LOOP_FLAGS["folded"])
        assert ds.attrs["run_status"] == "complete_with_warnings"
        assert "loop 0 (ring) reached its point limit" in ds.attrs["loop_health"]
        assert ds[layout.LOOP_STATUS].attrs["flag_meanings"] == " ".join(layout.LOOP_FLAGS)
    res = cli("analyze", run, "--format", "json")
    assert res.exit_code == 0
    (loop,) = json.loads(res.stdout)["runs"][0]["circulation"]
    assert "point_limit_reached" in loop["health"] and "folded" in loop["health"]
    assert loop["health_events"]
    assert "loop 0 (ring) is flagged" in res.stderr
    table = cli("analyze", run)
    assert "complete_with_warnings" in table.stdout and "point_limit_reached" in table.stdout


def test_a_healthy_loop_is_not_flagged(tmp_path):
    run = tmp_path / "RUN"
    res = cli(
        "run",
        ROOT / "experiments" / "demo.yaml",
        "-o",
        run,
        "-q",
        "--set",
        "particles.count=4096",
        "--set",
        "output.grid=false",
        "--set",
        "time.t_end=1.6666666666666667",
    )
    assert res.exit_code == 0, res.output
    assert "loop" not in res.stderr
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        assert np.all(ds[layout.LOOP_STATUS].values == 0)
        assert ds.attrs["run_status"] == "complete"
        assert ds.attrs["loop_health"] == "healthy"
    res = cli("analyze", run, "--format", "json")
    assert json.loads(res.stdout)["runs"][0]["circulation"][0]["health"] == "healthy"
    assert "flagged" not in res.stderr

"""sphswe_cli.open_run: a run's datasets in xarray, the scenario as attributes, positions
followed across the periodic edges."""

import numpy as np

import sphswe_cli
from tests.helpers import cli

DRIFT = """\
particles:
  count: 400
diagnostics:
  every_steps: 5
initial:
  preset: null
  depth: 1.0
  u: 0.3
  v: -0.2
output:
  every_steps: 2
  dtype: float64
time:
  steps: 40
  dt: 0.05
"""


def test_open_run_gives_the_datasets_with_the_scenario_and_unwrapped_positions(tmp_path):
    scen = tmp_path / "drift.yaml"
    scen.write_text(DRIFT)
    run = tmp_path / "RUN"
    res = cli("run", scen, "-o", run, "-q", "--set", "loops=[{kind: particles}]")
    assert res.exit_code == 0, res.output
    with sphswe_cli.open_run(run) as r:
        assert set(r) == {"diagnostics", "trajectories", "grid", "loops"}
        assert r.scenario["physics"]["c0"] == 1.0
        for ds in r.values():
            assert ds.attrs["scenario.time.dt"] == 0.05
            assert ds.attrs["scenario.initial.u"] == 0.3
        t = r.trajectories
        assert t["time"].dtype == np.float64  # model time, not dates
        e = r.diagnostics.sel(time=1.0)  # a time of the run selects
        assert int(e["step"]) == 20
        # a uniform flow carries every particle 0.3 * 2 = 0.6 along x and -0.4 along y:
        # across the edges of the unit box, which the folded positions hide
        dx = t["x_unwrapped"].values[-1] - t["x_unwrapped"].values[0]
        dy = t["y_unwrapped"].values[-1] - t["y_unwrapped"].values[0]
        assert np.allclose(dx, 0.6, atol=1e-9) and np.allclose(dy, -0.4, atol=1e-9)
        folded = t["x"].values[-1] - t["x"].values[0]
        assert np.any(np.abs(folded - 0.6) > 0.1)  # some did cross
    res = cli("run", scen, "-o", tmp_path / "RUN2", "-q", "--set", "domain.time_unit=1")
    with sphswe_cli.open_run(tmp_path / "RUN2") as r:
        assert "time" in r.grid.dims  # a dimensionless run reads the same way

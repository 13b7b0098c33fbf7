"""Determinism: the same scenario, seed and thread count give bitwise the same files; one
and two threads agree to 1e-12 (relative to each variable's scale)."""

import numba
import numpy as np
import pytest
import xarray as xr

from tests.helpers import cli

SCENARIO = """\
particles:
  count: 1500
  jitter: 0.2
initial:
  preset: random_balanced
physics:
  f0: 2.0
seed: 7
time:
  steps: 40
output:
  every_steps: 10
  dtype: float64
diagnostics:
  every_steps: 10
loops:
  - kind: tracer
  - kind: particles
    shape: ellipse
    semi_axes: [0.2, 0.1]
"""
FILES = ("trajectories.nc", "grid.nc", "diagnostics.nc", "loops.nc")
# attributes that describe the run's session, not its result
SESSION = {
    "wall_time_s",
    "core_time_s",
    "particle_steps_per_second",
    "history",
    "command_line",
    "date_created",
    "run_id",
}


def _run(tmp_path, name, threads):
    scen = tmp_path / "s.yaml"
    scen.write_text(SCENARIO)
    run = tmp_path / name
    res = cli("run", scen, "-o", run, "-q", "--threads", threads)
    assert res.exit_code == 0, res.output
    return run


def _compare(a, b, rtol):
    for name in FILES:
        with (
            xr.open_dataset(a / name, decode_times=False) as x,
            xr.open_dataset(b / name, decode_times=False) as y,
        ):
            assert set(x.data_vars) == set(y.data_vars)
            for v in x.data_vars:
                p, q = x[v].values, y[v].values
                if rtol == 0:
                    assert np.array_equal(p, q, equal_nan=True), (name, v)
                else:
                    scale = max(np.nanmax(np.abs(p)), 1e-300)
                    assert np.nanmax(np.abs(p - q)) <= rtol * scale, (name, v)
            if rtol == 0:
                keep = {k: val for k, val in x.attrs.items() if k not in SESSION}
                assert keep == {k: val for k, val in y.attrs.items() if k not in SESSION}


def test_same_scenario_seed_and_threads_give_bitwise_identical_files(tmp_path):
    _compare(_run(tmp_path, "A", 1), _run(tmp_path, "B", 1), 0)


def test_one_and_two_threads_agree_to_1e_12(tmp_path):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two threads")
    try:
        _compare(_run(tmp_path, "A", 1), _run(tmp_path, "B", 2), 1e-12)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

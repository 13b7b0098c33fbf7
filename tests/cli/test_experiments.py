"""Every scenario file in experiments/ runs as it is."""

import pathlib

import pytest
import xarray as xr

from .conftest import cli

EXPERIMENTS = pathlib.Path(__file__).resolve().parents[2] / "experiments"
PRESET_FILES = sorted(EXPERIMENTS.glob("*.yaml"))


def test_there_is_a_scenario_for_every_preset():
    from sphswe_cli.presets import PRESETS

    names = {p.stem for p in PRESET_FILES}
    assert set(PRESETS) <= names


@pytest.mark.parametrize("path", PRESET_FILES, ids=[p.stem for p in PRESET_FILES])
def test_experiment_runs_as_is(tmp_path, path):
    run = tmp_path / "RUN"
    res = cli("run", path, "-o", run, "-q")
    assert res.exit_code == 0, res.output
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        assert ds.attrs["run_status"] == "complete"
        key = "E_rel_change" if "momentum: '3.6'" in ds.attrs["scenario"] else "H_rel_change"
        assert abs(ds[key].values).max() < 1e-3

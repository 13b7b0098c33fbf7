"""Every scenario file in experiments/ runs as it is."""

import pathlib

import pytest
import xarray as xr

from tests.helpers import cli

EXPERIMENTS = pathlib.Path(__file__).resolve().parents[2] / "experiments"
PRESET_FILES = sorted(EXPERIMENTS.glob("*.yaml"))


def test_there_is_a_scenario_for_every_preset():
    from sphswe_cli.presets import PRESETS

    names = {p.stem for p in PRESET_FILES}
    assert set(PRESETS) <= names


# the demo (21 s; make demo runs it too) in make slow
@pytest.mark.parametrize(
    "path",
    [pytest.param(p, marks=pytest.mark.slow) if p.stem == "demo" else p for p in PRESET_FILES],
    ids=[p.stem for p in PRESET_FILES],
)
def test_experiment_runs_as_is(tmp_path, path):
    run = tmp_path / "RUN"
    res = cli("run", path, "-o", run, "-q")
    assert res.exit_code == 0, res.output
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        # complete; with warnings only where the quality measures say that the flow outgrew
        # its particles (the strong presets at 4,096 particles), never a loop's or the plan's
        assert ds.attrs["run_status"] in ("complete", "complete_with_warnings")
        if ds.attrs["run_status"] != "complete":
            assert ds.attrs["quality_health"] != "within tolerance"
            assert ds.attrs.get("loop_health", "healthy") == "healthy"
        key = "E_rel_change" if "momentum: '3.6'" in ds.attrs["scenario"] else "H_rel_change"
        assert abs(ds[key].values).max() < 1e-3


@pytest.mark.parametrize("name", sorted(p.stem for p in PRESET_FILES if p.stem not in ("demo",)))
def test_a_preset_scenario_is_what_sphswe_init_writes(name):
    # experiments/PRESET.yaml is `sphswe init PRESET`: its comments and defaults stay true
    from sphswe_cli.presets import PRESETS

    if name not in PRESETS:
        pytest.skip(f"{name} is not a preset's scenario")
    res = cli("init", name)
    assert res.exit_code == 0, res.output
    assert (EXPERIMENTS / f"{name}.yaml").read_text() == res.stdout, (
        f"regenerate it: sphswe init {name} -o experiments/{name}.yaml --overwrite"
    )

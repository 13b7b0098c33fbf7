"""`--set` overrides change exactly the named value, typed by the schema; the scenario
stored in a run reproduces it bit for bit."""

import json

import numpy as np
import pytest
import xarray as xr

from sphswe_cli.scenario import yaml12
from sphswe_cli.scenario.resolve import load, resolve
from tests.helpers import cli


def resolved(path, *overrides):
    res = cli("validate", path, *sum((["--set", o] for o in overrides), []))
    assert res.exit_code == 0, res.output
    return yaml12.load(res.stdout)


def flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


@pytest.mark.parametrize(
    "item,key,value",
    [
        ("kernel.support=3", "kernel.support", 3.0),
        ("time.dt=1e-3", "time.dt", 0.001),
        ("physics.f0=0.5", "physics.f0", 0.5),
        ("momentum=3.7", "momentum", "3.7"),
        ("name=3.7", "name", "3.7"),  # a string field keeps the text
        ("particles.lattice=square", "particles.lattice", "square"),
        ("output.grid_size=[8, 6]", "output.grid_size", [8, 6]),
        ("output.grid=false", "output.grid", False),
        ("time.steps=7", "time.steps", 7),
    ],
)
def test_set_changes_exactly_the_named_value(small_yaml, item, key, value):
    base = flatten(resolved(small_yaml))
    new = flatten(resolved(small_yaml, item))
    assert new[key] == value and type(new[key]) is type(value)
    changed = {k for k in base if base[k] != new[k]}
    assert changed <= {key}


def test_set_on_a_preset_param_and_preset_defaults_layering(small_yaml):
    d = resolved(small_yaml, "initial.preset=balanced_vortex", "initial.params.radius=0.2")
    assert d["initial"]["params"]["radius"] == 0.2
    assert d["physics"]["f0"] == 1.0  # the preset's default, not the built-in 0
    d = resolved(small_yaml, "initial.preset=balanced_vortex", "physics.f0=2")
    assert d["physics"]["f0"] == 2.0  # --set beats the preset


def test_file_beats_preset_defaults(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("initial:\n  preset: balanced_vortex\nphysics:\n  f0: 3\n")
    sc, _, _ = load(p)
    assert sc.physics.f0 == 3.0


def test_yaml_1_2_numbers(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("time:\n  dt: 1e-3\n  cfl: null\n")
    sc, _, _ = load(p)
    assert sc.time.dt == 0.001


def test_resolved_scenario_is_a_fixed_point():
    sc, _ = resolve({"initial": {"preset": "shear_layer"}})
    from sphswe_cli.scenario.resolve import to_yaml

    text = to_yaml(sc)
    again, _ = resolve(yaml12.load(text))
    assert to_yaml(again) == text


def test_stored_scenario_reproduces_the_run_bit_for_bit(tmp_path, small_yaml):
    first = tmp_path / "A"
    args = [
        "--set",
        "initial.preset=random_balanced",
        "--set",
        "particles.jitter=0.2",
        "--set",
        "time.cfl=0.3",
    ]
    assert cli("run", small_yaml, "-o", first, "-q", *args).exit_code == 0
    # validate RUN re-creates the scenario; run RUN repeats it
    res = cli("validate", first)
    assert res.exit_code == 0
    with xr.open_dataset(first / "trajectories.nc") as ds:
        assert res.stdout == ds.attrs["scenario"]
    second = tmp_path / "B"
    assert cli("run", first, "-o", second, "-q", "--threads", "1").exit_code == 0
    for name in ("trajectories.nc", "grid.nc", "diagnostics.nc"):
        with xr.open_dataset(first / name) as a, xr.open_dataset(second / name) as b:
            for v in a.data_vars:
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)


@pytest.mark.parametrize(
    "text,sets,expect",
    [
        ("time:\n  t_end: 0.5\n", [], {"time.steps": None, "time.t_end": 0.5}),
        (
            "initial:\n  preset: balanced_vortex\ntime:\n  t_end: 0.5\n",
            [],
            {"time.steps": None},
        ),  # the preset's default steps: 400 yields to the file
        ("time:\n  steps: 10\n", ["time.t_end=1.0"], {"time.steps": None, "time.t_end": 1.0}),
        (
            "time:\n  dt: 0.01\noutput:\n  every_steps: 10\n",
            ["output.every_time=0.1"],
            {"output.every_steps": None, "output.every_time": 0.1},
        ),
        ("time:\n  t_end: 0.5\n", ["time.steps=7"], {"time.steps": 7, "time.t_end": None}),
    ],
)
def test_giving_one_of_a_pair_clears_the_other_below(tmp_path, text, sets, expect):
    scen = tmp_path / "s.yaml"
    scen.write_text(text)
    res = cli("validate", scen, "--json", *sum((["--set", s] for s in sets), []))
    doc = json.loads(res.stdout)["scenario"] if res.exit_code == 0 else None
    assert res.exit_code == 0, res.stderr
    for key, value in expect.items():
        section, name = key.split(".")
        assert doc[section][name] == value, key


def test_both_of_a_pair_in_one_layer_are_still_refused(tmp_path):
    scen = tmp_path / "s.yaml"
    scen.write_text("time:\n  steps: 10\n  t_end: 0.5\n")
    res = cli("validate", scen)
    assert res.exit_code == 2 and "give exactly one of time.steps and time.t_end" in res.stderr

"""The paper's kernel is free of the length unit (docs/model.md §2): the default
periodic_imq vortex in boxes of side 1, 64 and 256, its lengths, speeds and times scaled to
match, is one dimensionless run: the same omega_max dt, the same energy series relative to
E0 and the same depth field in box units, to round-off; and its masses are interpolated by
default, with a warning where lattice masses would scale the depth."""

import json

import numpy as np
import pytest
import xarray as xr

from sphswe_cli import layout
from tests.helpers import cli_subprocess

SCENARIO = """\
name: unit test of the paper's kernel
domain:
  Lx: {L}
  Ly: {L}
physics:
  c0: 1.0
  f0: {f0}
particles:
  count: 4096
kernel:
  type: periodic_imq
initial:
  preset: balanced_vortex
time:
  steps: 20
output:
  trajectories: false
  every_steps: 10
diagnostics:
  every_steps: 5
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    # lengths x L with c0 H fixed: speeds unchanged, times x L, f0 / L (powers of two, so
    # that every length is scaled exactly)
    out = {}
    for L in (1, 64, 256):
        d = tmp_path_factory.mktemp(f"box{L}")
        scen = d / "imq.yaml"
        scen.write_text(SCENARIO.format(L=L, f0=6.0 / L))
        plan = cli_subprocess("validate", scen, "--json")
        assert plan.returncode == 0, plan.stderr
        r = cli_subprocess("run", scen, "-o", d / "RUN", "-q", "--threads", 1)
        assert r.returncode == 0, r.stderr
        out[L] = json.loads(plan.stdout)["plan"], d / "RUN"
    return out


@pytest.mark.slow  # (with the next: a 20 s fixture of runs in three boxes)
def test_the_plan_is_the_same_in_every_box(runs):
    base = runs[1][0]
    assert base["masses"] == "interpolate"
    for L, (plan, _) in runs.items():
        s = plan["stability"]
        assert s["omega_max_dt"] == pytest.approx(base["stability"]["omega_max_dt"], rel=1e-10), L
        assert plan["dt"] == pytest.approx(base["dt"] * L, rel=1e-12), L
        assert not plan["warnings"], (L, plan["warnings"])


@pytest.mark.slow
def test_the_energy_and_the_depth_are_the_same_in_every_box(runs):
    _, ref = runs[1]
    with (
        xr.open_dataset(ref / layout.DIAGNOSTICS, decode_times=False) as d0,
        xr.open_dataset(ref / layout.GRID, decode_times=False) as g0,
    ):
        e0 = d0["E_rel_change"].values
        h0 = g0["depth"].values
        for L in (64, 256):
            _, run = runs[L]
            with (
                xr.open_dataset(run / layout.DIAGNOSTICS, decode_times=False) as d,
                xr.open_dataset(run / layout.GRID, decode_times=False) as g,
            ):
                assert np.max(np.abs(d["E_rel_change"].values - e0)) < 1e-10, L
                assert np.max(np.abs(g["depth"].values - h0)) < 1e-10, L
                assert np.allclose(g["x"].values, g0["x"].values * L, rtol=1e-12)


def test_lattice_masses_on_the_paper_kernel_are_warned_about(tmp_path):
    scen = tmp_path / "imq.yaml"
    scen.write_text(SCENARIO.format(L=1, f0=6.0))
    r = cli_subprocess("validate", scen, "--set", "particles.masses=lattice")
    assert r.returncode == 0
    assert "particles.masses 'lattice' with kernel periodic_imq" in r.stderr
    assert "use masses 'interpolate'" in r.stderr

"""The quality measures are watched like the energy: a run whose flow rots says so when it
happens, ends ``complete_with_warnings``, and ``analyze`` reports when (also across a
resume)."""

import json
from pathlib import Path

import netCDF4

from tests.helpers import cli

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "experiments" / "demo.yaml"
# the former default (the second-order Gaussian at 1.5 spacings, Verlet) on the demo's
# vortex at 4,096 particles: hq_rms_rel grows past 0.01 over its start at t = 3.0
# (measured), u_U_rms_rel at 3.9
NARROW = (
    "--set",
    "particles.count=4096",
    "--set",
    "kernel.type=gaussian",
    "--set",
    "time.scheme=verlet",
    "--set",
    "loops=[]",
    "--set",
    "output.trajectories=false",
    "--set",
    "output.grid=false",
)


def _report(run):
    res = cli("analyze", run, "--format", "json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)["runs"][0]


def test_a_rotting_flow_is_named_when_it_rots_ends_with_warnings_and_resumes_so(tmp_path):
    run = tmp_path / "RUN"
    # past the crossing (t = 3.0), checkpointing; then extended past the second (3.9)
    res = cli(
        "run",
        DEMO,
        "-o",
        run,
        "-q",
        "--set",
        "time.t_end=3.5",
        "--set",
        "checkpoint.every_steps=50",
        *NARROW,
    )
    assert res.exit_code == 0, res.output
    assert (
        "hq_rms_rel grew from" in res.stderr
        and "diagnostics.quality_tolerance=0.01" in res.stderr
        and "u_U_rms_rel" not in res.stderr
    )
    first = _report(run)
    assert first["status"] == "complete_with_warnings"
    crossed = first["quality"]["crossed"]
    assert first["quality"]["tolerance"] == 0.01 and set(crossed) == {"hq_rms_rel"}
    assert 2.0 < crossed["hq_rms_rel"]["time"] < 3.5, crossed
    # the warning names the step that analyze reports
    assert f"at step {crossed['hq_rms_rel']['step']} " in res.stderr
    with netCDF4.Dataset(run / "diagnostics.nc") as ds:
        assert "hq_rms_rel grew" in ds.getncattr("quality_health")
    table = cli("analyze", run, "--format", "csv").stdout
    assert "quality_crossed_t" in table.splitlines()[0]

    res = cli("run", "--resume", run, "-q", "--set", "time.t_end=4.5")
    assert res.exit_code == 0, res.output
    # told once, when it happened: the resumed run tells only the new crossing
    assert "hq_rms_rel grew" not in res.stderr and "u_U_rms_rel grew" in res.stderr
    r = _report(run)
    assert r["status"] == "complete_with_warnings"
    assert r["quality"]["crossed"]["hq_rms_rel"] == crossed["hq_rms_rel"]
    assert 3.5 < r["quality"]["crossed"]["u_U_rms_rel"]["time"] < 4.5


def test_a_flow_that_keeps_ends_complete(tmp_path):
    # the defaults on the same vortex and time: no crossing
    run = tmp_path / "RUN"
    res = cli(
        "run",
        DEMO,
        "-o",
        run,
        "-q",
        "--set",
        "time.t_end=5",
        "--set",
        "particles.count=4096",
        "--set",
        "loops=[]",
        "--set",
        "output.trajectories=false",
        "--set",
        "output.grid=false",
    )
    assert res.exit_code == 0, res.output
    r = _report(run)
    assert r["status"] == "complete", r["quality"]
    assert r["quality"]["crossed"] == {}


def test_the_tolerance_can_be_turned_off(tmp_path):
    run = tmp_path / "RUN"
    res = cli(
        "run",
        DEMO,
        "-o",
        run,
        "-q",
        "--set",
        "time.t_end=3.5",
        *NARROW,
        "--set",
        "diagnostics.quality_tolerance=null",
    )
    assert res.exit_code == 0 and "grew from" not in res.stderr, res.output
    r = _report(run)
    assert r["status"] == "complete" and r["quality"]["tolerance"] is None

"""The conflict experiment and `sphswe analyze` on sweeps, JSON, plots and partial runs
(docs/analyze.md)."""

import csv
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tests.helpers import SMALL, cli, wait_for_records

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    base = tmp_path_factory.mktemp("sweep")
    scen = base / "s.yaml"
    # SMALL has its own diagnostics section (a second one would be a duplicate key)
    scen.write_text(
        SMALL.replace("diagnostics:\n", "diagnostics:\n  quality: true\n")
        + "initial:\n  preset: random_balanced\nloops:\n  - kind: tracer\n"
        "    radius: 0.2\n  - kind: particles\n    radius: 0.2\n"
    )
    runs = []
    for support in (2.5, 3.0):
        for f0 in (1.0, 2.0):
            run = base / f"run_s{support}_f{f0}"
            res = cli(
                "run",
                scen,
                "-o",
                run,
                "-q",
                "--set",
                f"kernel.support={support}",
                "--set",
                f"physics.f0={f0}",
            )
            assert res.exit_code == 0, res.output
            runs.append(run)
    return runs


def test_csv_has_one_row_per_run_with_the_varied_keys(sweep):
    res = cli("analyze", *sweep, "--format", "csv")
    assert res.exit_code == 0, res.output
    table = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(table) == 4
    assert {"kernel.support", "physics.f0"} <= set(table[0])
    assert "particles.count" not in table[0]  # not varied
    got = {(float(r["kernel.support"]), float(r["physics.f0"])) for r in table}
    assert got == {(2.5, 1.0), (2.5, 2.0), (3.0, 1.0), (3.0, 2.0)}
    for r in table:
        assert float(r["E_max_rel_change"]) < 1e-3
        assert r["loop0_max_rel_change"] and r["loop1_max_rel_change"]


def test_json_has_the_documented_keys(sweep):
    res = cli("analyze", *sweep, "--format", "json")
    data = json.loads(res.stdout)
    assert set(data["varied"]) == {"kernel.support", "physics.f0"}
    for run in data["runs"]:
        assert run["energy"]["E"]["max_rel_change"] is not None
        assert run["energy"]["H"]["max_rel_change"] is not None
        assert run["circulation"][0]["max_rel_change"] is not None
        assert run["circulation"][1]["kind"] == "particles"
        assert run["quality"]["u_U_rms_rel"] >= 0
        assert run["cost"]["particle_steps_per_second"] > 0
        assert run["scenario"]["physics"]["f0"] in (1.0, 2.0)
        assert run["enstrophy"]["q2"]["max_rel_change"] < 1e-12


def test_table_and_plots(sweep, tmp_path):
    res = cli("analyze", *sweep[:2], "--plot", tmp_path / "plots")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0].startswith("runs in ") and "E_max_rel_change" in lines[1]
    pngs = sorted((tmp_path / "plots").glob("*.png"))
    names = {p.name.rsplit("_", 1)[-1] for p in pngs}
    assert {"energy.png", "circulation.png", "depth.png", "pv.png"} <= names
    assert all(p.name.startswith(tuple(r.name + "_" for r in sweep[:2])) for p in pngs)
    assert all(p.stat().st_size > 10_000 for p in pngs)


def test_partial_run_is_analysed(tmp_path):
    scen = tmp_path / "long.yaml"
    scen.write_text(
        "particles:\n  count: 20000\ntime:\n  steps: 100000\noutput:\n"
        "  every_steps: 5\ndiagnostics:\n  every_steps: 5\nloops:\n"
        "  - kind: particles\n    radius: 0.2\n"
    )
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "run",
            str(scen),
            "-o",
            str(tmp_path / "RUN"),
            "-q",
        ]
    )
    wait_for_records(tmp_path / "RUN.partial" / "diagnostics.nc", 4)
    proc.kill()
    proc.wait()
    copy = tmp_path / "COPY.partial"
    shutil.copytree(tmp_path / "RUN.partial", copy)
    res = cli("analyze", tmp_path / "COPY", "--format", "json", "--plot", tmp_path / "p")
    assert res.exit_code == 0, res.output
    run = json.loads(res.stdout)["runs"][0]
    assert run["status"] == "partial" and run["time"]["records"] >= 4
    assert run["energy"]["E"]["max_rel_change"] < 1e-3


def test_analyze_refuses_what_is_not_a_run(tmp_path):
    res = cli("analyze", tmp_path)
    assert res.exit_code == 2 and "not a sphswe run" in res.stderr


@pytest.mark.slow
def test_the_conflict_experiment(tmp_path):
    """The paper's conflict, reproduced by experiments/conflict/run.sh as it is: with unequal
    masses (ratio 4) the (3.6) particle-loop circulation changes at least 100 times less than
    the (3.7) one; with equal masses the two schemes give the same circulation to 1e-12; E is
    bounded under (3.6), H under (3.7)."""
    env = dict(os.environ, SPHSWE=str(Path(sys.executable).parent / "sphswe"))
    if (ROOT / ".venv" / "bin" / "sphswe").exists():  # as after make demo: no activation,
        env.pop("SPHSWE")  # nothing on PATH, the script finds it
        env["PATH"] = "/usr/bin:/bin"
    script = ROOT / "experiments" / "conflict" / "run.sh"
    out = tmp_path / "conflict"
    res = subprocess.run(
        ["bash", str(script), str(out)], capture_output=True, text=True, env=env, timeout=600
    )
    assert res.returncode == 0, res.stderr
    assert "loop0_max_rel_change" in res.stdout  # the one table
    circ, change = {}, {}
    for name in ("m3.6_unequal", "m3.7_unequal", "m3.6_equal", "m3.7_equal"):
        with (
            xr.open_dataset(out / name / "diagnostics.nc") as ds,
            xr.open_dataset(out / name / "trajectories.nc") as tr,
        ):
            g = ds["circulation_trapezoid"].values[:, 0]
            circ[name] = g
            change[name] = np.max(np.abs(g - g[0])) / abs(g[0])
            ratio = float(tr["mass"].max() / tr["mass"].min())
            assert ratio >= 4.0 - 1e-9 if name.endswith("unequal") else ratio < 1 + 1e-12
            kept = "E_rel_change" if name.startswith("m3.6") else "H_rel_change"
            err = np.abs(ds[kept].values)
            assert err.max() < 1e-6
            q = len(err) // 4
            assert err[-q:].max() <= 2 * err[:q].max() + 1e-12  # bounded, no trend
    assert change["m3.6_unequal"] * 100 <= change["m3.7_unequal"], change
    assert np.max(np.abs(circ["m3.6_equal"] - circ["m3.7_equal"])) < 1e-12
    # with unequal masses (3.7) loses E, the energy it does not conserve
    with xr.open_dataset(out / "m3.7_unequal" / "diagnostics.nc") as ds:
        assert (
            np.abs(ds["E_rel_change"].values).max() > 100 * np.abs(ds["H_rel_change"].values).max()
        )


def test_folders_of_runs_and_globs_skip_what_is_not_a_run(sweep, tmp_path):
    base = sweep[0].parent
    (base / "plots").mkdir(exist_ok=True)  # what `make demo` leaves beside its run
    res = cli("analyze", str(base / "*"), "--format", "csv")  # a quoted glob
    assert res.exit_code == 0, res.output
    assert "note: skipped" in res.stderr and "plots" in res.stderr
    assert len(list(csv.DictReader(io.StringIO(res.stdout)))) == 4
    res = cli("analyze", base, "--format", "csv")  # the folder of runs
    assert res.exit_code == 0 and len(list(csv.DictReader(io.StringIO(res.stdout)))) == 4
    res = cli("analyze", base / "plots", "--strict")
    assert res.exit_code == 2 and "not a sphswe run" in res.stderr
    res = cli("analyze", str(tmp_path / "nothing*"))
    assert res.exit_code == 2 and "no sphswe run" in res.stderr


def test_figures_of_same_named_runs_in_two_folders_both_exist(sweep, tmp_path):
    for folder in ("a", "b"):
        shutil.copytree(sweep[0], tmp_path / folder / "run")
    res = cli(
        "analyze", tmp_path / "a" / "run", tmp_path / "b" / "run", "--plot", tmp_path / "figs"
    )
    assert res.exit_code == 0, res.output
    names = {p.name for p in (tmp_path / "figs").glob("*_energy.png")}
    assert names == {"a__run_energy.png", "b__run_energy.png"}


def test_columns_and_markdown(sweep):
    res = cli("analyze", *sweep, "--format", "markdown", "--columns", "E_*,loop*_health")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0] == ("| run | E_max_rel_change | E_drift_rate | loop0_health | loop1_health |")
    assert lines[1].startswith("|---|") and len(lines) == 2 + len(sweep)
    res = cli("analyze", *sweep, "--format", "csv", "--columns", "physics.f0,wall_s")
    assert list(csv.DictReader(io.StringIO(res.stdout)))[0].keys() == {
        "run",
        "physics.f0",
        "wall_s",
    }
    res = cli("analyze", *sweep, "--columns", "nope")
    assert res.exit_code == 2 and "no column 'nope'" in res.stderr and "E_drift_rate" in res.stderr


def test_a_series_that_starts_at_zero_has_an_absolute_change_and_counts_are_integers(tmp_path):
    scen = tmp_path / "rest.yaml"
    scen.write_text(SMALL + "loops:\n  - kind: particles\n")  # no flow, no rotation: 0
    assert cli("run", scen, "-o", tmp_path / "RUN", "-q").exit_code == 0
    data = json.loads(cli("analyze", tmp_path / "RUN", "--format", "json").stdout)["runs"][0]
    loop = data["circulation"][0]
    assert loop["initial"] == 0.0 and loop["max_rel_change"] is None
    # (the default's spectral sums hold the lattice at rest to their tolerance, 1e-8 of the
    # mean depth, not to round-off: measured 1.9e-12)
    assert loop["max_abs_change"] is not None and loop["max_abs_change"] < 1e-10
    assert isinstance(data["cost"]["particles"], int) and isinstance(data["cost"]["steps"], int)
    table = cli("analyze", tmp_path / "RUN", "--columns", "all").stdout
    assert "loop0_max_abs_change" in table and "loop0_max_rel_change" not in table


def test_figures_in_several_formats_and_a_movie(sweep, tmp_path):
    res = cli(
        "analyze",
        sweep[0],
        "--plot",
        tmp_path / "f",
        "--plot-format",
        "png,svg",
        "--movie",
        "vorticity",
    )
    assert res.exit_code == 0, res.output
    names = {p.name for p in (tmp_path / "f").iterdir()}
    stem = sweep[0].name
    for kind in ("energy", "circulation", "depth", "vorticity", "pv"):
        assert {f"{stem}_{kind}.png", f"{stem}_{kind}.svg"} <= names
    movie = [
        n for n in names if n.startswith(f"{stem}_vorticity.") and n.endswith((".mp4", ".gif"))
    ]
    assert movie and (tmp_path / "f" / movie[0]).stat().st_size > 1000
    for bad in (["--plot-format", "bmp"], ["--movie", "nope"]):
        res = cli("analyze", sweep[0], "--plot", tmp_path / "g", *bad)
        assert res.exit_code == 2 and "Traceback" not in res.output
    assert cli("analyze", sweep[0], "--movie", "depth").exit_code == 2  # needs --plot

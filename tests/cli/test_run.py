"""`sphswe run` end to end: files, CF compliance, xarray, progress, exit codes 3 and 130."""

import os
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from tests.helpers import cli, cli_subprocess, wait_for_records

FILES = ("trajectories.nc", "grid.nc", "diagnostics.nc")
DIMENSIONLESS = [
    "--set",
    "domain.length_unit=1",
    "--set",
    "domain.time_unit=1",
    "--set",
    "loops=[{kind: tracer}]",
]


def test_run_writes_three_cf_files_that_open_in_xarray(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    res = cli("run", small_yaml, "-o", run, "--quiet")
    assert res.exit_code == 0, res.output
    assert res.stdout.strip() == str(run)  # results on stdout, nothing else
    assert not (tmp_path / "RUN.partial").exists()
    for name in FILES:
        with xr.open_dataset(run / name) as ds:
            assert ds.attrs["Conventions"] == "CF-1.11"
            assert ds.attrs["run_status"] == "complete"
            assert ds.sizes["time"] == (5 if name == "diagnostics.nc" else 3)
    with xr.open_dataset(run / "trajectories.nc") as ds:
        assert ds.attrs["featureType"] == "trajectory"
        assert ds["x"].dims == ("time", "trajectory")
        assert ds["trajectory"].attrs["cf_role"] == "trajectory_id"
        assert ds["mass"].dims == ("trajectory",) and ds["pv"].dims == ("trajectory",)
        for key in (
            "sphswe_version",
            "command_line",
            "library_versions",
            "scenario",
            "wall_time_s",
            "steps",
            "particle_steps_per_second",
        ):
            assert key in ds.attrs
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        for v in (
            "E",
            "H",
            "momentum_mass_x",
            "momentum_x",
            "mass",
            "omega_max_dt",
            "depth_min",
            "depth_max",
        ):
            assert v in ds
        assert np.all(ds["mass"].values == ds["mass"].values[0])


CALENDAR = ["--set", "output.time_coordinate=calendar"]
EVERYTHING = [
    "--set",
    "output.dtype=float64",
    "--set",
    "physics.f0=1.0",
    "--set",
    "initial.preset=balanced_vortex",
    "--set",
    "diagnostics.quality=true",
    "--set",
    "loops=[{kind: tracer}, {kind: particles, shape: ellipse, semi_axes: [0.2, 0.1]}]",
]
# the checker's one rule a plain model time breaks: it takes any dimension named "time" for
# a CF time (which needs a reference date; CF itself does not standardise names)
PLAIN_TIME = "* Coordinate variable 'time' should have standard_name='time', found: 'None'"


def _cf_findings(tmp_path, run, files):
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    found = {}
    for name in files:
        report = tmp_path / f"{name}.txt"
        ComplianceChecker.run_checker(
            str(run / name),
            ["cf:1.11"],
            verbose=0,
            criteria="strict",
            output_filename=str(report),
            output_format="text",
        )
        text = report.read_text()
        found[name] = {line for line in text.splitlines() if line.startswith("* ")}
        assert ("potential issue" in text) == bool(found[name]), text
    return found


@pytest.mark.parametrize(
    "extra",
    [CALENDAR, CALENDAR + EVERYTHING, DIMENSIONLESS, CALENDAR + DIMENSIONLESS],
    ids=["calendar", "calendar-everything", "dimensionless-plain", "dimensionless-calendar"],
)
def test_every_calendar_file_passes_the_cf_checker(tmp_path, small_yaml, extra):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q", *extra).exit_code == 0
    files = FILES + (("loops.nc",) if "loops" in " ".join(extra) else ())
    assert all((run / f).exists() for f in files)
    for name, found in _cf_findings(tmp_path, run, files).items():
        if extra[:2] == CALENDAR:
            assert not found, (name, found)  # not even a warning
        else:  # a dimensionless plain time is a "time" dimension too
            assert found == {PLAIN_TIME}, (name, found)


def test_a_plain_model_time_selects_in_xarray_and_breaks_only_the_checkers_name_rule(
    tmp_path, small_yaml
):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q", *EVERYTHING).exit_code == 0
    files = FILES + ("loops.nc",)
    for name, found in _cf_findings(tmp_path, run, files).items():
        assert found == {PLAIN_TIME}, (name, found)
    with xr.open_dataset(run / "diagnostics.nc") as ds:  # no decode_times=False
        assert ds["time"].dtype == np.float64 and ds["time"].attrs["units"] == "s"
        t = float(ds["time"][2])
        row = ds.sel(time=t)
        assert int(row["step"]) == 10 and "step" in ds.coords
        assert np.allclose(np.diff(ds["time"].values), ds["time"].values[1])  # even steps
    for name in files:
        with xr.open_dataset(run / name) as ds:
            assert ds["step"].dtype == np.int32 and "step" in ds.coords
            assert np.all(np.diff(ds["step"].values) > 0)
    with xr.open_dataset(run / "grid.nc") as ds:
        assert list(ds["step"].values) == [0, 10, 20]


def test_a_dimensionless_run_opens_in_xarray_and_analyses(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q", *DIMENSIONLESS).exit_code == 0
    with xr.open_dataset(run / "grid.nc") as ds:  # time decoding on: nothing to decode
        assert ds["time"].attrs["units"] == "1" and ds["time"].dtype == np.float64
        assert ds["u"].attrs["units"] == "1" and "standard_name" not in ds["u"].attrs
    res = cli("analyze", run, "--format", "json")
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output


def test_units_are_written_as_given(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    assert (
        cli(
            "run",
            small_yaml,
            "-o",
            run,
            "-q",
            "--set",
            "domain.length_unit=km",
            "--set",
            "domain.time_unit=hours",
        ).exit_code
        == 0
    )
    with xr.open_dataset(run / "grid.nc") as ds:
        assert ds["time"].attrs["units"] == "hours" and ds["time"].dtype == np.float64
    assert (
        cli(
            "run",
            small_yaml,
            "-o",
            run,
            "-q",
            "--overwrite",
            "--set",
            "domain.length_unit=km",
            "--set",
            "domain.time_unit=hours",
            *CALENDAR,
        ).exit_code
        == 0
    )
    with xr.open_dataset(run / "grid.nc", decode_times=False) as ds:
        assert ds["time"].attrs["units"] == "hours since 2000-01-01 00:00:00"
        assert ds["u"].attrs["units"] == "km hours-1"
        assert ds["vorticity"].attrs["units"] == "hours-1"


def test_progress_goes_to_stderr_as_log_lines_when_not_a_terminal(tmp_path, small_yaml):
    res = cli("run", small_yaml, "-o", tmp_path / "RUN")
    assert res.exit_code == 0
    assert res.stdout.strip() == str(tmp_path / "RUN")
    assert "sphswe: 4" in res.stderr and "step 20/20" in res.stderr
    quiet = cli("run", small_yaml, "-o", tmp_path / "RUN2", "--quiet")
    assert quiet.stderr == ""


def test_energy_error_past_threshold_stops_with_exit_3_and_valid_files(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    res = cli(
        "run",
        small_yaml,
        "-o",
        run,
        "-q",
        "--set",
        "initial.preset=gaussian_bump",
        "--set",
        "diagnostics.energy_tolerance=1e-12",
        "--set",
        "time.steps=200",
    )
    assert res.exit_code == 3
    assert "numerically unstable" in res.stderr and "energy_tolerance" in res.stderr
    assert "Traceback" not in res.output
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        assert ds.attrs["run_status"] == "unstable"
        assert ds.sizes["time"] >= 1 and np.all(np.isfinite(ds["E"].values))
    with xr.open_dataset(run / "trajectories.nc") as ds:
        assert np.all(np.isfinite(ds["x"].values))


def test_ctrl_c_keeps_every_frame_and_exits_130(tmp_path):
    scenario = tmp_path / "long.yaml"
    scenario.write_text(
        "particles:\n  count: 20000\ntime:\n  steps: 100000\noutput:\n"
        "  every_steps: 5\n  grid: false\ninitial:\n  preset: gaussian_bump\n"
    )
    run = tmp_path / "RUN"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sphswe_cli.cli", "run", str(scenario), "-o", str(run)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for_records(tmp_path / "RUN.partial" / "trajectories.nc", 3)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    with xr.open_dataset(run / "trajectories.nc") as ds:
        assert ds.attrs["run_status"] == "interrupted"
        assert ds.sizes["time"] >= 3
        assert np.all(np.isfinite(ds["x"].values))


def test_a_killed_run_leaves_readable_partial_files(tmp_path):
    scenario = tmp_path / "long.yaml"
    scenario.write_text(
        "particles:\n  count: 20000\ntime:\n  steps: 100000\noutput:\n"
        "  every_steps: 5\n  grid: false\n"
    )
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "run",
            str(scenario),
            "-o",
            str(tmp_path / "RUN"),
            "-q",
        ]
    )
    partial = tmp_path / "RUN.partial" / "trajectories.nc"
    wait_for_records(partial, 3)
    proc.kill()
    proc.wait()
    copy = tmp_path / "copy.nc"
    shutil.copy(partial, copy)
    with xr.open_dataset(copy) as ds:
        assert ds.sizes["time"] >= 3
        assert np.all(np.isfinite(ds["x"].values[:3]))


def test_help_lists_every_command():
    res = cli("--help")
    assert res.exit_code == 0
    for command in ("run", "validate", "analyze", "sweep", "init", "presets", "reference"):
        assert f"  {command} " in res.stdout, res.stdout
    assert cli("run", "--help").exit_code == 0


def test_presets_and_init_round_trip(tmp_path):
    res = cli("presets")
    assert res.exit_code == 0
    names = [line.split()[0] for line in res.stdout.splitlines()]
    assert set(names) >= {
        "rest",
        "gaussian_bump",
        "inertia_gravity_wave",
        "balanced_vortex",
        "shear_layer",
        "random_balanced",
    }
    for name in names:
        path = tmp_path / f"{name}.yaml"
        res = cli("init", name, "-o", path)
        assert res.exit_code == 0, res.output
        text = path.read_text()
        assert text.startswith("# sphswe scenario") and "# Rest depth" in text or "#" in text
        v = cli("validate", path)
        assert v.exit_code == 0, v.output


def test_subprocess_exit_codes_and_no_traceback(tmp_path, small_yaml):
    ok = cli_subprocess("validate", small_yaml)
    assert ok.returncode == 0 and "particles:" in ok.stdout
    bad = cli_subprocess("run", tmp_path / "missing.yaml", "-o", tmp_path / "RUN")
    assert bad.returncode == 2 and "does not exist" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_missing_parent_folders_of_the_output_are_created(tmp_path, small_yaml):
    run = tmp_path / "a" / "b" / "RUN"
    res = cli("run", small_yaml, "-o", run, "-q")
    assert res.exit_code == 0, res.output
    assert (run / "diagnostics.nc").exists()
    # refused input creates nothing, not even the folders
    res = cli("run", small_yaml, "-o", tmp_path / "c" / "d" / "RUN", "-q", "--set", "time.dt=-1")
    assert res.exit_code == 2 and not (tmp_path / "c").exists()


def test_skip_existing_skips_a_complete_run_only(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q").exit_code == 0
    before = (run / "diagnostics.nc").stat().st_mtime_ns
    res = cli("run", small_yaml, "-o", run, "-q", "--skip-existing")
    assert res.exit_code == 0 and "skipped" in res.stderr and res.stdout.strip() == str(run)
    assert (run / "diagnostics.nc").stat().st_mtime_ns == before
    res = cli("run", small_yaml, "-o", tmp_path / "NEW", "-q", "--skip-existing")
    assert res.exit_code == 0 and (tmp_path / "NEW" / "diagnostics.nc").exists()


@pytest.mark.parametrize(
    "env,expected",
    [({"OMP_NUM_THREADS": "1"}, 1), ({"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "2"}, 1)],
)
def test_the_default_thread_count_follows_the_environment(tmp_path, small_yaml, env, expected):
    run = tmp_path / "RUN"
    proc = subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", "run", str(small_yaml), "-o", str(run), "-q"],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **env},
    )
    assert proc.returncode == 0, proc.stderr
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        assert int(ds.attrs["threads"]) == expected


def test_the_default_thread_count_is_the_cores_this_process_may_use(monkeypatch):
    from sphswe_cli.commands.common import default_threads

    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS"):
        monkeypatch.delenv(var, raising=False)
    assert default_threads() == len(os.sched_getaffinity(0))
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert default_threads() == 3


def test_compressed_output_holds_the_same_data_and_extends(tmp_path):
    scen = tmp_path / "s.yaml"
    scen.write_text(
        "particles:\n  count: 2000\ninitial:\n  preset: random_balanced\n"
        "time:\n  steps: 40\noutput:\n  every_steps: 5\n"
    )
    plain, packed = tmp_path / "PLAIN", tmp_path / "PACKED"
    assert cli("run", scen, "-o", plain, "-q", "--threads", 1).exit_code == 0
    res = cli("run", scen, "-o", packed, "-q", "--threads", 1, "--set", "output.compress=zlib")
    assert res.exit_code == 0, res.output
    import netCDF4

    for name in FILES:
        with netCDF4.Dataset(packed / name) as ds:  # the small diagnostics gain nothing
            assert ds.data_model == (
                "NETCDF4" if name != "diagnostics.nc" else "NETCDF3_64BIT_OFFSET"
            )
        with xr.open_dataset(plain / name) as a, xr.open_dataset(packed / name) as b:
            for v in a.data_vars:
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)
    size = {d: sum((d / n).stat().st_size for n in FILES) for d in (plain, packed)}
    assert size[packed] < size[plain]  # the demo's files: 0.45 (docs/running.md)
    # extending a compressed run: back to netCDF-3 while it runs, compressed again at the end
    res = cli("run", "--resume", packed, "-q", "--threads", 1, "--set", "time.steps=60")
    assert res.exit_code == 0, res.output
    with xr.open_dataset(packed / "trajectories.nc") as ds:
        assert ds.sizes["time"] == 13 and ds.attrs["run_status"] == "complete"
    with netCDF4.Dataset(packed / "trajectories.nc") as ds:
        assert ds.data_model == "NETCDF4"


@pytest.mark.slow  # (14 s)
def test_a_cold_cache_is_announced_and_a_warm_one_is_not(tmp_path, small_yaml):
    """numba compiles the core once per cache (about 8 s here); the notice comes first,
    and the compilation is done on a copy of the stepper before the run's timers start."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    outs = []
    for name in ("COLD", "WARM"):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "sphswe_cli.cli",
                "run",
                str(small_yaml),
                "-o",
                str(tmp_path / name),
            ],
            capture_output=True,
            text=True,
            timeout=600,
            env=env,
        )
        assert proc.returncode == 0, proc.stderr
        outs.append(proc.stderr)
    assert outs[0].startswith("sphswe: compiling the numerical core, once")
    assert "sphswe: compiled in" in outs[0]
    assert "compil" not in outs[1]
    import io

    from sphswe_cli.progress import QuietProgress

    buf = io.StringIO()
    QuietProgress(buf).note("compiling")  # -q: a notice is progress, not a warning
    assert buf.getvalue() == ""

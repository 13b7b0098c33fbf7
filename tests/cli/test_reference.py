"""Solution errors against references: another run, a gridded file, the exact solution."""

import json
import math
import shutil

import netCDF4
import numpy as np
import pytest

from sphswe_cli.solution_error import fourier_interpolate, spectral_curl, time_weights
from tests.helpers import cli

WAVE = """\
particles:
  count: 1024
initial:
  preset: inertia_gravity_wave
  params:
    amplitude: 0.001
kernel:
  type: gaussian
  support: 4
time:
  dt: 0.002
  steps: 200
output:
  every_steps: 50
"""


def band_limited(Lx, Ly, nmax=(5, 4), seed=0):
    rng = np.random.default_rng(seed)
    terms = [
        (a, b, rng.normal(), rng.uniform(0, 2 * math.pi))
        for a in range(-nmax[0], nmax[0] + 1)
        for b in range(-nmax[1], nmax[1] + 1)
    ]

    def f(X, Y):
        return sum(
            c * np.cos(2 * math.pi * (a * X / Lx + b * Y / Ly) + ph) for a, b, c, ph in terms
        )

    return f


def test_fourier_interpolation_is_exact_for_band_limited_fields():
    Lx, Ly, nx, ny = 2.0, 1.5, 12, 10  # modes below the Nyquist frequency of both sides
    f = band_limited(Lx, Ly)
    dx, dy = Lx / nx, Ly / ny
    x, y = 0.1 + dx * np.arange(nx), -0.3 + dy * np.arange(ny)
    X, Y = np.meshgrid(x, y)
    xt = np.random.default_rng(1).uniform(-4, 4, 11)
    yt = np.random.default_rng(2).uniform(-4, 4, 9)
    exact = f(*np.meshgrid(xt, yt))
    got = fourier_interpolate(f(X, Y), x[0], dx, y[0], dy, xt, yt)
    assert np.max(np.abs(got - exact)) < 1e-12 * np.max(np.abs(exact))


def test_spectral_curl_of_a_band_limited_field():
    L, n = 1.0, 16
    x = (np.arange(n) + 0.5) / n
    X, Y = np.meshgrid(x, x)
    k = 2 * math.pi
    u, v = np.sin(k * Y) * np.cos(2 * k * X), np.cos(3 * k * X)
    curl = -3 * k * np.sin(3 * k * X) - k * np.cos(k * Y) * np.cos(2 * k * X)
    assert np.allclose(spectral_curl(u, v, L / n, L / n), curl, atol=1e-11)


@pytest.fixture(scope="module")
def wave_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("wave")
    (d / "wave.yaml").write_text(WAVE)
    assert cli("run", d / "wave.yaml", "-o", d / "RUN", "-q").exit_code == 0
    return d


def report(*args):
    res = cli("analyze", *args, "--format", "json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)["runs"][0]


def test_a_run_against_itself_is_exact(wave_run):
    e = report(wave_run / "RUN", "--reference", wave_run / "RUN")["error"]
    for f in ("depth", "velocity", "vorticity"):
        assert e[f]["rel_l2"] == 0.0 and e[f]["max"] == 0.0
    assert len(e["times"]) == 5 and e["persistence"]["depth"]["rel_l2"] > 0.5


def test_the_analytic_wave_and_a_gridded_file_of_it_agree(wave_run, tmp_path):
    from sphswe_cli.presets import PRESETS
    from sphswe_cli.scenario import yaml12
    from sphswe_cli.solution_error import _namespace, analytic_fields

    with netCDF4.Dataset(wave_run / "RUN" / "grid.nc") as ds:
        scenario = yaml12.load(ds.getncattr("scenario"))
        times = ds["time"][:].data
    mod = PRESETS["inertia_gravity_wave"]
    sol = mod.solution(
        mod.Params.model_validate(scenario["initial"]["params"]), _namespace(scenario)
    )
    # a coarse node-based grid holds the mode-1 wave exactly
    n = 8
    x = np.arange(n) / n
    path = tmp_path / "ref.nc"
    with netCDF4.Dataset(path, "w") as ds:
        ds.createDimension("time", None)
        ds.createDimension("y", n)
        ds.createDimension("x", n)
        for name, dims in (("time", ("time",)), ("x", ("x",)), ("y", ("y",))):
            ds.createVariable(name, "f8", dims)
        ds["x"][:], ds["y"][:], ds["time"][:] = x, x, times
        for name in ("depth", "u", "v"):
            ds.createVariable(name, "f8", ("time", "y", "x"))
        for i, t in enumerate(times):
            f = analytic_fields(sol, t, x, x, (1.0, 1.0))
            for name in ("depth", "u", "v"):
                ds[name][i] = f[name]
    a = report(wave_run / "RUN", "--reference", "analytic")["error"]
    g = report(wave_run / "RUN", "--reference", path)["error"]
    for f in ("depth", "velocity"):
        assert g[f]["rel_l2"] == pytest.approx(a[f]["rel_l2"], rel=1e-6)
    assert g["vorticity"]["rel_l2"] == pytest.approx(a["vorticity"]["rel_l2"], rel=1e-4)
    assert a["depth"]["rel_l2"] < a["persistence"]["depth"]["rel_l2"]


def test_the_analytic_solutions_match_their_formulas():
    from sphswe_cli.presets import PRESETS
    from sphswe_cli.scenario.resolve import resolve

    # the linear wave solves the linearised equations: h_t + H div u = 0,
    # u_t - f0 v + c0 h_x = 0, v_t + f0 u + c0 h_y = 0 (central differences)
    sc, p = resolve(
        {
            "initial": {"preset": "inertia_gravity_wave", "params": {"mode_x": 2, "mode_y": 1}},
            "physics": {"f0": 1.5, "c0": 2.0},
        }
    )
    sol = PRESETS["inertia_gravity_wave"].solution(p, sc)
    X, Y = np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, 1, 5))
    t, e = 0.37, 1e-5
    (h0, U0), (h1, U1) = sol(t - e), sol(t + e)
    h, U = sol(t)
    ht = (h1(X, Y) - h0(X, Y)) / (2 * e)
    ut = [(a - b) / (2 * e) for a, b in zip(U1(X, Y), U0(X, Y))]
    hx = (h(X + e, Y) - h(X - e, Y)) / (2 * e)
    hy = (h(X, Y + e) - h(X, Y - e)) / (2 * e)
    div = ((U(X + e, Y)[0] - U(X - e, Y)[0]) + (U(X, Y + e)[1] - U(X, Y - e)[1])) / (2 * e)
    u, v = U(X, Y)
    assert np.allclose(ht + p.H * div, 0, atol=1e-7)
    assert np.allclose(ut[0] - 1.5 * v + 2.0 * hx, 0, atol=1e-7)
    assert np.allclose(ut[1] + 1.5 * u + 2.0 * hy, 0, atol=1e-7)
    # the gradient-wind vortex and the rest state are steady
    for name in ("balanced_vortex", "rest"):
        sc, p = resolve({"initial": {"preset": name}})
        d0, v0 = PRESETS[name].fields(p, sc)
        d1, v1 = PRESETS[name].solution(p, sc)(5.0)
        assert np.array_equal(d1(X, Y), d0(X, Y))
        assert np.array_equal(v1(X, Y)[0], v0(X, Y)[0])


def test_mismatches_are_refused(wave_run, tmp_path):
    other = tmp_path / "wide.yaml"
    other.write_text(WAVE + "domain:\n  Lx: 2.0\n")
    assert cli("run", other, "-o", tmp_path / "WIDE", "-q").exit_code == 0
    res = cli("analyze", wave_run / "RUN", "--reference", tmp_path / "WIDE")
    assert res.exit_code == 2 and "periodic box" in res.stderr
    shifted = tmp_path / "shift.yaml"
    shifted.write_text(WAVE.replace("steps: 200", "steps: 150"))  # ends before the run
    assert cli("run", shifted, "-o", tmp_path / "SHIFT", "-q").exit_code == 0
    res = cli("analyze", wave_run / "RUN", "--reference", tmp_path / "SHIFT")
    assert res.exit_code == 2 and "--reference" in res.stderr, res.output
    assert "t = 0.4 lies outside the reference's span, t = 0 to 0.3" in res.stderr
    assert "Traceback" not in res.output and len(res.stderr.strip().splitlines()) == 1
    bump = tmp_path / "bump.yaml"
    bump.write_text(
        "particles:\n  count: 400\ninitial:\n  preset: gaussian_bump\ntime:\n  steps: 5\n"
    )
    assert cli("run", bump, "-o", tmp_path / "BUMP", "-q").exit_code == 0
    res = cli("analyze", tmp_path / "BUMP", "--reference", "analytic")
    assert res.exit_code == 2 and "no exact solution" in res.stderr
    empty = tmp_path / "empty.nc"
    with netCDF4.Dataset(empty, "w") as ds:
        ds.createDimension("x", 4)
    res = cli("analyze", wave_run / "RUN", "--reference", empty)
    assert res.exit_code == 2 and "no variable" in res.stderr
    assert "Traceback" not in res.output


def test_a_reference_of_other_physics_is_refused_naming_both_values(wave_run, tmp_path):
    # the wave's own scenario with another f0 (the preset's default is 1): a run of it,
    # and a file with the physics attributes the pseudo-spectral solver writes
    other = tmp_path / "f0.yaml"
    other.write_text(WAVE + "physics:\n  f0: 2.0\n")
    assert cli("run", other, "-o", tmp_path / "F0", "-q").exit_code == 0
    res = cli("analyze", wave_run / "RUN", "--reference", tmp_path / "F0")
    assert res.exit_code == 2, res.output
    assert "its physics.f0 is 2, the run's 1" in res.stderr and "Traceback" not in res.output
    ref = tmp_path / "ref.nc"
    shutil.copy(wave_run / "RUN" / "grid.nc", ref)
    with netCDF4.Dataset(ref, "a") as ds:
        ds.delncattr("scenario")  # (a file: only the physics attributes speak for it)
        ds.setncatts({"physics.c0": 3.0, "physics.f0": 1.0})
    res = cli("analyze", wave_run / "RUN", "--reference", ref)
    assert res.exit_code == 2 and "its physics.c0 is 3, the run's 1" in res.stderr


def test_the_figures_against_a_reference_show_the_error_and_the_difference(wave_run, tmp_path):
    res = cli("analyze", wave_run / "RUN", "--reference", "analytic", "--plot", tmp_path / "p")
    assert res.exit_code == 0, res.output
    names = {p.name for p in (tmp_path / "p").iterdir()}
    assert {"RUN_error.png", "RUN_depth_difference.png", "RUN_depth.png"} <= names, names
    res = cli("analyze", wave_run / "RUN", "--plot", tmp_path / "q")  # no reference: none
    assert not any("error" in p.name or "difference" in p.name for p in (tmp_path / "q").iterdir())


def test_time_weights_interpolate_cubics_exactly_inside_the_span_only():
    times = np.array([0.0, 0.07, 0.1, 0.22, 0.3, 0.41])  # uneven spacing
    cubic = np.poly1d([2.0, -1.0, 0.5, 3.0])
    for t in (0.01, 0.085, 0.15, 0.29, 0.4, 0.41 - 1e-6):
        w = time_weights(times, t, 1e-12)
        assert len(w) == 4
        assert sum(wi * cubic(times[i]) for i, wi in w) == pytest.approx(cubic(t), rel=1e-12)
    assert time_weights(times, 0.22 + 1e-13, 1e-12) == ((3, 1.0),)  # a record: itself
    assert time_weights(times, 0.42, 1e-12) is None and time_weights(times, -0.01, 1e-12) is None
    w = time_weights(times[:2], 0.035, 1e-12)  # two records: the line
    assert [i for i, _ in w] == [0, 1] and [wi for _, wi in w] == pytest.approx([0.5, 0.5])


def test_a_reference_at_another_cadence_is_interpolated_in_time(wave_run, tmp_path):
    # the same run written every 30 steps (0.06) for longer: of the run's times (every
    # 0.1 to 0.4) it has only 0 and 0.3; the others fall between its records
    other = tmp_path / "cadence.yaml"
    other.write_text(
        WAVE.replace("steps: 200", "steps: 240").replace("every_steps: 50", "every_steps: 30")
    )
    assert cli("run", other, "-o", tmp_path / "REF", "-q").exit_code == 0
    e = report(wave_run / "RUN", "--reference", tmp_path / "REF")["error"]
    assert e["times"] == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4])
    timing = e["reference_times"]
    assert timing["records"] == 9 and timing["spacing"] == pytest.approx(0.06)
    assert timing["first"] == 0.0 and timing["last"] == pytest.approx(0.48)
    assert timing["interpolated"] == 3 and "cubic" in timing["method"]
    for f in ("depth", "velocity", "vorticity"):
        series = e[f]["rel_l2_series"]
        assert series[0] == 0.0 and series[3] == 0.0  # shared times: the record itself
        for i in (1, 2, 4):  # interpolated (omega dt = 0.38 a record): a cubic's error
            assert 0 < series[i] < 2e-3, (f, series)
            assert series[i] < 1e-2 * e["persistence"][f]["rel_l2_series"][i]
    # the run against the reference's own records: it covers only t <= 0.4
    res = cli("analyze", tmp_path / "REF", "--reference", wave_run / "RUN")
    assert res.exit_code == 2, res.output
    assert "t = 0.42, 0.48 lie outside the reference's span, t = 0 to 0.4" in res.stderr
    assert "--reference" in res.stderr and "Traceback" not in res.output


def test_the_default_tolerance_of_a_reference_is_the_runs_default():
    from sphswe_cli.analyze import REFERENCE_QUALITY_TOLERANCE
    from sphswe_cli.scenario.schema import QUALITY_TOLERANCE

    assert REFERENCE_QUALITY_TOLERANCE == QUALITY_TOLERANCE  # as docs/analyze.md says


def test_the_reference_quality_is_reported_and_checked(wave_run, tmp_path):
    run = wave_run / "RUN"
    # against itself: the same quality, nothing to warn of
    res = cli("analyze", run, "--reference", run, "--format", "json")
    assert res.exit_code == 0 and "warning" not in res.stderr, res.stderr
    data = json.loads(res.stdout)["runs"][0]
    q = data["error"]["reference_quality"]
    assert q["kind"] == "run" and q["warnings"] == []
    assert q["u_U_rms_rel"] == data["quality"]["u_U_rms_rel"]
    assert q["hq_rms_rel"] == data["quality"]["hq_rms_rel"]
    assert q["time"] == pytest.approx(0.4) and q["tolerance"] == 0.01
    # a coarser reference (fewer particles) is noisier than the run it would judge
    coarse = tmp_path / "coarse.yaml"
    coarse.write_text(WAVE.replace("count: 1024", "count: 400"))
    assert cli("run", coarse, "-o", tmp_path / "COARSE", "-q").exit_code == 0
    own = report(tmp_path / "COARSE")["quality"]
    res = cli("analyze", run, "--reference", tmp_path / "COARSE", "--format", "json")
    assert res.exit_code == 0, res.output
    q = json.loads(res.stdout)["runs"][0]["error"]["reference_quality"]
    assert q["u_U_rms_rel"] == own["u_U_rms_rel"] > data["quality"]["u_U_rms_rel"]
    assert "is of worse quality than the run it judges" in res.stderr
    assert "u_U_rms_rel" in res.stderr and "COARSE" in res.stderr
    table = cli(
        "analyze",
        run,
        "--reference",
        tmp_path / "COARSE",
        "--format",
        "csv",
        "--columns",
        "ref_u_U_rms_rel,u_U_rms_rel",
    )
    row = table.stdout.splitlines()[1].split(",")
    assert float(row[1]) == pytest.approx(own["u_U_rms_rel"]) and float(row[1]) > float(row[2])
    # the coarse run judged by the fine one: no warning
    res = cli("analyze", tmp_path / "COARSE", "--reference", run)
    assert res.exit_code == 0 and "worse quality" not in res.stderr
    # a reference whose own quality grew past its tolerance is warned of, with when
    tight = tmp_path / "tight.yaml"
    tight.write_text(WAVE + "diagnostics:\n  quality_tolerance: 1.0e-8\n")
    assert cli("run", tight, "-o", tmp_path / "TIGHT", "-q").exit_code == 0
    res = cli("analyze", run, "--reference", tmp_path / "TIGHT", "--format", "json")
    assert res.exit_code == 0, res.output
    q = json.loads(res.stdout)["runs"][0]["error"]["reference_quality"]
    assert q["crossed"] and q["tolerance"] == 1e-8
    assert "past its diagnostics.quality_tolerance=1e-08" in res.stderr
    # an exact solution has no quality to doubt
    q = report(run, "--reference", "analytic")["error"]["reference_quality"]
    assert q["kind"] == "analytic" and q["warnings"] == [] and q["u_U_rms_rel"] is None

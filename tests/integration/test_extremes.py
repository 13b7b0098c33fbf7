"""The extremes of the parameters, end to end through the CLI: each either runs with a
bounded error (finite files, the conserved energy within a stated bound) or is refused with
a clear message (exit 2, nothing written) or stopped as unstable (exit 3, files valid) —
never NaNs in a file, never a hang. docs/running.md's table of tested ranges lists these."""

import json
import math
import os

import numba
import numpy as np
import pytest
import xarray as xr

from tests.helpers import cli

# Verlet: the time-step extremes are measured against its known limit, omega_max dt = 2
BASE = """\
particles:
  count: 576
time:
  steps: 200
  scheme: verlet
output:
  every_steps: 100
  grid: false
diagnostics:
  every_steps: 10
"""


def _run(tmp_path, sets, extra=()):
    scen = tmp_path / "s.yaml"
    scen.write_text(BASE)
    args = ["run", scen, "-o", tmp_path / "RUN", "-q", *extra]
    for s in sets:
        args += ["--set", s]
    return cli(*args)


def _plan(tmp_path, sets):
    scen = tmp_path / "s.yaml"
    scen.write_text(BASE)
    args = ["validate", scen, "--json"]
    for s in sets:
        args += ["--set", s]
    res = cli(*args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)["plan"]


def _finite_files(run):
    for name in ("trajectories.nc", "diagnostics.nc"):
        with xr.open_dataset(run / name, decode_times=False) as ds:
            for v in ds.data_vars:
                if ds[v].dtype.kind == "f":
                    assert np.all(np.isfinite(ds[v].values)), (name, v)


def _energy_error(run, key="E"):
    with xr.open_dataset(run / "diagnostics.nc") as ds:
        return float(np.max(np.abs(ds[f"{key}_rel_change"].values)))


def _runs_within(tmp_path, sets, bound, key="E"):
    res = _run(tmp_path, sets)
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    _finite_files(tmp_path / "RUN")
    err = _energy_error(tmp_path / "RUN", key)
    assert err < bound, err
    return err


def _refused(tmp_path, sets, words, extra=()):
    res = _run(tmp_path, sets, extra)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for w in words:
        assert w in res.stderr, (w, res.stderr)
    assert not (tmp_path / "RUN").exists() and not (tmp_path / "RUN.partial").exists()


def _stable_limit(tmp_path, sets):
    plan = _plan(tmp_path, sets)
    return 2.0 / plan["stability"]["omega_max"]


# -- the time step ---------------------------------------------------------------------------


def test_dt_at_90_percent_of_the_stable_limit_runs_accurately(tmp_path):
    sets = ["initial.preset=gaussian_bump"]
    dt = 0.9 * _stable_limit(tmp_path, sets)
    _runs_within(tmp_path, sets + [f"time.dt={dt}"], 1e-3)  # measured 5.2e-5


def test_dt_at_150_percent_is_refused_and_fails_when_forced(tmp_path):
    sets = ["initial.preset=gaussian_bump"]
    dt = 1.5 * _stable_limit(tmp_path, sets)
    _refused(tmp_path, sets + [f"time.dt={dt}"], ["unstable", "largest stable dt"])
    res = _run(tmp_path, sets + [f"time.dt={dt}"], ["--force"])
    assert res.exit_code == 3, res.output
    assert "warning: --force" in res.stderr and "numerically unstable" in res.stderr
    _finite_files(tmp_path / "RUN")  # every frame up to the last good one


@pytest.mark.parametrize("f0_dt", [0.0, 0.5, 1.0, 2.0, 3.0, 3.1, 4.0, 6.0, 8.0, 10.0])
def test_f0_dt_from_0_to_10_runs_or_is_refused_in_a_resonance_band(tmp_path, f0_dt):
    # (the Gaussian of order 2, on which the 8e-5 below was measured: at f0 dt = 6 the
    # default kernel with Verlet keeps E to 5.6e-3)
    sets = ["initial.preset=balanced_vortex", "kernel.type=gaussian"]
    dt = _plan(tmp_path, sets)["dt"]
    sets += [f"time.dt={dt}", f"physics.f0={f0_dt / dt}"]
    plan_ok = (
        cli(
            "validate", tmp_path / "s.yaml", "--json", *sum((["--set", s] for s in sets), [])
        ).exit_code
        == 0
    )
    if plan_ok:
        # stable (every stable branch of the step neutral, docs/model.md §8) but, within
        # half a radian of the resonance at 2 pi, inaccurate: 8.3e-3 measured at f0 dt = 6
        # (the step's growth of 1.00012 there is the lattice's own weak instability, 1.5e-3
        # per unit time, amplified; it once had the step refused); elsewhere at most 8e-5
        near = abs(f0_dt - 2 * math.pi) < 0.5
        _runs_within(tmp_path, sets, 2e-2 if near else 1e-3)
    else:
        _refused(
            tmp_path,
            sets,
            ["unstable", f"f0*dt = {f0_dt:.4g}", "resonance band", "largest stable dt"],
        )


@pytest.mark.parametrize("f0", [100.0, 1000.0])
def test_f0_up_to_1e3(tmp_path, f0):
    sets = ["initial.preset=balanced_vortex", f"physics.f0={f0}"]
    res = _run(tmp_path, sets)
    if res.exit_code == 2:  # the CFL step falls in a resonance band: refused, with a way out
        assert "resonance band" in res.stderr and "largest stable dt" in res.stderr
        dt = float(
            res.stderr.split("largest stable dt for this scene is ")[1].split()[0].rstrip(";,")
        )
        sets.append(f"time.dt={0.95 * dt}")
        res = _run(tmp_path, sets)
    assert res.exit_code == 0, res.output
    _finite_files(tmp_path / "RUN")
    assert _energy_error(tmp_path / "RUN") < 0.05  # measured 2.0e-2 at f0 dt = 62


# -- physics and initial state ---------------------------------------------------------------


@pytest.mark.parametrize("c0", [1e-3, 1e-1, 1e1, 1e3])
def test_c0_from_1e_3_to_1e3_gives_the_same_dimensionless_run(tmp_path, c0):
    # the CFL step scales with 1/sqrt(c0): the energy error is the same number
    err = _runs_within(tmp_path, ["initial.preset=gaussian_bump", f"physics.c0={c0}"], 1e-3)
    assert err == pytest.approx(1.82e-5, rel=0.05)


def test_a_1e_10_perturbation_stays_linear_to_round_off(tmp_path):
    """Linear regime: doubling the amplitude doubles every velocity up to round-off. The
    depth gradient is a sum of O(1/spacing) terms that cancel to 1e-10, so its round-off is
    about 1e-14 (in units of the wave speed): the departure from linearity must stay at that
    level, far below the 1e-11 signal, and not grow over the run."""
    out = []
    # direct sums: the default's spectral sums are accurate to kernel.tolerance (1e-8 of the
    # mean depth), not to round-off, and a 1e-10 anomaly is below that (the plan warns)
    for amp in (1e-10, 2e-10):
        d = tmp_path / f"a{amp}"
        d.mkdir()
        res = _run(
            d,
            [
                "initial.preset=gaussian_bump",
                f"initial.params.amplitude={amp}",
                "kernel.type=gaussian",
                "output.dtype=float64",
                "output.every_steps=25",
                "time.steps=400",
            ],
        )
        assert res.exit_code == 0, res.output
        with xr.open_dataset(d / "RUN" / "trajectories.nc") as ds:
            out.append(np.hypot(ds["u"].values, ds["v"].values))
    signal = np.max(out[0][1:], axis=1)
    noise = np.max(np.abs(out[1] - 2 * out[0]), axis=1)[1:]
    assert np.min(signal) > 1e-12  # the wave is there
    assert np.max(noise) < 1e-12  # round-off of O(1) sums, times a few hundred
    assert np.max(noise / (2 * signal)) < 1e-2
    assert np.max(noise[len(noise) // 2 :]) < 10 * np.max(noise[: len(noise) // 2])  # no growth


def test_depth_within_1_percent_of_zero_runs_or_is_refused_with_the_place(tmp_path):
    low = ["initial.preset=gaussian_bump", "initial.params.amplitude=-0.99"]  # h_min 0.01
    # interpolated masses cannot make so steep a hole: refused, naming where
    _refused(
        tmp_path,
        low + ["kernel.type=gaussian", "particles.masses=interpolate"],
        ["non-positive mass", "at (x, y)"],
    )
    # lattice masses (the default kernel's, by conditioning) run it, the energy bounded
    _runs_within(tmp_path, low, 1e-2)
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        assert float(ds["depth_min"].min()) > 0


@pytest.mark.parametrize("ratio", [10.0, 100.0, 1000.0])
def test_mass_ratios_up_to_1e3(tmp_path, ratio):
    # (3.6) conserves E exactly whatever the masses; H, which (3.6) does not conserve, shows
    # what unequal masses cost (3e-2 at 100, 6e-2 at 1000)
    _runs_within(
        tmp_path,
        [
            "initial.preset=gaussian_bump",
            "particles.masses=alternating",
            f"particles.mass_ratio={ratio}",
        ],
        1e-3,
    )


# -- sizes and supports ----------------------------------------------------------------------


def test_the_smallest_particle_count_the_direct_gaussian_allows(tmp_path):
    # direct sums: the support (6 spacings) must stay below half the box, so 150 particles
    # is the smallest; the default's spectral sums have no such limit
    g = ["kernel.type=gaussian"]
    _refused(tmp_path, g + ["particles.count=144"], ["kernel.support=6", "half the shorter box"])
    _runs_within(tmp_path, g + ["particles.count=150", "initial.preset=gaussian_bump"], 1e-2)
    (tmp_path / "default").mkdir()
    _runs_within(tmp_path / "default", ["particles.count=64", "initial.preset=gaussian_bump"], 1e-2)


def test_the_largest_particle_count_that_fits_in_memory_is_planned_and_one_beyond_refused(tmp_path):
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    fits = int(0.8 * memory / 460)  # 400 bytes a particle, 60 for its share of the grid
    plan = _plan(tmp_path, [f"particles.count={fits}"])
    assert plan["memory_bytes"] < memory
    res = cli(
        "validate", tmp_path / "s.yaml", "--set", f"particles.count={int(1.2 * memory / 400)}"
    )
    assert res.exit_code == 2 and "particles.count" in res.stderr and "GiB" in res.stderr


@pytest.mark.parametrize("support,ok", [(11.9, True), (12.0, False)])
def test_support_just_inside_and_just_outside_half_the_box(tmp_path, support, ok):
    sets = [
        f"kernel.support={support}",
        "initial.preset=gaussian_bump",
        "time.steps=20",
        "kernel.type=gaussian",
    ]  # (direct sums: the limit is theirs)
    if ok:
        # a Gaussian 3 spacings wide makes the interpolation matrix nearly singular: its
        # exact solve (FFT, on the lattice) needs a negative mass, which is refused, saying
        # so; masses 'auto' take lattice masses there (the conditioning), which run
        _refused(
            tmp_path,
            sets + ["particles.masses=interpolate"],
            ["non-positive mass", "masses 'lattice'"],
        )
        _runs_within(tmp_path, sets, 1e-3)
    else:
        _refused(tmp_path, sets, [f"kernel.support={support:g}", "half the shorter box"])


@pytest.mark.parametrize("support,ok", [(1.5, True), (1.49, False)])
def test_support_just_inside_and_just_outside_the_neighbour_limit(tmp_path, support, ok):
    # pi s^2 - 1 >= kernel.min_neighbours = 6: s >= 1.4927
    sets = [
        f"kernel.support={support}",
        "kernel.type=wendland_c2",
        "initial.preset=gaussian_bump",
        "time.steps=20",
    ]
    assert (math.pi * support**2 - 1 >= 6) == ok
    if ok:
        _runs_within(tmp_path, sets, 1e-2)
    else:
        _refused(tmp_path, sets, [f"kernel.support={support:g}", "neighbours"])


LONG = """\
particles:
  count: 256
initial:
  preset: balanced_vortex
  params:
    amplitude: -0.05
    radius: 0.15
time:
  scheme: verlet
  steps: 100000
output:
  every_steps: 10000
  grid: false
diagnostics:
  every_steps: 500
  enstrophy: false
"""


@pytest.mark.slow
def test_1e5_verlet_steps_of_a_balanced_vortex_keep_e_bounded_without_trend(tmp_path):
    """About 17 s. Measured: |E/E0 - 1| at most 3.8e-5; the means of the run's four quarters
    -1.88e-5, -2.00e-5, -1.76e-5, -1.93e-5 (no trend)."""
    scen = tmp_path / "long.yaml"
    scen.write_text(LONG)
    # the default threads (one in make test's workers; the governor backs off to one if a
    # core is busy): 256 particles with the default Gaussian's ~110 neighbours ran 1e4
    # steps in 3.3 s on two threads against 4.6 s on one
    try:
        res = cli("run", scen, "-o", tmp_path / "RUN", "-q")
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert res.exit_code == 0, res.output
    _finite_files(tmp_path / "RUN")
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc", decode_times=False) as ds:
        e = ds["E_rel_change"].values
        assert int(ds["step"].values[-1]) == 100000
    assert np.max(np.abs(e)) < 1e-4
    quarters = [float(q.mean()) for q in np.array_split(e[1:], 4)]
    spread = np.ptp(e)
    assert abs(quarters[-1] - quarters[0]) < 0.5 * spread, (quarters, spread)

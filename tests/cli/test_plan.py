"""The run plan: every derived number, printed by validate, stored in the run and read back
by analyze; build-time checks on request."""

import dataclasses
import json
import math

import netCDF4
import pytest

from sphswe_cli import core, layout
from sphswe_cli.plan import Accuracy, RunPlan, Stability, make_plan
from sphswe_cli.scenario.resolve import resolve
from tests.helpers import cli

SCENARIO = """\
particles:
  count: 900
initial:
  preset: balanced_vortex
time:
  dt: 0.01
  steps: null
  t_end: 1.0
output:
  every_steps: null
  every_time: 0.2
loops:
  - kind: particles
    radius: 0.2
"""


def test_validate_prints_every_derived_number(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO)
    res = cli("validate", path)
    assert res.exit_code == 0, res.output
    lines = [ln.strip("# ").split(":")[0] for ln in res.stderr.splitlines()]
    for f in dataclasses.fields(RunPlan):
        if f.name in ("stability", "accuracy"):
            for g in dataclasses.fields({"stability": Stability, "accuracy": Accuracy}[f.name]):
                key = f"{f.name}.{g.name}"  # (a dict's entries, one line each)
                assert any(ln == key or ln.startswith(key + ".") for ln in lines), key
        elif f.name == "scales":  # one line a scale, with its unit
            assert "scales.wave_speed" in lines and "scales.feature_length" in lines
        elif f.name != "warnings":  # printed one per line, as "warning: ..."
            assert f.name in lines, f.name
    js = cli("validate", path, "--json")
    doc = json.loads(js.stdout)
    assert set(doc) == {"scenario", "plan"}
    assert set(doc["plan"]) == {f.name for f in dataclasses.fields(RunPlan)}


def test_the_plans_numbers(tmp_path):
    sc, params = resolve(_data())
    plan = make_plan(sc, params)
    nx, ny = plan.lattice_shape
    assert plan.particles == nx * ny
    assert plan.spacing == pytest.approx(math.sqrt(sc.domain.Lx * sc.domain.Ly / plan.particles))
    # the default kernel: the periodic Gaussian of order 8, width 3.5 spacings, summed
    # spectrally, with lattice masses (its kernel matrix is ill-conditioned on the lattice)
    assert plan.kernel == "periodic_gaussian" and plan.masses == "lattice"
    assert plan.evaluation == "spectral" and plan.tolerance == 1e-8
    assert plan.support == pytest.approx(core.DEFAULT_SUPPORT["periodic_gaussian"] * plan.spacing)
    assert plan.kernel_params == {"width": pytest.approx(3.5 * plan.spacing), "order": 8}
    assert plan.accuracy.mass_conditioning < 1e-8
    expect_dt = 0.3 * plan.support / (math.sqrt(sc.physics.c0 * plan.depth_max0) + plan.speed_max0)
    assert plan.dt == pytest.approx(expect_dt, rel=1e-15) and plan.dt_from == "time.cfl"
    assert plan.steps == math.ceil(1.0 / plan.dt) and plan.t_end >= 1.0
    assert plan.stability.stable and 0 < plan.stability.omega_max_dt < 2
    assert plan.accuracy.truncation == 0.0  # no cut
    assert plan.accuracy.lattice_ripple > 0
    assert 0 < plan.accuracy.time_error < 1e-3  # Blanes-Moan
    # the former default, the Gaussian cut at four widths, interpolates its masses
    sc2, params2 = resolve({**_data(), "kernel": {"type": "gaussian"}})
    old = make_plan(sc2, params2)
    assert old.masses == "interpolate" and old.kernel_params == {}
    assert old.accuracy.truncation == pytest.approx(math.exp(-16), rel=1e-12)
    assert old.accuracy.mass_conditioning > 1e-8
    # the balanced vortex: H = 1 with a low of 0.1
    assert plan.depth_max0 == pytest.approx(1.0, abs=1e-3)
    assert plan.depth_min0 == pytest.approx(0.9, abs=2e-3)
    assert RunPlan.from_json(plan.to_json()) == plan


def _data():
    return {
        "initial": {"preset": "balanced_vortex"},
        "particles": {"count": 900},
        "time": {"cfl": 0.3, "dt": None, "steps": None, "t_end": 1.0},
    }


def test_a_model_time_cadence_must_be_whole_steps_of_a_chosen_dt():
    sc, params = resolve(
        dict(
            _data(),
            time={"dt": 0.03, "steps": 100},
            output={"every_steps": None, "every_time": 0.2},
        )
    )
    from sphswe_cli.errors import InputError

    with pytest.raises(InputError, match="output.every_time=0.2 is not a whole number"):
        make_plan(sc, params)
    plan = make_plan(
        *resolve(
            dict(
                _data(),
                time={"dt": 0.01, "steps": 100},
                output={"every_steps": None, "every_time": 0.2},
            )
        )
    )
    assert plan.output_every == 20


def test_validate_build_checks_what_needs_particles(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("particles:\n  count: 400\nloops:\n  - kind: particles\n    radius: 0.001\n")
    assert cli("validate", path).exit_code == 0
    res = cli("validate", path, "--build")
    assert res.exit_code == 2 and "too small" in res.stderr and "Traceback" not in res.output


def test_the_plan_is_stored_and_analyze_reads_it_back(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q").exit_code == 0
    plan = json.loads(cli("validate", small_yaml, "--json").stdout)["plan"]
    for name in (layout.DIAGNOSTICS, layout.TRAJECTORIES, layout.GRID):
        with netCDF4.Dataset(run / name) as ds:
            assert json.loads(ds.getncattr(layout.PLAN_ATTR)) == plan
    report = json.loads(cli("analyze", run, "--format", "json").stdout)
    assert report["runs"][0]["plan"] == plan


JITTERED = """\
particles:
  count: 1024
  jitter: {jitter}
  masses: interpolate
kernel:
  type: cubic_spline
initial:
  preset: rest
"""


@pytest.mark.parametrize("jitter,warned", [(0.2, True), (0.05, False)])
def test_interpolated_masses_spread_past_the_cells_areas_are_warned_about(tmp_path, jitter, warned):
    # the cubic spline's indefinite matrix on a lattice jittered by 0.2 spacings: masses
    # from 0.07 to 1.7 times the lattice masses (the cells' areas vary at most 5.4-fold)
    scen = tmp_path / "jittered.yaml"
    scen.write_text(JITTERED.format(jitter=jitter))
    res = cli("validate", scen, "--build")
    assert res.exit_code == 0, res.output
    assert ("particles.masses 'interpolate': the masses range from" in res.stderr) == warned
    strict = cli("validate", scen, "--build", "--strict", "--set", "time.steps=1")
    assert (strict.exit_code == 2) == warned


@pytest.mark.parametrize("every", [0.5, 0.0731, 3.0])
def test_under_cfl_the_step_is_shortened_to_divide_the_output_cadence(every):
    data = {**_data(), "output": {"every_time": every}, "time": {"cfl": 0.3, "t_end": 6.0}}
    sc, params = resolve(data)
    plan = make_plan(sc, params)
    free = make_plan(*resolve({**data, "output": {"every_steps": 7}}))
    k = math.ceil(every / free.dt)  # the fewest steps a cadence may take
    assert plan.dt == every / k <= free.dt and plan.output_every == k
    assert plan.dt_fitted.startswith(f"the CFL step {free.dt:.6g} shortened by")
    assert f"output.every_time={every:g} is {k} steps" in plan.dt_fitted
    assert free.dt_fitted == ""

"""accuracy.target_error: the chosen run, fixed keys, an unreachable target."""

import json
import pathlib

import pytest

from tests.helpers import cli, cli_subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
VORTEX = ROOT / "experiments" / "tradeoff" / "vortex.yaml"
DEMO = ROOT / "experiments" / "demo.yaml"

SCENE = ["--set", "particles.count=null", "--set", "time.t_end=0.3", "--set", "time.steps=null"]


def choice(out):
    return json.loads(out)["scenario"]["accuracy"]["choice"]


def validate(path, *sets, target=None):
    """``sphswe validate PATH --json`` with each of ``sets`` as a ``--set``."""
    args = [a for item in sets for a in ("--set", item)]
    if target is not None:
        args += ["--target-error", str(target)]
    return cli("validate", path, *args, "--json")


@pytest.mark.slow  # (a search of about 20 plans: 15 s)
def test_a_target_is_met_by_the_cheaper_of_the_candidates():
    r = cli("validate", VORTEX, *SCENE, "--target-error", "1e-3", "--json")
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    c = doc["scenario"]["accuracy"]["choice"]
    chosen = c["chosen"]
    assert chosen["predicted_error"] <= 1e-3
    assert doc["plan"]["accuracy"]["predicted_error"]["depth"]["total"] <= 1e-3
    # the plan is the chosen run's
    assert doc["plan"]["particles"] == chosen["particles"]
    assert doc["scenario"]["particles"]["count"] == chosen["settings"]["particles.count"]
    if c["runner_up"]:
        assert c["runner_up"]["predicted_seconds"] >= chosen["predicted_seconds"]
        assert c["runner_up"]["predicted_error"] <= 1e-3


def test_keys_the_user_sets_stay_fixed():
    r = validate(VORTEX, *SCENE[1::2], "particles.count=8192", "time.scheme=verlet", target=0.5)
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["scenario"]["particles"]["count"] == 8192
    assert doc["scenario"]["time"]["scheme"] == "verlet"
    assert set(choice(r.stdout)["fixed"]) >= {"particles.count", "time.scheme"}


def test_a_key_set_on_the_command_line_at_its_default_stays_fixed(tmp_path):
    # --set says what this run is to use, a default value included
    r = validate(VORTEX, *SCENE[1::2], "particles.count=4096", "precision=float64", target=0.5)
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["scenario"]["particles"]["count"] == 4096
    assert doc["scenario"]["precision"] == "float64"
    assert set(choice(r.stdout)["fixed"]) >= {"particles.count", "precision"}
    # a file that writes every key at its default (as sphswe init does) leaves them free
    scen = tmp_path / "s.yaml"
    scen.write_text(
        VORTEX.read_text().replace("count: 16384", "count: 4096") + "precision: float64\n"
    )
    r = validate(scen, "time.t_end=0.3", "time.steps=null", target=0.5)
    assert r.exit_code == 0, r.stderr
    assert choice(r.stdout)["fixed"] == []


@pytest.mark.slow  # (a search of about 40 plans)
def test_an_unreachable_target_is_refused_with_the_best_reachable():
    r = cli(
        "validate",
        VORTEX,
        *SCENE,
        "--target-error",
        "1e-9",
        "--set",
        "accuracy.max_memory_gib=0.05",
    )
    assert r.exit_code == 2
    assert "accuracy.target_error=1e-09" in r.stderr
    assert "the best reachable is" in r.stderr
    assert "Traceback" not in r.stderr


def test_analyze_prints_the_predicted_error_beside_the_measured(tmp_path):
    run = tmp_path / "r"
    r = cli(
        "run",
        DEMO,
        "-o",
        run,
        "-q",
        "--set",
        "particles.count=8192",
        "--set",
        "time.t_end=0.5",
        "--set",
        "output.trajectories=true",
    )
    assert r.exit_code == 0, r.stderr
    r = cli("analyze", run, "--reference", "analytic", "--format", "json")
    assert r.exit_code == 0, r.stderr
    err = json.loads(r.stdout)["runs"][0]["error"]
    predicted = err["predicted"]["depth"]["total"]
    assert 1 / 3 <= predicted / err["depth"]["rel_l2"] <= 3
    text = cli("analyze", run, "--reference", "analytic").stdout
    assert "predicted" in text and "before the run (plan)" in text
    rows = cli("analyze", run, "--reference", "analytic", "--format", "csv").stdout
    assert "depth_err_predicted" in rows.splitlines()[0]


@pytest.mark.slow  # (two searches and two runs in a sweep's workers: 40 s)
def test_a_sweep_chooses_each_runs_settings_from_its_target(tmp_path):
    (tmp_path / "sweep.yaml").write_text(
        f"base: {VORTEX}\n"
        "grid:\n  product:\n    accuracy.target_error: [0.01, 0.003]\n"
        'name: "t={accuracy.target_error}"\n'
        'set: ["time.t_end=0.4", "particles.count=null", "output.trajectories=false"]\n'
    )
    res = cli_subprocess(
        "sweep", tmp_path / "sweep.yaml", "-o", tmp_path / "out", "--workers", "2", timeout=600
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    for run in summary["runs"]:
        target = run["scenario"]["accuracy"]["target_error"]
        choice = run["scenario"]["accuracy"]["choice"]
        assert choice["target_error"] == target
        assert run["plan"]["accuracy"]["predicted_error"]["depth"]["total"] <= target
        assert (
            run["scenario"]["particles"]["count"] == choice["chosen"]["settings"]["particles.count"]
        )


RANDOM = ROOT / "experiments" / "random_balanced.yaml"


def remesh_time(path, *sets):
    from sphswe_cli import target
    from sphswe_cli.scenario.resolve import load

    sc, params, _ = load(path, list(sets))
    return target._remesh_time(sc, params, target.COUNTS)


def test_a_flow_that_mixes_its_particles_is_remeshed_and_a_steady_one_is_not():
    from sphswe_cli import predict, target

    run = ["time.t_end=2.0", "time.steps=null"]
    r = remesh_time(RANDOM, *run)
    assert r["mixing_run"] > predict.MIXING_CAVEAT
    assert r["mixing_between"] <= target.REMESH_MIXING * 1.05
    assert r["every_time"] < 2.0 * target.REMESH_MIXING / r["mixing_run"] * 1.01
    # the steady vortex does not mix; a cadence the user sets is theirs; a chain of
    # particles cannot be remeshed
    assert remesh_time(VORTEX, "time.t_end=0.3", "time.steps=null") is None
    assert remesh_time(RANDOM, *run, "remesh.every_time=0.5", "output.trajectories=false") is None
    chain = "loops=[{kind: particles, shape: circle, radius: 0.2}]"
    assert remesh_time(RANDOM, *run, chain) is None


def test_a_vortex_that_strains_its_lattice_past_rearranging_it_is_remeshed():
    from sphswe_cli import predict, target

    # the balanced_vortex preset (amplitude 0.1, f0 = 1) does not mix (it is round) but
    # shears its lattice by 2.2 to t = 1: unremeshed its particle noise is the error
    # (8.3e-3 at 16,384 particles, the same at 65,536), remeshed every 0.1 it is 9.5e-6
    vortex = ROOT / "experiments" / "balanced_vortex.yaml"
    r = remesh_time(vortex, "time.t_end=1.0", "time.steps=null")
    assert r["mixing_run"] < predict.MIXING_CAVEAT < predict.STRAIN_CAVEAT < r["strain_run"]
    assert r["strain_between"] <= target.REMESH_STRAIN * 1.05
    # half the time: strained 1.1, below the caveat
    assert remesh_time(vortex, "time.t_end=0.5", "time.steps=null") is None
    run = ["time.t_end=1.0", "time.steps=null"]
    doc = json.loads(
        validate(vortex, *run, "remesh.every_time=0.9", "output.trajectories=false").stdout
    )
    assert any(
        "strains its lattice" in c for c in doc["plan"]["accuracy"]["predicted_error"]["caveats"]
    )


@pytest.mark.slow  # (a search of about 40 plans: 20 s)
def test_the_chosen_run_of_a_mixing_flow_is_remeshed():
    r = cli(
        "validate",
        RANDOM,
        *SCENE[:2],
        "--set",
        "time.t_end=2",
        "--set",
        "time.steps=null",
        "--target-error",
        "1e-3",
        "--json",
    )
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    c = doc["scenario"]["accuracy"]["choice"]
    assert c["remesh"]["every_time"] == doc["scenario"]["remesh"]["every_time"]
    assert doc["scenario"]["output"]["trajectories"] is False
    assert doc["plan"]["remesh_every"] is not None
    assert c["chosen"]["settings"]["remesh.every_time"] == c["remesh"]["every_time"]
    assert c["chosen"]["settings"]["remesh.masses"] == "corrected"
    assert doc["scenario"]["remesh"]["masses"] == "corrected"
    assert not c["caveats"]  # the noise between remeshes is within the prediction's reach
    assert "remeshed every" in r.stderr

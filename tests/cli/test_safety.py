"""sphswe deletes only what it can show it wrote, and trusts a file or a checkpoint only
after checking it (docs/running.md, "What sphswe deletes, and what it trusts")."""

import json
import os
import resource
import shutil
import subprocess
import sys

import netCDF4
import numpy as np
import pytest

from sphswe_cli import checkpoint, layout, rundir
from sphswe_cli.sweep import folder_name
from tests.helpers import cli

SCENE = """\
particles:
  count: 150
initial:
  preset: balanced_vortex
time:
  steps: 10
output:
  every_steps: 5
checkpoint:
  every_steps: 5
  every_minutes: null
"""


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "scene.yaml"
    p.write_text(SCENE)
    return p


def _error(res, *words):
    assert res.exit_code == 2, (res.exit_code, res.stderr, res.exception)
    assert "Traceback" not in res.output
    lines = [ln for ln in res.stderr.splitlines() if not ln.startswith("sphswe: warning")]
    assert len(lines) == 1 and lines[0].startswith("sphswe: error: "), res.stderr
    for w in words:
        assert w in res.stderr, (w, res.stderr)


# -- what may be deleted -------------------------------------------------------------------


def test_overwrite_leaves_a_folder_that_is_not_a_run_alone(scene, tmp_path):
    d = tmp_path / "thesis"
    d.mkdir()
    (d / "thesis.tex").write_text("years of work")
    _error(cli("run", scene, "-o", d, "--overwrite"), str(d), layout.MARKER)
    assert (d / "thesis.tex").read_text() == "years of work"


def test_overwrite_replaces_a_run_but_not_a_file_put_into_it(scene, tmp_path):
    run = tmp_path / "RUN"
    assert cli("run", scene, "-o", run, "-q").exit_code == 0
    assert (run / layout.MARKER).is_file()
    first = json.loads((run / layout.MARKER).read_text())["run_id"]
    assert cli("run", scene, "-o", run, "-q", "--overwrite").exit_code == 0
    assert json.loads((run / layout.MARKER).read_text())["run_id"] != first
    (run / "notes.md").write_text("mine")
    _error(cli("run", scene, "-o", run, "-q", "--overwrite"), "notes.md")
    assert (run / "notes.md").read_text() == "mine"


@pytest.mark.parametrize(
    "where", ["", ".", "..", "/", "cwd", "home", "ancestor", "scenario", "symlink", "dangling"]
)
def test_dangerous_outputs_are_refused(scene, tmp_path, monkeypatch, where):
    work = tmp_path / "work"
    work.mkdir()
    (work / "keep.txt").write_text("keep")
    (tmp_path / "keep.txt").write_text("keep")
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(work)
    os.symlink(tmp_path, work / "link")
    os.symlink(tmp_path / "nowhere", work / "dangling")
    target = {
        "cwd": str(work),
        "home": str(home),
        "ancestor": str(tmp_path),
        "scenario": str(scene.parent),
        "symlink": "link",
        "dangling": "dangling",
    }.get(where, where)
    _error(cli("run", scene, "-o", target, "--overwrite"), repr(target))
    assert (work / "keep.txt").is_file() and (tmp_path / "keep.txt").is_file()
    assert scene.is_file() and (home.exists())
    assert not (tmp_path / "nowhere").exists()


def test_sweep_names_are_injective_plain_folders():
    values = [
        "..",
        ".",
        "",
        "/",
        "a/b",
        "../x",
        "%2E",
        "%",
        ".hidden",
        "a b",
        "a_b",
        "a%20b",
        "é",
        "\\",
        "~",
        "x" * 300,
        "x" * 299 + "y",
    ]
    names = [folder_name(v) for v in values]
    assert len(set(names)) == len(names), names
    for n in names:
        assert "/" not in n and n not in ("", ".", "..") and not n.startswith(".")
        assert len(n) <= 200
    assert folder_name("f0=1.0_s=4") == "f0=1.0_s=4"


def test_a_sweep_stays_inside_its_directory(tmp_path, scene):
    from sphswe_cli import sweep

    (tmp_path / "sweep.yaml").write_text(
        f"base: {scene.name}\ngrid:\n  product:\n    name: ['..', '.', 'a/b']\nname: '{{name}}'\n"
    )
    _, _, runs = sweep.load(tmp_path / "sweep.yaml")
    out = tmp_path / "out"
    for name, _, _ in runs:
        assert (out / name).resolve().parent == out.resolve()
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "summary.csv").write_text("mine")
    res = cli("sweep", tmp_path / "sweep.yaml", "-o", tmp_path / "busy")
    _error(res, "not a sphswe sweep")
    assert (tmp_path / "busy" / "summary.csv").read_text() == "mine"


def test_max_wall_must_be_finite(scene, tmp_path):
    for value in ("nan", "inf", "-1", "0"):
        res = cli("run", scene, "-o", tmp_path / "RUN", "--max-wall", value)
        assert res.exit_code == 2 and "max-wall" in res.stderr, (value, res.stderr)
        assert not (tmp_path / "RUN").exists()


# -- what is trusted -----------------------------------------------------------------------


@pytest.fixture
def two_runs(scene, tmp_path):
    """Two runs of the scene to step 10, checkpoints at 5 and 10."""
    out = []
    for name in ("R1", "R2"):
        assert cli("run", scene, "-o", tmp_path / name, "-q").exit_code == 0
        out.append(tmp_path / name)
    return out


def _extend(run):
    return cli("run", "--resume", run, "-q", "--set", "time.steps=15")


def test_a_checkpoint_of_another_run_is_passed_over(two_runs):
    r1, r2 = two_runs
    latest = checkpoint.latest(r1)
    shutil.copy(checkpoint.latest(r2), latest)
    res = _extend(r1)
    assert res.exit_code == 0, res.stderr
    assert latest.name in res.stderr and "another run" in res.stderr
    assert "resuming from the older checkpoint" in res.stderr
    for p in checkpoint.list_checkpoints(r1):
        shutil.copy(checkpoint.latest(r2), p)
    _error(_extend(r1), "another run", "no checkpoint of the run can be trusted")


def _rewrite(path, **changes):
    data = checkpoint.load(path)
    data.update(changes)
    with open(path, "wb") as f:
        np.savez(f, **data)


def test_an_edited_or_non_finite_checkpoint_is_refused(two_runs):
    r1, r2 = two_runs
    for p in checkpoint.list_checkpoints(r1):
        data = checkpoint.load(p)
        x = np.array(data["state_x"])
        x[3] = np.nan
        _rewrite(p, state_x=x)
    _error(_extend(r1), "digest")
    for p in checkpoint.list_checkpoints(r2):
        data = checkpoint.load(p)
        x = np.array(data["state_x"])
        x[3] = np.nan
        _rewrite(p, state_x=x, digest=np.array(checkpoint.digest(dict(data, state_x=x))))
    _error(_extend(r2), "non-finite", "state_x")


def test_a_damaged_latest_checkpoint_falls_back_to_the_older(two_runs, tmp_path):
    r1, r2 = two_runs
    latest = checkpoint.latest(r1)
    latest.write_bytes(latest.read_bytes()[:1000])
    res = _extend(r1)
    assert res.exit_code == 0, res.stderr
    assert latest.name in res.stderr and "cannot be read" in res.stderr
    assert _extend(r2).exit_code == 0
    for name in (layout.DIAGNOSTICS, layout.TRAJECTORIES, layout.GRID):
        with netCDF4.Dataset(r1 / name) as a, netCDF4.Dataset(r2 / name) as b:
            for v in a.variables:
                assert np.array_equal(a[v][:], b[v][:], equal_nan=True), (name, v)


def test_a_truncated_file_is_named_not_scored(two_runs):
    r1, _ = two_runs
    path = r1 / layout.TRAJECTORIES
    with open(path, "r+b") as f:
        f.truncate(path.stat().st_size - 100)
    _error(cli("analyze", r1, "--reference", "analytic"), "trajectories.nc", "damaged")
    _error(_extend(r1), "trajectories.nc")


def test_an_unsealed_run_is_checked_by_its_structure(two_runs):
    """A killed run has no digests: a file whose records end early, or whose time axis
    goes back, is named."""
    r1, _ = two_runs
    marker = rundir.read_marker(r1)
    rundir.write_marker(r1, run_id=marker["run_id"])  # as a kill leaves it: unsealed
    assert cli("analyze", r1).exit_code == 0
    with netCDF4.Dataset(r1 / layout.GRID, "a") as ds:
        ds["time"][1] = -1.0
    _error(cli("analyze", r1), "grid.nc", "not increasing")
    path = r1 / layout.TRAJECTORIES
    with open(path, "r+b") as f:
        f.truncate(path.stat().st_size - 8)
    _error(cli("analyze", r1), "trajectories.nc", "truncated")


def test_a_run_interrupted_at_its_last_step_is_completed(scene, tmp_path):
    """The state of a run stopped after its last step but before it closed as complete:
    a resume or --skip-existing closes it, complete."""
    run = tmp_path / "RUN"
    assert cli("run", scene, "-o", run, "-q").exit_code == 0
    for name in layout.RUN_FILES:
        if (run / name).exists():
            with netCDF4.Dataset(run / name, "a") as ds:
                ds.setncattr(layout.STATUS_ATTR, "interrupted")
    rundir.write_marker(run, run_id=rundir.read_marker(run)["run_id"], sealed=True)
    res = cli("run", scene, "-o", run, "-q", "--skip-existing")
    assert res.exit_code == 0, res.stderr
    assert rundir.completed(run)
    res = cli("run", "--resume", run)
    assert res.exit_code == 2 and "already at step 10" in res.stderr


def test_a_first_frame_that_cannot_be_written_leaves_failed_files(scene, tmp_path):
    run = tmp_path / "RUN"

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))

    proc = subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", "run", str(scene), "-o", str(run), "-q"],
        capture_output=True,
        text=True,
        preexec_fn=limit,
    )
    assert proc.returncode == 1, proc.stderr
    partial = rundir.partial_of(run)
    for name in (layout.DIAGNOSTICS, layout.TRAJECTORIES):
        with netCDF4.Dataset(partial / name) as ds:
            assert ds.getncattr(layout.STATUS_ATTR) == "failed"


def test_a_file_of_the_users_named_like_the_lock_is_left_alone(scene, tmp_path):
    lock = tmp_path / ".RUN.lock"
    lock.write_text("my own file")
    _error(cli("run", scene, "-o", tmp_path / "RUN", "-q"), ".RUN.lock")
    assert lock.read_text() == "my own file"
    assert not (tmp_path / "RUN").exists() and not (tmp_path / "RUN.partial").exists()


def test_a_sweep_run_may_not_take_a_name_the_sweep_writes(tmp_path, scene):
    (tmp_path / "sweep.yaml").write_text(
        f"base: {scene.name}\ngrid:\n  product:\n    name: ['summary.csv']\nname: '{{name}}'\n"
    )
    _error(cli("sweep", tmp_path / "sweep.yaml", "-o", tmp_path / "out"), "summary.csv")


def _set_status(run, status):
    for name in layout.RUN_FILES:
        if (run / name).exists():
            with netCDF4.Dataset(run / name, "a") as ds:
                ds.setncattr(layout.STATUS_ATTR, status)


def _data(run):
    out = {}
    for name in layout.RUN_FILES:
        if (run / name).exists():
            with netCDF4.Dataset(run / name) as ds:
                for v in ds.variables:
                    ds[v].set_auto_mask(False)
                    out[name, v] = np.array(ds[v][:])
    return out


@pytest.mark.parametrize(
    "phase", ["after-the-last-step", "after-the-final-checkpoint", "after-closing", "after-sealing"]
)
@pytest.mark.parametrize("how", ["resume", "skip-existing"])
def test_a_run_stopped_in_any_phase_of_its_end_is_completed(scene, tmp_path, phase, how):
    """The states a kill leaves at each phase of a run's end, made from a finished run:
    ``RUN.partial`` whose files say ``running`` and whose last checkpoint is an earlier
    step (killed after the last step), or the last step (after the final checkpoint);
    whose files say ``complete`` but are not sealed (after closing) or are (after
    sealing, before the rename). ``--resume`` and ``--skip-existing`` complete each,
    the data bitwise the finished run's."""
    done = tmp_path / "done"
    assert cli("run", scene, "-o", done, "-q").exit_code == 0
    want = _data(done)
    run = tmp_path / "RUN"
    partial = rundir.partial_of(run)
    shutil.copytree(done, partial)
    run_id = rundir.read_marker(partial)["run_id"]
    if phase in ("after-the-last-step", "after-the-final-checkpoint"):
        _set_status(partial, "running")
        rundir.write_marker(partial, run_id=run_id)
        if phase == "after-the-last-step":
            checkpoint.latest(partial).unlink()  # the final one was never written
    elif phase == "after-closing":
        rundir.write_marker(partial, run_id=run_id)
    args = (
        ("run", "--resume", run, "-q")
        if how == "resume"
        else ("run", scene, "-o", run, "-q", "--skip-existing")
    )
    res = cli(*args)
    assert res.exit_code == 0, res.stderr
    assert run.is_dir() and not partial.exists()
    assert rundir.completed(run)
    got = _data(run)
    assert set(got) == set(want)
    for key in want:
        assert np.array_equal(got[key], want[key], equal_nan=True), key

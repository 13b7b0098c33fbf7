"""`sphswe sweep` on a dask.distributed LocalCluster: the same numbers as a shell loop, a
rerun that runs nothing, a lost worker whose runs still complete, bad sweep files refused."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import cli

pytest.importorskip("distributed")

BASE = """\
particles:
  count: 400
initial:
  preset: random_balanced
time:
  scheme: verlet
output:
  every_steps: 10
diagnostics:
  every_steps: 5
"""
SWEEP = """\
base: base.yaml
grid:
  product:
    physics.f0: [1.0, 2.0, 3.0]
  zip:
    kernel.support: [5, 6]
    kernel.min_neighbours: [6, 7]
name: "f0={physics.f0}_s={kernel.support}"
set: ["time.steps=STEPS"]
"""
FIGURES = ("E_max_rel_change", "H_max_rel_change", "momentum_max_change", "Q2_max_rel_change")


def _files(tmp_path, steps=20, sweep=SWEEP):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(sweep.replace("STEPS", str(steps)))
    return tmp_path / "sweep.yaml"


def _sweep(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "sphswe_cli.cli", "sweep", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _close(a, b):
    """Numbers equal to 1e-12 relative (1e-15 absolute), in nested dicts and lists alike."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)
    return a == b


def _by_name(summary):
    return {Path(r["path"]).name: r for r in summary["runs"]}


@pytest.mark.slow  # (22 s)
def test_a_sweep_equals_the_shell_loop_and_a_rerun_runs_nothing(tmp_path):
    sweep = _files(tmp_path)
    res = _sweep(sweep, "-o", tmp_path / "OUT", "--workers", 2)
    assert res.returncode == 0, res.stderr
    assert "sweep 6/6: 6 done, 0 skipped, 0 failed" in res.stderr
    summary = json.loads((tmp_path / "OUT" / "summary.json").read_text())
    assert len(summary["runs"]) == 6 and summary["failures"] == []
    assert set(summary["varied"]) == {"physics.f0", "kernel.support", "kernel.min_neighbours"}
    # the same six runs from a shell loop
    loop = tmp_path / "LOOP"
    for f0 in (1.0, 2.0, 3.0):
        for support, nmin in ((5, 6), (6, 7)):
            name = f"f0={f0}_s={support}"
            r = cli(
                "run",
                tmp_path / "base.yaml",
                "-o",
                loop / name,
                "-q",
                "--threads",
                1,
                "--set",
                "time.steps=20",
                "--set",
                f"physics.f0={f0}",
                "--set",
                f"kernel.support={support}",
                "--set",
                f"kernel.min_neighbours={nmin}",
            )
            assert r.exit_code == 0, r.output
    shell = _by_name(json.loads(cli("analyze", loop, "--format", "json").stdout))
    swept = _by_name(summary)
    assert set(shell) == set(swept)
    for name, r in swept.items():
        # equal to the last bits: the loop runs in this process, which may have compiled the
        # core's fastmath sums itself, the sweep's runs load them from numba's cache, and the
        # two can round differently in the last bit (docs/running.md, "Reproducibility")
        for key in ("E", "H"):
            assert _close(r["energy"][key], shell[name]["energy"][key]), (name, key)
        assert _close(r["momentum"], shell[name]["momentum"]), name
    csv_rows = (tmp_path / "OUT" / "summary.csv").read_text().splitlines()
    assert len(csv_rows) == 7 and all(f in csv_rows[0] for f in FIGURES[:2])
    # again: nothing runs, the same summary
    before = (tmp_path / "OUT" / "summary.json").read_text()
    res = _sweep(sweep, "-o", tmp_path / "OUT", "--workers", 2)
    assert res.returncode == 0, res.stderr
    assert "0 done, 6 skipped, 0 failed" in res.stderr
    assert (tmp_path / "OUT" / "summary.json").read_text() == before


def _cmdline(pid):
    try:
        return (
            (Path("/proc") / str(pid) / "cmdline")
            .read_bytes()
            .replace(b"\0", b" ")
            .decode(errors="replace")
        )
    except OSError:
        return ""


def _open_files(pid):
    try:
        return [os.readlink(f) for f in (Path("/proc") / str(pid) / "fd").iterdir()]
    except OSError:
        return []


@pytest.mark.slow
def test_the_runs_of_a_killed_worker_still_complete(tmp_path):
    sweep = _files(tmp_path, steps=1500)
    out = tmp_path / "OUT"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "sweep",
            str(sweep),
            "-o",
            str(out),
            "--workers",
            "2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.time() + 120
        victim = None
        while victim is None and time.time() < deadline:
            # a worker with a run going: a process with a file of this sweep's runs open
            # (make test's other workers run sweeps too)
            for pid in [int(d.name) for d in Path("/proc").iterdir() if d.name.isdigit()]:
                if pid != proc.pid and any(str(out) in t for t in _open_files(pid)):
                    victim = pid
                    break
            time.sleep(0.2)
        assert victim is not None, "no run started"
        assert "spawn_main" in _cmdline(victim)  # a dask worker process, not the sweep
        os.kill(victim, signal.SIGKILL)
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failures"] == [] and len(summary["runs"]) == 6
    # (complete_with_warnings where a 1,500-step run of 400 particles outgrows them)
    assert all(r["status"].startswith("complete") for r in summary["runs"])


@pytest.mark.parametrize(
    "text,words",
    [
        (
            SWEEP.replace("physics.f0", "physics.f00"),
            ["sweep run", "physics.f00", "did you mean 'physics.f0'"],
        ),
        (
            SWEEP.replace("base: base.yaml", "base: nowhere.yaml"),
            ["base 'nowhere.yaml'", "does not exist"],
        ),
        ("base: base.yaml\ngrid: {}\n", ["grid is empty"]),
        ("base: base.yaml\ngrid:\n  product:\n    physics.f0: []\n", ["physics.f0", "empty list"]),
        (SWEEP.replace("grid:", "gird:"), ["gird"]),
        (
            SWEEP.replace('"f0={physics.f0}_s={kernel.support}"', '"{physics.c0}"'),
            ["{physics.c0}", "not a grid key"],
        ),
    ],
)
def test_bad_sweep_files_are_refused_naming_the_problem(tmp_path, text, words):
    sweep = _files(tmp_path, sweep=text)
    res = cli("sweep", sweep, "-o", tmp_path / "OUT")
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for w in words:
        assert w in res.stderr, (w, res.stderr)
    assert not (tmp_path / "OUT").exists()


def test_an_extended_sweep_appends_its_new_runs_and_lists_none_twice(tmp_path):
    small = (
        SWEEP.replace("[1.0, 2.0, 3.0]", "[1.0]")
        .replace("kernel.support: [5, 6]", "kernel.support: [5]")
        .replace("kernel.min_neighbours: [6, 7]", "kernel.min_neighbours: [6]")
    )
    sweep = _files(tmp_path, sweep=small)
    res = _sweep(sweep, "-o", tmp_path / "OUT", "--workers", 1)
    assert res.returncode == 0, res.stderr
    first = json.loads((tmp_path / "OUT" / "summary.json").read_text())["runs"]
    # progress: the counts, the rate and the time to go
    assert "1 done, 0 skipped, 0 failed, 0 running, 0 to go;" in res.stderr
    assert "runs/s, ETA" in res.stderr
    sweep.write_text(sweep.read_text().replace("physics.f0: [1.0]", "physics.f0: [1.0, 2.0]"))
    res = _sweep(sweep, "-o", tmp_path / "OUT", "--workers", 1)
    assert res.returncode == 0, res.stderr
    assert "1 done, 1 skipped, 0 failed" in res.stderr
    runs = json.loads((tmp_path / "OUT" / "summary.json").read_text())["runs"]
    keys = [r["sweep"]["key"] for r in runs]
    assert len(runs) == 2 and len(set(keys)) == 2
    assert runs[0] == first[0]  # the old entry kept as it was, the new one appended
    assert runs[1]["sweep"]["values"]["physics.f0"] == 2.0
    assert [r["sweep"]["name"] for r in runs] == ["f0=1.0_s=5", "f0=2.0_s=5"]
    rows = (tmp_path / "OUT" / "summary.csv").read_text().splitlines()
    assert len(rows) == 3 and "sweep_key" in rows[0] and keys[1] in rows[2]

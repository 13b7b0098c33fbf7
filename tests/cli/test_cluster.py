"""``sphswe sweep --cluster``: batch jobs through dask-jobqueue (docs/sweeps.md).

The scheduler is stood in for by ``sbatch`` and ``scancel`` scripts on PATH that run each
job script here, in a session of its own, and kill that session. The sweep on them gives
the LocalCluster sweep's summary and files bit for bit, with runs paused before a short
walltime and a job cancelled in the middle of its run: those runs are resumed, and marked
so, not failed."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from sphswe_cli import sweep as sw
from sphswe_cli.errors import InputError
from tests.helpers import cli

pytest.importorskip("dask_jobqueue")

SBATCH = """\
#!/usr/bin/env bash
# stand-in for SLURM's sbatch: run the job script here, in a session of its own
set -eu
dir="${SPHSWE_STANDIN_JOBS:?}"
id=$$
cp "$1" "$dir/$id.sh"
setsid bash "$dir/$id.sh" > "$dir/$id.log" 2>&1 < /dev/null &
echo $! > "$dir/$id.pid"
echo "Submitted batch job $id"
"""
SCANCEL = """\
#!/usr/bin/env bash
# stand-in for SLURM's scancel: kill the job's session
dir="${SPHSWE_STANDIN_JOBS:?}"
for id in "$@"; do
  [ -f "$dir/$id.pid" ] || continue
  echo "$id" >> "$dir/cancelled"
  kill -KILL -- "-$(cat "$dir/$id.pid")" 2>/dev/null || true
done
"""
BASE = """\
particles:
  count: 400
initial:
  preset: random_balanced
time:
  scheme: verlet
  steps: 12000
output:
  every_steps: 1000
diagnostics:
  every_steps: 1000
checkpoint:
  every_steps: 1000
"""
SWEEP = """\
base: base.yaml
grid:
  product:
    physics.f0: [1.0, 2.0, 3.0, 4.0]
name: "f0={physics.f0}"
"""


@pytest.mark.parametrize(
    "text,kind,seconds",
    [
        ("1-02:00:00", "slurm", 93600),
        ("00:30:00", "pbs", 1800),
        ("30", "slurm", 1800),
        ("30", "pbs", 30),
        ("02:30", "lsf", 9000),
        ("02:30", "sge", 150),
        ("90", "lsf", 5400),
    ],
)
def test_walltimes_are_read_as_each_scheduler_writes_them(text, kind, seconds):
    assert sw.walltime_seconds(text, kind) == seconds


@pytest.mark.parametrize("text", ["soon", "1:2:3:4", "00:00:00", "-5"])
def test_a_walltime_that_is_not_one_is_refused(text):
    with pytest.raises(InputError, match="walltime"):
        sw.walltime_seconds(text, "slurm")


def test_cluster_options_are_read_as_yaml_values():
    assert sw.cluster_options(
        ["cores=4", "queue=short", "walltime=01:00:00", "job_extra_directives=[--qos=low]"]
    ) == {
        "cores": 4,
        "queue": "short",
        "walltime": "01:00:00",
        "job_extra_directives": ["--qos=low"],
    }
    with pytest.raises(InputError, match="KEY=VALUE"):
        sw.cluster_options(["cores"])


def test_the_run_key_is_the_values_whatever_their_order():
    assert sw.run_key({"a": 1, "b": 2.5}) == sw.run_key({"b": 2.5, "a": 1})
    assert sw.run_key({"a": 1, "b": 2.5}) != sw.run_key({"a": 1, "b": 2.0})


def _files(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    return tmp_path / "sweep.yaml"


@pytest.mark.parametrize(
    "args,words",
    [
        (["--cluster-option", "cores=1"], ["--cluster-option", "need --cluster"]),
        (["--cluster", "slurm", "--scheduler", "tcp://127.0.0.1:1"], ["give one of them"]),
        (
            [
                "--cluster",
                "slurm",
                "--cluster-option",
                "cores=1",
                "--cluster-option",
                "memory=1GB",
                "--cluster-option",
                "nosuch=1",
            ],
            ["SLURMCluster refused", "nosuch"],
        ),
        (["--cluster", "slurm", "--cluster-option", "walltime=soon"], ["walltime 'soon'"]),
    ],
)
def test_bad_cluster_settings_are_refused_before_anything_runs(tmp_path, args, words):
    res = cli("sweep", _files(tmp_path), "-o", tmp_path / "OUT", *args)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for w in words:
        assert w in res.stderr, (w, res.stderr)
    assert not list((tmp_path / "OUT").glob("f0=*"))


def _standins(tmp_path):
    bin_dir, jobs = tmp_path / "bin", tmp_path / "jobs"
    bin_dir.mkdir()
    jobs.mkdir()
    for name, text in (("sbatch", SBATCH), ("scancel", SCANCEL)):
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    env = dict(
        os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", SPHSWE_STANDIN_JOBS=str(jobs)
    )
    return env, jobs


def _arrays(run):
    """Every variable of every file of a run, as arrays."""
    out = {}
    for path in sorted(Path(run).glob("*.nc")):
        with netCDF4.Dataset(path) as ds:
            for name, var in ds.variables.items():
                out[f"{path.name}:{name}"] = np.array(var[:])
    return out


@pytest.mark.slow
def test_a_slurm_sweep_equals_the_local_one_with_jobs_cancelled_and_timed_out(tmp_path):
    sweep = _files(tmp_path)
    local = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "sweep",
            str(sweep),
            "-o",
            str(tmp_path / "LOCAL"),
            "--workers",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert local.returncode == 0, local.stderr
    env, jobs = _standins(tmp_path)
    out = tmp_path / "SLURM"
    # a walltime of 30 s: a run pauses about 15 s after its job started, and resumes in
    # the next job (or on the same worker's time left)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sphswe_cli.cli",
            "sweep",
            str(sweep),
            "-o",
            str(out),
            "--cluster",
            "slurm",
            "--cluster-option",
            "cores=1",
            "--cluster-option",
            "memory=1GB",
            "--cluster-option",
            "walltime=00:00:30",
            "--max-jobs",
            "2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline, victim = time.time() + 300, None
        while victim is None and time.time() < deadline:
            # a run in the middle: its first checkpoint written, the run not ended
            started = [p for p in out.glob("*.partial") if list(p.glob("checkpoints/*.npz"))]
            if started:
                victim = started[0].name.removesuffix(".partial")
                live = [f.stem for f in jobs.glob("*.pid")]
                subprocess.run(["scancel", *live], env=env, check=True)
            time.sleep(0.2)
        assert victim is not None, "no run got to its first checkpoint"
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
    assert proc.returncode == 0, err
    assert (jobs / "cancelled").read_text().split(), "no job was cancelled"
    summary = json.loads((out / "summary.json").read_text())
    reference = json.loads((tmp_path / "LOCAL" / "summary.json").read_text())
    assert summary["failures"] == [] and len(summary["runs"]) == 4
    by_name = {r["sweep"]["name"]: r for r in summary["runs"]}
    assert by_name[victim]["sweep"]["resumed"], "the cancelled run is not marked resumed"
    for r in reference["runs"]:
        name = r["sweep"]["name"]
        mine = by_name[name]
        assert mine["sweep"]["key"] == r["sweep"]["key"]
        for part in ("energy", "momentum", "mass", "circulation", "quality", "status"):
            assert mine[part] == r[part], (name, part)
        a, b = _arrays(tmp_path / "LOCAL" / name), _arrays(out / name)
        assert a.keys() == b.keys()
        for k in a:
            assert np.array_equal(a[k], b[k]), (name, k)  # bit for bit
    assert any(r["sweep"]["pauses"] for r in summary["runs"]), "no run met the walltime"


@pytest.mark.parametrize(
    "kind,walltime,line",
    [
        ("slurm", "00:10:00", "#SBATCH -t 00:10:00"),
        ("pbs", "00:10:00", "walltime=00:10:00"),
        ("lsf", "00:10", "#BSUB -W 00:10"),
        ("sge", "00:10:00", "h_rt=00:10:00"),
    ],
)
def test_each_scheduler_gets_its_walltime_and_workers_that_retire_before_it(kind, walltime, line):
    cluster, seconds = sw.job_cluster(
        kind, {"cores": 2, "memory": "2GB", "walltime": walltime, "queue": "q1"}, threads_per_run=1
    )
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert seconds == 600
    assert line in script and "q1" in script
    # two workers of one thread, one run at a time each, retiring 30 s (half the margin of
    # 60 s) before the walltime; a run's own limit is the full margin before it
    assert "--nworkers 2" in script and "--nthreads 1" in script
    assert "--lifetime 570s" in script and f"--resources {sw.RUN_RESOURCE}=1" in script


def test_a_scheduler_that_is_not_there_is_refused_in_one_paragraph(tmp_path, monkeypatch):
    monkeypatch.setattr(sw, "SCHEDULER_TIMEOUT_S", 2)
    res = cli("sweep", _files(tmp_path), "-o", tmp_path / "OUT", "--scheduler", "tcp://127.0.0.1:9")
    assert res.exit_code == 2, res.output
    assert "cannot reach a dask scheduler" in res.stderr and "Traceback" not in res.output
    assert not (tmp_path / "OUT").exists()

"""Checkpoints and resume: a run killed, interrupted or paused and then resumed writes the
same data, bit for bit, as the run that was never stopped (same thread count)."""

import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr

from sphswe_cli import checkpoint, layout

STEPS = 600
SCENARIO = f"""\
name: resume test
particles:
  count: 12000
  masses: lattice
kernel:
  type: wendland_c2
initial:
  preset: balanced_vortex
time:
  steps: {STEPS}
  scheme: verlet  # (what is tested is the resume, not the composition: the cheapest)
output:
  every_steps: 10
diagnostics:
  every_steps: 5
  quality: true
checkpoint:
  every_steps: 40
  every_minutes: null
loops:
  - kind: tracer
    name: ring
    radius: 0.2
    n_points: 64
  - kind: particles
    name: chain
    radius: 0.3
"""
FILES = (layout.DIAGNOSTICS, layout.TRAJECTORIES, layout.GRID, layout.LOOPS)


def sphswe(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "sphswe_cli.cli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def records(path):
    try:
        with netCDF4.Dataset(path) as ds:
            return ds.dimensions["time"].size
    except (OSError, KeyError):
        return 0


def stop_after(proc, path, n, sig, timeout=120.0):
    """Send ``sig`` once ``path`` holds ``n`` records; the run must still be going."""
    deadline = time.time() + timeout
    while records(path) < n and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be stopped; make it longer"
    proc.send_signal(sig)
    return proc.communicate(timeout=120)


def assert_same_data(a_dir, b_dir, files=FILES):
    for name in files:
        with (
            xr.open_dataset(a_dir / name, decode_times=False) as a,
            xr.open_dataset(b_dir / name, decode_times=False) as b,
        ):
            assert a.sizes == b.sizes, name
            for v in list(a.data_vars) + list(a.coords):
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("resume") / "vortex.yaml"
    path.write_text(SCENARIO)
    return path


# (two threads, slower to start and bitwise the same as one, in make slow)
@pytest.fixture(
    scope="module",
    params=[1, pytest.param(2, marks=pytest.mark.slow)],
    ids=["1-thread", "2-threads"],
)
def reference(request, scenario, tmp_path_factory):
    threads = request.param
    # a few steps of the same scene first, so that every run below loads the core from
    # numba's cache: a process that compiles a fastmath gather can round it differently in
    # the last bit from one that loads it (docs/running.md, "Reproducibility"), and the guarantee is
    # between runs of the cached core
    warm = tmp_path_factory.mktemp(f"warm{threads}") / "RUN"
    assert (
        sphswe(
            "run", scenario, "-o", warm, "-q", "--threads", threads, "--set", "time.steps=12"
        ).wait(timeout=600)
        == 0
    )
    run = tmp_path_factory.mktemp(f"ref{threads}") / "RUN"
    proc = sphswe("run", scenario, "-o", run, "-q", "--threads", threads)
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return threads, run


# (one kill in make test, all three in make slow)
@pytest.mark.parametrize(
    "at_record",
    [pytest.param(9, marks=pytest.mark.slow), 45, pytest.param(85, marks=pytest.mark.slow)],
)
def test_sigkill_then_resume_is_bitwise_the_uninterrupted_run(
    reference, scenario, tmp_path, at_record
):
    threads, ref = reference
    run = tmp_path / "RUN"
    proc = sphswe("run", scenario, "-o", run, "-q", "--threads", threads)
    stop_after(proc, tmp_path / "RUN.partial" / layout.DIAGNOSTICS, at_record, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    partial = tmp_path / "RUN.partial"
    ck = checkpoint.latest(partial)
    assert ck is not None
    killed_at = records(partial / layout.DIAGNOSTICS)
    saved = int(checkpoint.load(ck)[f"records_{layout.DIAGNOSTICS}"])
    assert saved <= killed_at
    res = sphswe("run", "--resume", run, "-q", "--threads", threads)
    out, err = res.communicate(timeout=600)
    assert res.returncode == 0, err
    assert not partial.exists() and out.strip() == str(run)
    with (
        xr.open_dataset(run / layout.DIAGNOSTICS) as ds,
        xr.open_dataset(ref / layout.DIAGNOSTICS) as expected,
    ):
        # the status and the loops' health (flagged on this rippling kernel) carry over
        assert ds.attrs["run_status"] == expected.attrs["run_status"]
        assert ds.attrs["run_status"].startswith("complete")
        assert ds.attrs[layout.LOOP_HEALTH_ATTR] == expected.attrs[layout.LOOP_HEALTH_ATTR]
        assert int(ds["step"].values[-1]) == STEPS
    assert_same_data(ref, run)


@pytest.mark.parametrize(
    "sig,code", [pytest.param(signal.SIGTERM, 143, marks=pytest.mark.slow), (signal.SIGINT, 130)]
)
def test_signals_checkpoint_mark_the_files_and_resume(reference, scenario, tmp_path, sig, code):
    threads, ref = reference
    if threads == 2 and sig == signal.SIGINT:
        pytest.skip("one signal with two threads is enough")
    run = tmp_path / "RUN"
    proc = sphswe("run", scenario, "-o", run, "--threads", threads)
    out, err = stop_after(proc, tmp_path / "RUN.partial" / layout.DIAGNOSTICS, 30, sig)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert f"sphswe run --resume {run}" in err
    for name in FILES:
        with xr.open_dataset(run / name) as ds:
            assert ds.attrs["run_status"] == "interrupted"
    with xr.open_dataset(run / layout.DIAGNOSTICS) as ds:
        last = int(ds["step"].values[-1])
    # the checkpoint is the state where it stopped: nothing is redone
    assert int(checkpoint.load(checkpoint.latest(run))["state_nstep"]) >= last
    res = sphswe("run", "--resume", run, "-q", "--threads", threads)
    out, err = res.communicate(timeout=600)
    assert res.returncode == 0, err
    assert_same_data(ref, run)


def test_max_wall_pauses_and_resumes(reference, scenario, tmp_path):
    threads, ref = reference
    if threads == 2:
        pytest.skip("once is enough")
    run = tmp_path / "RUN"
    proc = sphswe("run", scenario, "-o", run, "--threads", threads, "--max-wall", "0.02")
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert "paused" in err and f"sphswe run --resume {run}" in err
    with xr.open_dataset(run / layout.DIAGNOSTICS) as ds:
        assert ds.attrs["run_status"] == "paused"
        assert int(ds["step"].values[-1]) < STEPS
    res = sphswe("run", "--resume", run, "-q", "--threads", threads)
    assert res.wait(timeout=600) == 0, res.stderr.read()
    assert_same_data(ref, run)


def test_a_finished_run_is_extended(reference, scenario, tmp_path):
    threads, ref = reference
    if threads == 2:
        pytest.skip("once is enough")
    run = tmp_path / "RUN"
    first = sphswe(
        "run", scenario, "-o", run, "-q", "--threads", threads, "--set", f"time.steps={STEPS // 2}"
    )
    assert first.wait(timeout=600) == 0
    again = sphswe("run", "--resume", run, "-q", "--threads", threads)
    out, err = again.communicate(timeout=600)
    assert again.returncode == 2 and "already at step" in err
    more = sphswe(
        "run", "--resume", run, "-q", "--threads", threads, "--set", f"time.steps={STEPS}"
    )
    out, err = more.communicate(timeout=600)
    assert more.returncode == 0, err
    # the first run ended on its cadences, so the extension is the long run itself
    assert_same_data(ref, run)
    bad = sphswe("run", "--resume", run, "--set", "physics.f0=2")
    out, err = bad.communicate(timeout=600)
    assert bad.returncode == 2 and "physics.f0" in err and "Traceback" not in err


SPECTRAL = """\
particles:
  count: 400
initial:
  preset: random_balanced
time:
  scheme: verlet
  steps: 100
output:
  every_steps: 10
diagnostics:
  every_steps: 1
checkpoint:
  every_steps: 10
"""


@pytest.mark.parametrize("at", [20, pytest.param(80, marks=pytest.mark.slow)])
def test_a_spectral_run_resumed_is_bitwise_the_uninterrupted_run(tmp_path, at):
    """The periodic kernel's sums (NUFFT) depend on the storage order: the force a resume
    recomputes is the one the uninterrupted run had with the depth fused into it, and it
    is computed before the first step reorders the storage (step 80: the particles are
    put in cell order every 16 steps). Before, the first step after a resume differed by
    1e-16, which this noisy flow amplified to 2e-5 in E by step 1,000."""
    scene = tmp_path / "spectral.yaml"
    scene.write_text(SPECTRAL)
    whole, part = tmp_path / "WHOLE", tmp_path / "PART"
    for args in (
        ("run", scene, "-o", whole),
        ("run", scene, "-o", part, "--set", f"time.steps={at}"),
        ("run", "--resume", part, "--set", "time.steps=100"),
    ):
        proc = sphswe(*args, "-q", "--threads", 1)
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err
    assert_same_data(whole, part, files=FILES[:3])

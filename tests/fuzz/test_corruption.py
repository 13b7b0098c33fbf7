"""Corruption fuzzing of every file of a small run: damage one file (truncated at a random
offset, a bit flipped, a record or entry removed, an attribute edited), then ``analyze``,
``validate`` and ``--resume``. Each must either give the numbers of the intact run (the
same report, the same scenario, the resumed run's data bitwise the uninterrupted run's) or
exit 2 with one error line naming the damaged file. Never a silent difference.

Two runs of one scene are made once: ``A`` to its end (20 steps), ``B`` to step 10, whose
extension to 20 steps by ``--resume`` must be ``A`` bit for bit. An example damages a copy
of each the same way.
"""

import json
import shutil
import zipfile
from pathlib import Path

import netCDF4
import numpy as np
import pytest
from hypothesis import event, example, given, note
from hypothesis import strategies as st

from sphswe_cli import checkpoint, layout
from sphswe_cli.io import netcdf
from tests.fuzz.harness import check_result, fuzz_settings, sandbox

SCENARIO = """\
particles:
  count: 256
initial:
  preset: balanced_vortex
time:
  steps: 20
output:
  every_steps: 5
diagnostics:
  every_steps: 5
  quality: true
checkpoint:
  every_steps: 5
  every_minutes: null
  keep: 2
loops:
  - kind: tracer
    name: ring
    radius: 0.2
    n_points: 32
"""
NC_FILES = (layout.DIAGNOSTICS, layout.TRAJECTORIES, layout.GRID, layout.LOOPS)
TARGETS = (*NC_FILES, layout.MARKER, "checkpoint-latest", "checkpoint-older")
KINDS = ("truncate", "bitflip", "remove", "edit")


@pytest.fixture(scope="module")
def runs(worker, tmp_path_factory):
    """``(A, B, analyze report of A, validate output of A)``."""
    d = tmp_path_factory.mktemp("corruption")
    (d / "s.yaml").write_text(SCENARIO)
    for args in (
        ("run", "s.yaml", "-o", "A", "-q"),
        ("run", "s.yaml", "-o", "B", "-q", "--set", "time.steps=10"),
    ):
        res = worker.invoke(d, *args)
        assert res.exit_code == 0, res.stderr
    report = worker.invoke(d, "analyze", "A", "--format", "json", "--reference", "analytic")
    assert report.exit_code == 0, report.stderr
    scenario = worker.invoke(d, "validate", "A")
    assert scenario.exit_code == 0, scenario.stderr
    return d / "A", d / "B", _report(report.stdout), scenario.stdout


def _report(text):
    """An analyze report without the paths, which differ between copies."""
    data = json.loads(text)
    for r in data["runs"]:
        r.pop("path", None)
        r.pop("files", None)
    return data


def _resolve(run, target):
    if target.startswith("checkpoint-"):
        found = checkpoint.list_checkpoints(run)
        return found[-1] if target.endswith("latest") or len(found) < 2 else found[-2]
    return run / target


def _truncate(path, frac):
    size = path.stat().st_size
    with open(path, "r+b") as f:
        f.truncate(int(size * frac))


def _bitflip(path, frac, bit):
    size = path.stat().st_size
    at = min(int(size * frac), size - 1)
    with open(path, "r+b") as f:
        f.seek(at)
        b = f.read(1)[0]
        f.seek(at)
        f.write(bytes([b ^ (1 << bit)]))


def _remove(path, frac):
    """A record of a netCDF file, an entry of the marker or of a checkpoint."""
    if path.suffix == ".nc":
        with netCDF4.Dataset(path) as ds:
            n = len(ds.dimensions[netcdf._record_dimension(ds)])
        netcdf.truncate_records(path, min(int(n * frac), n - 1))
    elif path.suffix == ".json":
        data = json.loads(path.read_text())
        files = sorted(data["files"])
        if files:
            del data["files"][files[min(int(len(files) * frac), len(files) - 1)]]
        path.write_text(json.dumps(data))
    else:
        data = checkpoint.load(path)
        keys = sorted(data)
        del data[keys[min(int(len(keys) * frac), len(keys) - 1)]]
        with open(path, "wb") as f:
            np.savez(f, **data)


def _edit(path, frac):
    """An attribute of a netCDF file, a value of the marker, the scenario of a checkpoint."""
    if path.suffix == ".nc":
        with netCDF4.Dataset(path, "a") as ds:
            names = sorted(ds.ncattrs())
            name = names[min(int(len(names) * frac), len(names) - 1)]
            value = ds.getncattr(name)
            ds.setncattr(name, value + " " if isinstance(value, str) else value)
            if not isinstance(value, str):
                ds.setncattr(name, str(value) + "0")
    elif path.suffix == ".json":
        data = json.loads(path.read_text())
        data["run_id"] = "0" * 32
        path.write_text(json.dumps(data))
    else:
        data = checkpoint.load(path)
        data["scenario"] = np.array(str(data["scenario"][()]).replace("count: 256", "count: 255"))
        with open(path, "wb") as f:
            np.savez(f, **data)


def damage(path, kind, frac, bit):
    {
        "truncate": lambda: _truncate(path, frac),
        "bitflip": lambda: _bitflip(path, frac, bit),
        "remove": lambda: _remove(path, frac),
        "edit": lambda: _edit(path, frac),
    }[kind]()


def _names(res, path):
    """An exit 2 names the damaged file."""
    assert path.name in res.stderr, f"exit 2 does not name {path.name}: {res.stderr}"


def assert_same_data(a_dir, b_dir):
    for name in NC_FILES:
        with netCDF4.Dataset(a_dir / name) as a, netCDF4.Dataset(b_dir / name) as b:
            assert set(a.variables) == set(b.variables), name
            for v in a.variables:
                a[v].set_auto_mask(False)
                b[v].set_auto_mask(False)
                assert np.array_equal(a[v][:], b[v][:], equal_nan=True), (name, v)


@fuzz_settings(24, deadline_s=120.0)
@given(
    target=st.sampled_from(TARGETS),
    kind=st.sampled_from(KINDS),
    frac=st.floats(0.0, 1.0),
    bit=st.integers(0, 7),
)
@example(target=layout.TRAJECTORIES, kind="truncate", frac=0.8, bit=0)
@example(target=layout.DIAGNOSTICS, kind="bitflip", frac=0.9, bit=3)
@example(target=layout.GRID, kind="remove", frac=0.5, bit=0)
@example(target=layout.DIAGNOSTICS, kind="edit", frac=0.9, bit=0)
@example(target=layout.MARKER, kind="bitflip", frac=0.5, bit=1)
@example(target="checkpoint-latest", kind="truncate", frac=0.5, bit=0)
@example(target="checkpoint-latest", kind="bitflip", frac=0.6, bit=5)
@example(target="checkpoint-latest", kind="edit", frac=0.0, bit=0)
def test_damaged_files_are_never_scored(worker, runs, target, kind, frac, bit):
    """One file damaged: analyze and validate of the finished run, and the extension of the
    shorter run by --resume, each reproduce the intact run or exit 2 naming the file."""
    a_ref, b_ref, report, scenario = runs
    note(f"{kind} {target} at {frac:.3f} (bit {bit})")
    with sandbox() as d:
        a, b = d / "A", d / "B"
        shutil.copytree(a_ref, a)
        shutil.copytree(b_ref, b)
        for run in (a, b):
            damage(_resolve(run, target), kind, frac, bit)
        hit_a, hit_b = _resolve(a_ref, target), _resolve(b_ref, target)

        codes = []
        res = worker.invoke(d, "analyze", "A", "--format", "json", "--reference", "analytic")
        check_result(res, ["analyze", "A"], {0, 2}, 0)
        codes.append(res.exit_code)
        if res.exit_code == 0:
            assert _report(res.stdout) == report, "analyze reported other numbers"
        else:
            _names(res, hit_a)

        res = worker.invoke(d, "validate", "A")
        check_result(res, ["validate", "A"], {0, 2}, 0)
        codes.append(res.exit_code)
        if res.exit_code == 0:
            assert res.stdout == scenario, "validate read another scenario"
        else:
            _names(res, hit_a)

        res = worker.invoke(d, "run", "--resume", "B", "-q", "--set", "time.steps=20")
        check_result(res, ["run", "--resume", "B"], {0, 2}, 0)
        event(f"{target.split('.')[0]}: analyze, validate, resume exit {codes + [res.exit_code]}")
        if res.exit_code == 0:
            assert_same_data(a_ref, b)
        else:
            _names(res, hit_b)


def test_intact_copies_reproduce_the_runs(worker, runs):
    """The baseline the fuzzing compares with: the extension of B is A bitwise."""
    a_ref, b_ref, _, _ = runs
    with sandbox() as d:
        shutil.copytree(b_ref, d / "B")
        res = worker.invoke(d, "run", "--resume", "B", "-q", "--set", "time.steps=20")
        assert res.exit_code == 0, res.stderr
        assert_same_data(a_ref, d / "B")
        assert zipfile.is_zipfile(checkpoint.latest(d / "B"))
        assert not Path(d / "B.partial").exists()

"""`sphswe sweep`: a parameter grid of runs, each one task on dask.distributed.

A sweep file (YAML) names a base scenario, a grid of overrides and a run-name template::

    base: vortex.yaml            # a path (relative to the sweep file), or a mapping inline
    grid:
      product:                   # every combination ...
        physics.f0: [1.0, 2.0]
        kernel.support: [4, 6]
      zip:                       # ... of these, taken together (equal lengths)
        particles.count: [1024, 4096]
        time.dt: [0.02, 0.01]
    name: "f0={physics.f0}_s={kernel.support}_n={particles.count}"
    set: ["time.t_end=2.0"]      # overrides for every run (optional)

Every run is validated (resolved and planned) before any starts, so a bad key stops the
sweep with exit 2 and nothing written. Each run is ``sphswe run`` in a subprocess on a
worker (one thread unless ``--threads-per-run``), writing ``DIR/NAME`` exactly as the
command would: a complete run is skipped, a stopped one resumed; a failed run does not stop
the others; a lost worker's task is retried. The sweep ends with ``DIR/summary.json`` and
``DIR/summary.csv`` (the analyze report of every run, failures with their messages).
"""

import ctypes
import hashlib
import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from pydantic import Field, ValidationError, field_validator, model_validator

from . import analyze, rundir, runner
from ._version import __version__
from .errors import InputError
from .plan import make_plan
from .scenario import yaml12
from .scenario.resolve import format_validation_error, parse_yaml, resolve
from .section import Section

TEMPLATE_FIELD = re.compile(r"\{([^{}]+)\}")


class Grid(Section):
    """The parameter grid: ``product`` (every combination) and ``zip`` (lists taken
    together); the runs are their product."""

    product: dict[str, list] = Field(default_factory=dict)
    zip: dict[str, list] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _shape(self):
        if not self.product and not self.zip:
            raise ValueError("the grid is empty: give grid.product or grid.zip")
        for part in ("product", "zip"):
            for key, values in getattr(self, part).items():
                if not values:
                    raise ValueError(f"grid.{part}.{key} is an empty list")
        lengths = {len(v) for v in self.zip.values()}
        if len(lengths) > 1:
            raise ValueError(f"grid.zip lists must have equal lengths, not {sorted(lengths)}")
        both = set(self.product) & set(self.zip)
        if both:
            raise ValueError(f"{', '.join(sorted(both))} in both grid.product and grid.zip")
        return self


class SweepFile(Section):
    """A sweep: base scenario, grid, run names."""

    base: str | dict = Field(description="The base scenario: a path, or the scenario inline.")
    grid: Grid
    name: str | None = Field(None, description="Run-name template with {key} fields; default "
                             "every grid key and value.")
    set: list[str] = Field(default_factory=list, description="Overrides for every run.")

    @field_validator("name")
    @classmethod
    def _template(cls, v):
        if v is not None and not v.strip():
            raise ValueError(f"name {v!r} is empty")
        return v


def _value_text(v):
    """A grid value as ``--set`` text (YAML flow for lists and mappings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


#: the characters a run name keeps as they are; every other one is percent-encoded
_PLAIN = re.compile(r"[A-Za-z0-9._=+,-]")
#: the longest run name written out in full (a file system allows 255 bytes)
MAX_NAME = 200
SWEEP_MARKER = "sphswe-sweep.json"
#: the names of what the sweep writes in its directory (no run may take one)
RESERVED = ("base.yaml", "summary.json", "summary.csv", SWEEP_MARKER)


def folder_name(text):
    """The run folder for a run name: injective, and never a path separator, ``.``,
    ``..``, a hidden name or an empty one.

    Letters, digits and ``. _ = + , -`` stay; every other character, ``%`` itself among
    them, becomes ``%XX`` for each byte of its UTF-8 form; a leading ``.`` becomes ``%2E``;
    an empty name becomes ``%``. A result longer than :data:`MAX_NAME` keeps its first 180
    characters, then ``~`` (which is always encoded elsewhere) and 16 hex digits of the
    SHA-256 of the whole name."""
    out = "".join(c if _PLAIN.fullmatch(c) else
                  "".join(f"%{b:02X}" for b in c.encode("utf-8", "surrogatepass"))
                  for c in text)
    if out.startswith("."):
        out = "%2E" + out[1:]
    if not out:
        out = "%"
    if len(out) > MAX_NAME:
        digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:16]
        out = out[:180] + "~" + digest
    return out


def load(path):
    """``(base_text, where, runs)`` of a sweep file; ``runs`` lists ``(name, overrides)``.
    Raises :class:`InputError` naming what is wrong."""
    path = Path(path)
    try:
        data = yaml12.load(path.read_text())
    except FileNotFoundError:
        raise InputError(f"sweep file {path} does not exist") from None
    except Exception as exc:
        raise InputError(f"sweep file {path}: malformed YAML: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"sweep file {path}: expected a mapping with base, grid, name")
    try:
        sweep = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, f"sweep file {path}", SweepFile)
                         .replace("invalid scenario", "invalid")) from None
    if isinstance(sweep.base, str):
        base_path = (path.parent / sweep.base)
        if not base_path.is_file():
            raise InputError(f"sweep file {path}: base {sweep.base!r} does not exist "
                             f"({base_path})")
        base_text, where = base_path.read_text(), str(base_path)
    else:
        base_text, where = yaml12.dump(sweep.base), f"{path} (base)"
    product = list(sweep.grid.product.items())
    zipped = list(sweep.grid.zip.items())
    combos = itertools.product(*[v for _, v in product]) if product else [()]
    runs = []
    for combo in combos:
        for row in (zip(*[v for _, v in zipped]) if zipped else [()]):
            values = dict(zip([k for k, _ in product], combo))
            values.update(zip([k for k, _ in zipped], row))
            overrides = list(sweep.set) + [f"{k}={_value_text(v)}" for k, v in values.items()]
            if sweep.name is not None:
                missing = [f for f in TEMPLATE_FIELD.findall(sweep.name) if f not in values]
                if missing:
                    raise InputError(f"sweep file {path}: name field {{{missing[0]}}} is not "
                                     "a grid key")
                name = TEMPLATE_FIELD.sub(lambda m, v=values: _value_text(v[m.group(1)]),
                                          sweep.name)
            else:
                name = "_".join(f"{k.split('.')[-1]}={_value_text(v)}"
                                for k, v in values.items())
            runs.append((folder_name(name), overrides, values))
    names = [n for n, _, _ in runs]
    taken = next((n for n in names if n in RESERVED), None)
    if taken is not None:
        raise InputError(f"sweep file {path}: a run would be named {taken!r}, which the sweep "
                         "writes itself; change the name template")
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise InputError(f"sweep file {path}: two runs are both named {dup!r}; put every "
                         "grid key in the name template")
    return base_text, where, runs


def check(base_text, where, runs):
    """Resolve and plan every run (no state is built): the first bad one is an
    :class:`InputError` naming the run."""
    data = parse_yaml(base_text, where)
    for name, overrides, _ in runs:
        try:
            sc, params = resolve(data, overrides, where)
            make_plan(sc, params)
        except InputError as exc:
            raise InputError(f"sweep run {name!r}: {exc}") from None


def _die_with_parent():
    """In the child, before exec: the kernel kills it (SIGKILL) when its parent, the worker,
    dies, so that a lost worker leaves no run writing behind it (Linux; elsewhere a no-op)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def run_one(scenario_path, run_dir, overrides, threads):
    """One run of the sweep (on a worker): skip it if complete, resume it if stopped (from
    its last checkpoint), else start it afresh. Returns ``{"run", "status", "message",
    "seconds"}``."""
    t0 = time.perf_counter()
    run_dir = Path(run_dir)
    if rundir.completed(run_dir):
        return {"run": str(run_dir), "status": "skipped", "message": "complete already",
                "seconds": 0.0}
    cmd = [sys.executable, "-m", "sphswe_cli.cli", "run"]
    if runner.resumable(run_dir):
        cmd += ["--resume", str(run_dir)]
    else:  # nothing, or files without a checkpoint (stopped before its first): start again
        cmd += [str(scenario_path), "-o", str(run_dir), "--overwrite"]
        for item in overrides:
            cmd += ["--set", item]
    cmd += ["-q", "--threads", str(threads)]
    env = dict(os.environ, NUMBA_NUM_THREADS=str(max(threads, 1)))
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env,
                          preexec_fn=_die_with_parent)
    errors = [ln.removeprefix("sphswe: error: ") for ln in proc.stderr.splitlines()
              if ln.startswith("sphswe: error")]
    if proc.returncode != 0 and not errors:
        errors = proc.stderr.strip().splitlines()[-1:] or [f"killed by signal "
                                                            f"{-proc.returncode}"]
    return {"run": str(run_dir),
            "status": "done" if proc.returncode == 0 else f"failed (exit {proc.returncode})",
            "message": errors[0] if errors else "", "seconds": time.perf_counter() - t0}


def summarize(out, outcomes):
    """Write ``summary.json`` and ``summary.csv`` in ``out``: the analyze report of every
    run that has files, and every failure with its message."""
    reports, failures = [], []
    for o in outcomes:
        if o["status"].startswith("failed"):
            failures.append(o)
        if analyze.is_run(o["run"]):
            try:
                reports.append(analyze.summarize(o["run"]))
            except InputError as exc:
                failures.append(dict(o, message=str(exc)))
    tmp = Path(out) / ".summary.json.tmp"
    tmp.write_text(json.dumps({"runs": reports, "varied": analyze.varied_keys(reports),
                               "failures": failures}, indent=2) + "\n")
    os.replace(tmp, Path(out) / "summary.json")
    if reports:
        tmp = Path(out) / ".summary.csv.tmp"
        tmp.write_text(analyze.as_csv(reports))
        os.replace(tmp, Path(out) / "summary.csv")
    return reports, failures


def _sweep_directory(out):
    """The sweep's directory, created and marked; an existing one must be empty or a
    sweep's (its :data:`SWEEP_MARKER`): sphswe writes its base scenario and summaries there,
    and replaces only what it wrote."""
    text = str(out)
    if not text.strip():
        raise InputError("-o '': give the name of a folder for the sweep")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"-o {text}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not (out / SWEEP_MARKER).is_file():
        raise InputError(f"-o {text}: the folder exists and is not a sphswe sweep (no "
                         f"{SWEEP_MARKER} in it), so its files are left alone; give a new or "
                         "empty folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / SWEEP_MARKER).is_file():
            (out / SWEEP_MARKER).write_text(json.dumps({"written_by": f"sphswe {__version__}"})
                                            + "\n")
    except OSError as exc:
        raise InputError(f"-o {text}: cannot write there ({exc.strerror})") from None
    return out


def sweep(path, out, *, workers=None, scheduler=None, threads_per_run=1, echo=print):
    """Run the sweep file ``path`` into ``out``; returns ``(reports, failures)``."""
    base_text, where, runs = load(path)
    check(base_text, where, runs)
    out = _sweep_directory(out)
    for name, _, _ in runs:  # the naming rule makes this so; checked all the same
        if (out / name).resolve().parent != out.resolve() or (out / name).is_symlink():
            raise InputError(f"sweep run {name!r} would not be a folder inside {out}")
    scenario_path = out / "base.yaml"
    if not scenario_path.exists() or scenario_path.read_text() != base_text:
        scenario_path.write_text(base_text)
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError("sphswe sweep needs dask.distributed: pip install 'sphswe[sweep]'") \
            from None
    cluster = None
    if scheduler is None:
        n = workers or max(1, (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                               else os.cpu_count() or 1) // max(threads_per_run, 1))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=50)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = [client.submit(run_one, scenario_path.resolve(), (out / name).resolve(),
                                 overrides, threads_per_run, key=f"sphswe-run-{name}",
                                 pure=False, retries=2)
                   for name, overrides, _ in runs]
        outcomes, counts = [], {"done": 0, "skipped": 0, "failed": 0}
        for fut in as_completed(futures):
            try:
                o = fut.result()
            except Exception as exc:  # the task itself failed (its worker died, retries spent)
                o = {"run": "?", "status": "failed (lost)", "message": str(exc), "seconds": 0}
            outcomes.append(o)
            counts["failed" if o["status"].startswith("failed") else o["status"]] += 1
            running = len(futures) - len(outcomes)
            echo(f"sphswe: sweep {len(outcomes)}/{len(futures)}: {counts['done']} done, "
                 f"{counts['skipped']} skipped, {counts['failed']} failed, {running} to go"
                 + (f" ({Path(o['run']).name}: {o['message']})"
                    if o["status"].startswith("failed") else ""))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    order = {str((out / name).resolve()): i for i, (name, _, _) in enumerate(runs)}
    outcomes.sort(key=lambda o: order.get(o["run"], math.inf))
    return summarize(out, outcomes)

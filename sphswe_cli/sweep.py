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
sweep with exit 2 and nothing written. Each run is one task, run in the worker's own
process (one thread unless ``--threads-per-run``), writing ``DIR/NAME`` exactly as ``sphswe
run`` would: a complete run is skipped, a stopped one resumed; a failed run does not stop
the others; a lost worker's task is retried, and resumes the run from its checkpoint. A
worker serves many runs, so a short run pays no interpreter start, import or compiled-code
load of its own (docs/sweeps.md has the overhead measured).

Where: a LocalCluster, a running scheduler, or batch jobs through dask-jobqueue
(``--cluster slurm|pbs|lsf|sge``), whose runs pause with a checkpoint a little before the
job's walltime and resume in the next job. The sweep ends with ``DIR/summary.json`` and
``DIR/summary.csv``: the analyze report of every run keyed by its name and a stable hash
of its grid values (a sweep run again or extended updates and appends, never duplicates),
and the failures with their messages.
"""

import hashlib
import itertools
import json
import math
import os
import re
import shlex
import time
import warnings
from pathlib import Path

import numba
from pydantic import Field, ValidationError, field_validator, model_validator

from . import analyze, rundir, runner
from ._version import __version__
from .destination import locked_by
from .errors import InputError, SphsweError, one_line
from .plan import make_plan
from .progress import NullProgress
from .scenario import yaml12
from .scenario.resolve import format_validation_error, parse_yaml, resolve
from .section import Section
from .target import settle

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
    name: str | None = Field(
        None, description="Run-name template with {key} fields; default every grid key and value."
    )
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
    out = "".join(
        c
        if _PLAIN.fullmatch(c)
        else "".join(f"%{b:02X}" for b in c.encode("utf-8", "surrogatepass"))
        for c in text
    )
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
        raise InputError(
            format_validation_error(exc, f"sweep file {path}", SweepFile).replace(
                "invalid scenario", "invalid"
            )
        ) from None
    if isinstance(sweep.base, str):
        base_path = path.parent / sweep.base
        if not base_path.is_file():
            raise InputError(f"sweep file {path}: base {sweep.base!r} does not exist ({base_path})")
        base_text, where = base_path.read_text(), str(base_path)
    else:
        base_text, where = yaml12.dump(sweep.base), f"{path} (base)"
    product = list(sweep.grid.product.items())
    zipped = list(sweep.grid.zip.items())
    combos = itertools.product(*[v for _, v in product]) if product else [()]
    runs = []
    for combo in combos:
        for row in zip(*[v for _, v in zipped]) if zipped else [()]:
            values = dict(zip([k for k, _ in product], combo))
            values.update(zip([k for k, _ in zipped], row))
            overrides = list(sweep.set) + [f"{k}={_value_text(v)}" for k, v in values.items()]
            if sweep.name is not None:
                missing = [f for f in TEMPLATE_FIELD.findall(sweep.name) if f not in values]
                if missing:
                    raise InputError(
                        f"sweep file {path}: name field {{{missing[0]}}} is not a grid key"
                    )
                name = TEMPLATE_FIELD.sub(
                    lambda m, v=values: _value_text(v[m.group(1)]), sweep.name
                )
            else:
                name = "_".join(f"{k.split('.')[-1]}={_value_text(v)}" for k, v in values.items())
            runs.append((folder_name(name), overrides, values))
    names = [n for n, _, _ in runs]
    taken = next((n for n in names if n in RESERVED), None)
    if taken is not None:
        raise InputError(
            f"sweep file {path}: a run would be named {taken!r}, which the sweep "
            "writes itself; change the name template"
        )
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise InputError(
            f"sweep file {path}: two runs are both named {dup!r}; put every "
            "grid key in the name template"
        )
    return base_text, where, runs


def check(base_text, where, runs):
    """Resolve every run's scenario (a few milliseconds each; the plans, which take longer,
    are made in the workers): the first bad one is an :class:`InputError` naming the run,
    before any cluster starts."""
    data = parse_yaml(base_text, where)
    for name, overrides, _ in runs:
        try:
            resolve(data, overrides, where)
        except InputError as exc:
            raise InputError(f"sweep run {name!r}: {exc}") from None


def plan_one(base_text, where, name, overrides):
    """Resolve and plan one run of the sweep (no state is built), in a worker: returns
    ``(scenario, params, plan, None, seconds)``, or ``(None, None, None, message,
    seconds)`` naming the run and what is wrong with it."""
    t0 = time.perf_counter()
    try:
        sc, params = resolve(parse_yaml(base_text, where), overrides, where)
        sc = settle(sc, params)  # (accuracy.target_error: the settings it chooses)
        return sc, params, make_plan(sc, params), None, time.perf_counter() - t0
    except InputError as exc:
        return None, None, None, f"sweep run {name!r}: {exc}", time.perf_counter() - t0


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
        raise InputError(
            f"-o {text}: the folder exists and is not a sphswe sweep (no "
            f"{SWEEP_MARKER} in it), so its files are left alone; give a new or "
            "empty folder"
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / SWEEP_MARKER).is_file():
            (out / SWEEP_MARKER).write_text(
                json.dumps({"written_by": f"sphswe {__version__}"}) + "\n"
            )
    except OSError as exc:
        raise InputError(f"-o {text}: cannot write there ({exc.strerror})") from None
    return out


#: the schedulers ``--cluster`` takes, and their dask-jobqueue cluster classes
CLUSTERS = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "lsf": "LSFCluster", "sge": "SGECluster"}
#: the worker resource that keeps one run at a time on a batch job's worker
RUN_RESOURCE = "sphswe_run"
#: how long before the job's walltime a run pauses: this fraction of the walltime, at
#: least MARGIN_MIN_S, at most half of it (time to write the checkpoint and close)
MARGIN_FRACTION, MARGIN_MIN_S = 0.05, 60.0
#: how often the sweep's progress line is printed (a failure is told at once)
PROGRESS_SECONDS = 5.0
#: how long the sweep waits to reach its dask scheduler
SCHEDULER_TIMEOUT_S = 30
#: how often the batch jobs are checked, and lost ones submitted again
SUPERVISE_SECONDS = 5.0
#: a paused run is submitted again; this many pauses in a row without a step stop it
STALLED_PAUSES = 2
#: how long a run's task waits for an earlier attempt that still holds the run (a worker
#: the scheduler gave up on, still finishing its block before it closes)
LOCK_WAIT_S = 600.0


def run_key(values):
    """A stable hash (16 hex digits) of a run's grid values: the same values give the same
    key in every sweep, whatever the order of the keys or the run's name."""
    text = json.dumps(
        {k: values[k] for k in sorted(values)}, sort_keys=True, separators=(",", ":"), default=str
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Collect(NullProgress):
    """A run's progress in a sweep: nothing shown, its warnings kept for the summary."""

    def __init__(self):
        self.warnings = []

    def warn(self, message):
        self.warnings.append(message)


def _time_left(walltime_s):
    """Minutes a run may take on this worker before its job's walltime (less the margin),
    counted from the worker process's start; None without a walltime."""
    if walltime_s is None:
        return None
    import psutil  # with dask.distributed, which runs this

    margin = min(max(MARGIN_FRACTION * walltime_s, MARGIN_MIN_S), 0.5 * walltime_s)
    elapsed = time.time() - psutil.Process().create_time()
    return max(walltime_s - margin - elapsed, 1.0) / 60.0


def _command_line(scenario_path, run_dir, overrides, resume):
    words = (
        ["sphswe", "run", "--resume", str(run_dir)]
        if resume
        else [
            "sphswe",
            "run",
            str(scenario_path),
            "-o",
            str(run_dir),
            "--overwrite",
            *[w for item in overrides for w in ("--set", item)],
        ]
    )
    return " ".join(shlex.quote(w) for w in words) + " (sphswe sweep)"


def run_one(planned, scenario_path, run_dir, overrides, threads, walltime_s=None):
    """One run of the sweep, in the worker's process: skip it if complete, resume it if
    stopped (from its last checkpoint), else start it afresh from ``planned`` (what
    :func:`plan_one` gave; ``scenario_path`` and ``overrides`` for the command line the
    files record), exactly as ``sphswe run`` would; then its analyze report.
    ``walltime_s``: the batch job's walltime, so that the run pauses (checkpointed) before
    the job ends.

    Returns ``{"run", "status" (done, skipped, paused or "failed (exit N)"), "message",
    "resumed", "steps", "warnings", "report", "run_seconds", "report_seconds",
    "seconds"}``; never raises for a run that fails."""
    t0 = time.perf_counter()
    run_dir = Path(run_dir)
    out = {
        "run": str(run_dir),
        "status": "done",
        "message": "",
        "resumed": False,
        "steps": None,
        "warnings": [],
        "report": None,
    }
    progress = _Collect()
    waited = _wait_for_lock(run_dir)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            if rundir.completed(run_dir):
                out.update(
                    status="done" if waited else "skipped",
                    message="completed by an earlier attempt" if waited else "complete already",
                )
            else:
                numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
                max_wall = _time_left(walltime_s)
                if runner.resumable(run_dir):
                    out["resumed"] = True
                    result = runner.resume(
                        run_dir,
                        progress=progress,
                        max_wall=max_wall,
                        command_line=_command_line(scenario_path, run_dir, overrides, True),
                    )
                else:  # nothing, or files without a checkpoint: start again
                    sc, params, plan = planned
                    prepared = runner.prepare(
                        sc, params, run_dir, overwrite=True, plan=runner.check_space(run_dir, plan)
                    )
                    progress.warnings += list(prepared.plan.warnings)
                    result = runner.start_prepared(
                        prepared,
                        progress=progress,
                        max_wall=max_wall,
                        command_line=_command_line(scenario_path, run_dir, overrides, False),
                    )
                out.update(
                    status="paused" if result.status == "paused" else "done", steps=result.steps
                )
    except SphsweError as exc:
        out.update(status=f"failed (exit {exc.exit_code})", message=one_line(exc))
    except Exception as exc:  # a bug: told in the summary, and the other runs go on
        out.update(status="failed (exit 1)", message=f"{type(exc).__name__}: {one_line(exc)}")
    out["run_seconds"] = time.perf_counter() - t0
    out["warnings"] = progress.warnings
    if out["status"] != "paused" and analyze.is_run(run_dir):
        try:
            out["report"] = analyze.summarize(run_dir)
        except InputError as exc:
            out.update(status="failed (exit 2)", message=one_line(exc))
    out["seconds"] = time.perf_counter() - t0
    out["report_seconds"] = out["seconds"] - out["run_seconds"]
    return out


def _wait_for_lock(run_dir):
    """Wait (up to :data:`LOCK_WAIT_S`) while another process holds the run: an earlier
    attempt on a worker the scheduler has given up on may still be ending its block.
    Returns whether it waited."""
    deadline, waited = time.monotonic() + LOCK_WAIT_S, False
    while locked_by(run_dir) is not None and time.monotonic() < deadline:
        waited = True
        time.sleep(0.5)
    return waited


def _read_summary(out):
    try:
        data = json.loads((Path(out) / "summary.json").read_text())
        return [r for r in data.get("runs", []) if isinstance(r, dict) and "sweep" in r]
    except (OSError, ValueError, AttributeError):
        return []


def summarize(out, outcomes):
    """Write ``summary.json`` and ``summary.csv`` in ``out``: the analyze report of every
    run that has files, keyed by its name and :func:`run_key` (``sweep`` in each report),
    and this sweep's failures with their messages.

    A summary already there is kept and updated: a run met again replaces its entry (and
    stays marked ``resumed`` if it ever was), a new one is appended, so a sweep run again
    or extended never lists a run twice. Returns ``(reports, failures)``."""
    entries = {r["sweep"]["key"]: r for r in _read_summary(out)}
    failures = []
    for o in outcomes:
        if o["status"].startswith("failed"):
            failures.append({k: o[k] for k in ("run", "name", "key", "status", "message")})
        if o.get("report") is None:
            continue
        old = entries.get(o["key"], {}).get("sweep", {})
        entries[o["key"]] = dict(
            o["report"],
            sweep={
                "name": o["name"],
                "key": o["key"],
                "values": o["values"],
                "resumed": bool(o["resumed"] or old.get("resumed")),
                "pauses": int(
                    o.get("pauses", 0) + (old.get("pauses", 0) if o["status"] == "skipped" else 0)
                ),
                "warnings": o["warnings"] or old.get("warnings", []),
                # its time in the workers: planning, the run (files and checks included), its
                # analyze report; a skipped run keeps those of the sweep that ran it
                "seconds": old.get("seconds", {})
                if o["status"] == "skipped"
                else {k: round(o.get(f"{k}_seconds", 0.0), 6) for k in ("plan", "run", "report")},
            },
        )
    reports = list(entries.values())
    tmp = Path(out) / ".summary.json.tmp"
    tmp.write_text(
        json.dumps(
            {"runs": reports, "varied": analyze.varied_keys(reports), "failures": failures},
            indent=2,
        )
        + "\n"
    )
    os.replace(tmp, Path(out) / "summary.json")
    if reports:
        tmp = Path(out) / ".summary.csv.tmp"
        tmp.write_text(analyze.as_csv(reports))
        os.replace(tmp, Path(out) / "summary.csv")
    return reports, failures


def walltime_seconds(text, kind):
    """A batch system's walltime text in seconds: ``[D-]HH:MM:SS`` everywhere; two fields
    are ``HH:MM`` for LSF and ``MM:SS`` elsewhere; one is minutes for SLURM and LSF,
    seconds for PBS and SGE. Raises :class:`InputError`."""
    s = str(text).strip()
    days = 0
    if "-" in s:
        d, _, s = s.partition("-")
        days = d
    try:
        parts = [float(p) for p in s.split(":")]
        days = float(days)
    except ValueError:
        raise InputError(f"--cluster {kind}: walltime {text!r} is not [D-]HH:MM:SS") from None
    if len(parts) == 3:
        h, m, sec = parts
    elif len(parts) == 2:
        (h, m), sec = (parts, 0.0) if kind == "lsf" else ((0.0, parts[0]), parts[1])
    elif len(parts) == 1:
        h, m, sec = (0.0, parts[0], 0.0) if kind in ("slurm", "lsf") else (0.0, 0.0, parts[0])
    else:
        raise InputError(f"--cluster {kind}: walltime {text!r} is not [D-]HH:MM:SS")
    total = ((days * 24 + h) * 60 + m) * 60 + sec
    if not total > 0:
        raise InputError(f"--cluster {kind}: walltime {text!r} must be positive")
    return total


def cluster_options(items):
    """``--cluster-option KEY=VALUE`` items as keyword arguments (each value read as YAML:
    ``cores=4`` an integer, ``job_extra_directives=[--qos=low]`` a list)."""
    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip().isidentifier():
            raise InputError(f"--cluster-option {item!r}: give KEY=VALUE, e.g. queue=short")
        try:
            out[key.strip()] = yaml12.load(value) if value.strip() else ""
        except Exception:
            out[key.strip()] = value
    return out


def job_cluster(kind, options, threads_per_run):
    """The dask-jobqueue cluster of ``kind`` (no job submitted yet) and its walltime in
    seconds. Its settings are dask's jobqueue configuration (``jobqueue.<kind>.*``) with
    ``options`` over them; each worker runs one run at a time (the
    :data:`RUN_RESOURCE`) and retires a little before the walltime, so that the next job
    takes its place."""
    if kind not in CLUSTERS:
        raise InputError(f"--cluster {kind!r}: choose among {', '.join(CLUSTERS)}")
    try:
        import dask
        import dask_jobqueue
    except ImportError:
        raise InputError("--cluster needs dask-jobqueue: pip install 'sphswe[cluster]'") from None
    kwargs = dict(options)
    walltime = kwargs.get("walltime", dask.config.get(f"jobqueue.{kind}.walltime", None))
    if walltime is None:
        raise InputError(
            f"--cluster {kind}: no walltime; set jobqueue.{kind}.walltime in "
            "dask's configuration or give --cluster-option walltime=HH:MM:SS"
        )
    wall_s = walltime_seconds(walltime, kind)
    margin = min(max(MARGIN_FRACTION * wall_s, MARGIN_MIN_S), 0.5 * wall_s)
    extra = list(
        kwargs.pop("worker_extra_args", None)
        or dask.config.get(f"jobqueue.{kind}.worker-extra-args", None)
        or []
    )
    if "--lifetime" not in extra:
        extra += ["--lifetime", f"{max(wall_s - margin / 2, 1.0):.0f}s"]
    extra += ["--resources", f"{RUN_RESOURCE}=1"]
    kwargs.setdefault(
        "processes",
        max(
            1,
            int(kwargs.get("cores", dask.config.get(f"jobqueue.{kind}.cores", None) or 1))
            // threads_per_run,
        ),
    )
    try:
        cluster = getattr(dask_jobqueue, CLUSTERS[kind])(worker_extra_args=extra, **kwargs)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"--cluster {kind}: dask-jobqueue's {CLUSTERS[kind]} refused the "
            f"settings: {one_line(exc)} (from --cluster-option or "
            f"jobqueue.{kind} in dask's configuration)"
        ) from None
    return cluster, wall_s


def _usable_cores():
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class _Tally:
    """The sweep's counts, rate and ETA, told on ``echo`` at most every
    :data:`PROGRESS_SECONDS` (and at once for a failure, and at the end)."""

    def __init__(self, total, echo):
        self.total, self.echo = total, echo
        self.counts = {"done": 0, "skipped": 0, "failed": 0}
        self.t0 = self.last = time.perf_counter()
        self.ran = 0

    def add(self, o, running, force=False):
        """Count the outcome ``o``; ``running()`` the runs going now (asked only to tell)."""
        status = "failed" if o["status"].startswith("failed") else o["status"]
        if status in self.counts:
            self.counts[status] += 1
        if status != "skipped":
            self.ran += 1
        now = time.perf_counter()
        if force or status == "failed" or now - self.last >= PROGRESS_SECONDS:
            self.tell(running(), o if status == "failed" else None)

    def tell(self, running, failed=None):
        self.last = now = time.perf_counter()
        c = self.counts
        ended = sum(c.values())
        left = self.total - ended
        rate = self.ran / (now - self.t0) if now > self.t0 else 0.0
        eta = f"ETA {left / rate:.0f} s" if rate > 0 and left else "ETA –"
        self.echo(
            f"sphswe: sweep {ended}/{self.total}: {c['done']} done, {c['skipped']} "
            f"skipped, {c['failed']} failed, {min(running, left)} running, "
            f"{left} to go; {rate:.3g} runs/s, {eta}"
            + (f" ({failed['name']}: {failed['message']})" if failed else "")
        )


def sweep(
    path,
    out,
    *,
    workers=None,
    scheduler=None,
    cluster=None,
    cluster_option=(),
    max_jobs=None,
    threads_per_run=1,
    echo=print,
):
    """Run the sweep file ``path`` into ``out``; returns ``(reports, failures)``.

    Where: a LocalCluster of ``workers`` processes (default: the usable cores over
    ``threads_per_run``), the dask scheduler at ``scheduler``, or batch jobs of ``cluster``
    (``slurm``, ``pbs``, ``lsf``, ``sge``; :func:`job_cluster`, ``cluster_option`` its
    ``KEY=VALUE`` settings), as many as there are runs to do, at most ``max_jobs``."""
    if cluster is not None and scheduler is not None:
        raise InputError("--cluster and --scheduler: give one of them")
    if cluster is None and (cluster_option or max_jobs is not None):
        raise InputError("--cluster-option and --max-jobs need --cluster")
    options = cluster_options(cluster_option)
    base_text, where, runs = load(path)
    check(base_text, where, runs)
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            "sphswe sweep needs dask.distributed: pip install 'sphswe[sweep]'"
        ) from None
    walltime_s, resources = None, None
    if cluster is not None:
        deployed, walltime_s = job_cluster(cluster, options, threads_per_run)
        resources = {RUN_RESOURCE: 1}
    elif scheduler is None:
        n = workers or max(1, _usable_cores() // max(threads_per_run, 1))
        deployed = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=50,
        )
    else:
        deployed = None
    try:
        client = Client(
            deployed if deployed is not None else scheduler, timeout=SCHEDULER_TIMEOUT_S
        )
    except (OSError, TimeoutError, ValueError) as exc:
        if deployed is not None:
            deployed.close()
        raise InputError(
            f"--scheduler {scheduler}: cannot reach a dask scheduler there "
            f"({type(exc).__name__}: {one_line(exc)})"
            if scheduler
            else f"cannot start the sweep's dask scheduler: {one_line(exc)}"
        ) from None
    except BaseException:
        if deployed is not None:
            deployed.close()
        raise
    try:
        return _run_sweep(
            client,
            deployed,
            as_completed,
            base_text,
            where,
            runs,
            out,
            cluster=cluster,
            max_jobs=max_jobs,
            walltime_s=walltime_s,
            resources=resources,
            threads_per_run=threads_per_run,
            echo=echo,
        )
    finally:
        client.close()
        if deployed is not None:
            deployed.close()


def _run_sweep(
    client,
    deployed,
    as_completed,
    base_text,
    where,
    runs,
    out,
    *,
    cluster,
    max_jobs,
    walltime_s,
    resources,
    threads_per_run,
    echo,
):
    jobs = None
    if cluster is not None:
        todo = sum(not rundir.completed(Path(out) / name) for name, _, _ in runs)
        jobs = max(1, min(todo, max_jobs or todo))
        deployed.scale(jobs=jobs)
    # every run planned before any starts (in the workers, once: each run takes its plan)
    try:
        plans = client.gather(
            client.map(
                plan_one,
                [base_text] * len(runs),
                [where] * len(runs),
                [name for name, _, _ in runs],
                [overrides for _, overrides, _ in runs],
                pure=False,
                retries=2,
                resources=resources,
            )
        )
    except Exception as exc:  # the workers lost, retries spent: nothing was written
        raise SphsweError(
            f"the sweep's workers failed while planning its runs ({type(exc).__name__}: "
            f"{one_line(exc)}); nothing was written"
        ) from None
    bad = next((plan[3] for plan in plans if plan[3] is not None), None)
    if bad is not None:
        raise InputError(bad)
    out = _sweep_directory(out)
    for name, _, _ in runs:  # the naming rule makes this so; checked all the same
        if (out / name).resolve().parent != out.resolve() or (out / name).is_symlink():
            raise InputError(f"sweep run {name!r} would not be a folder inside {out}")
    scenario_path = out / "base.yaml"
    if not scenario_path.exists() or scenario_path.read_text() != base_text:
        scenario_path.write_text(base_text)
    meta = {
        str((out / name).resolve()): (name, run_key(values), values, overrides, plan[:3])
        for (name, overrides, values), plan in zip(runs, plans)
    }
    plan_seconds = {run: plan[4] for run, plan in zip(meta, plans)}

    def submit(run, attempt):
        name, _, _, overrides, planned = meta[run]
        return client.submit(
            run_one,
            planned,
            scenario_path.resolve(),
            Path(run),
            overrides,
            threads_per_run,
            walltime_s,
            key=f"sphswe-run-{name}-{attempt}",
            pure=False,
            retries=2,
            resources=resources,
        )

    futures = {submit(run, 0): (run, 0) for run in meta}
    tally, outcomes = _Tally(len(meta), echo), []
    pauses, stalled, last_steps = {}, {}, {}
    pool = as_completed(futures)
    threads = lambda: max(1, sum(client.nthreads().values()))  # noqa: E731
    pending = len(futures)
    while pending:
        try:
            batch = (
                pool.next_batch(block=True)
                if cluster is None
                else _next_or_none(pool, SUPERVISE_SECONDS)
            )
        except StopIteration:
            break
        if cluster is not None:
            deployed.scale(jobs=jobs)  # a lost or retired job is submitted again
        for fut in batch:
            run, attempt = futures.pop(fut)
            pending -= 1
            try:
                o = fut.result()
            except Exception as exc:  # the task itself failed (its worker lost, retries
                o = {
                    "run": run,
                    "status": "failed (lost)",
                    "message": one_line(exc),
                    "resumed": False,
                    "warnings": [],
                    "report": None,
                }  # spent)
            name, key, values, _, _ = meta[run]
            o.update(name=name, key=key, values=values, plan_seconds=plan_seconds[run])
            if o["status"] == "paused":
                pauses[run] = pauses.get(run, 0) + 1
                progressed = (o["steps"] or 0) > last_steps.get(run, 0)
                last_steps[run] = o["steps"] or 0
                stalled[run] = 0 if progressed else stalled.get(run, 0) + 1
                if stalled[run] < STALLED_PAUSES:
                    nxt = submit(run, attempt + 1)
                    futures[nxt] = (run, attempt + 1)
                    pool.add(nxt)
                    pending += 1
                    continue
                o.update(
                    status="failed (paused)",
                    message="paused twice without a "
                    "step: the job's walltime leaves it no time to run",
                )
            o["pauses"] = pauses.get(run, 0)
            o["resumed"] = o["resumed"] or o["pauses"] > 0
            outcomes.append(o)
            tally.add(o, threads)
    tally.tell(0)
    order = {run: i for i, run in enumerate(meta)}
    outcomes.sort(key=lambda o: order.get(o["run"], math.inf))
    return summarize(out, outcomes)


def _next_or_none(pool, seconds):
    """The futures done within ``seconds`` (perhaps none), so that the caller can look after
    its batch jobs meanwhile; StopIteration when none is left."""
    if pool.is_empty() and not pool.count():
        raise StopIteration
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if pool.has_ready():
            return pool.next_batch(block=False)
        time.sleep(0.1)
    return []

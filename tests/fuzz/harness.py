"""Machinery shared by the fuzz tests: settings, the schema's key paths, a sandbox per
example, a guarded CLI call and the checks every example must pass.

The CLI runs in a worker process (spawned once a session and again after a crash; the
``CliRunner`` helper ``cli`` of the CLI tests inside it), so that an example that crashes
the interpreter (a segfault in compiled code), hangs or allocates without bound is a finding
hypothesis can shrink, not the end of the test session. The worker's address space is
capped (``RLIMIT_AS``) at what it uses after warming up plus ``SPHSWE_FUZZ_MEMORY_GIB``
(default 2; 0: no cap): a larger allocation fails with ``MemoryError``, reported with its
traceback.

Scale: ``SPHSWE_FUZZ_SCALE`` (default 1) multiplies every test's ``max_examples``; scale 1 is
derandomized (CI is reproducible), any other scale draws fresh examples (``make fuzz`` runs
scale 10).
"""

import multiprocessing
import os
import re
import shutil
import signal
import tempfile
import traceback
import typing
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path

from hypothesis import HealthCheck, settings
from pydantic import BaseModel

from sphswe_cli.presets import PRESETS
from sphswe_cli.scenario.schema import Scenario
from tests.helpers import SMALL, cli, tree

try:
    import resource
except ImportError:  # pragma: no cover - not on POSIX
    resource = None

SCALE = max(1, int(os.environ.get("SPHSWE_FUZZ_SCALE", "1")))
MEMORY_HEADROOM = int(float(os.environ.get("SPHSWE_FUZZ_MEMORY_GIB", "2")) * 2**30)

#: the file a forbidden expression or YAML tag would create if it ran (relative: in the
#: example's sandbox, which is the working directory)
SENTINEL = "SENTINEL"
TRACEBACK = "Traceback (most recent call last)"

_BASE = settings(
    derandomize=SCALE == 1,
    database=None,
    print_blob=True,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.function_scoped_fixture,
        HealthCheck.data_too_large,
    ],
)


def fuzz_settings(examples, deadline_s=20.0):
    """Settings of one fuzz test: ``examples`` times the scale, ``deadline_s`` per example."""
    return settings(_BASE, max_examples=examples * SCALE, deadline=timedelta(seconds=deadline_s))


# --------------------------------------------------------------------------------------
# the schema's keys, read from the models so that the fuzzers follow the schema


def _section(tp):
    """The section model of a field typed as a section or a list of sections, else None."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return tp
    if typing.get_origin(tp) is typing.Literal or len(args) != 1:
        return None
    return _section(args[0])


def _literals(tp, out):
    if typing.get_origin(tp) is typing.Literal:
        out.update(a for a in typing.get_args(tp) if isinstance(a, str))
    for a in typing.get_args(tp):
        _literals(a, out)


def _walk(model):
    """``(section fields, field choices)``: each section's field names, and each field
    name's literal choices (every section's fields, and the top level's)."""
    fields, choices = {}, {}

    def note(name, annotation):
        found = set()
        _literals(annotation, found)
        if found:
            choices.setdefault(name, set()).update(found)

    for name, f in model.model_fields.items():
        note(name, f.annotation)
        sub = _section(f.annotation)
        if sub:
            fields[name] = sorted(sub.model_fields)
            for n2, f2 in sub.model_fields.items():
                note(n2, f2.annotation)
    return fields, choices


#: section name -> its field names (scalar top-level keys are absent); field name -> the
#: strings it may be
SECTION_FIELDS, FIELD_CHOICES = _walk(Scenario)
TOP_KEYS = sorted(Scenario.model_fields)
PRESET_NAMES = sorted(PRESETS)
PRESET_PARAMS = sorted({k for m in PRESETS.values() for k in m.Params.model_fields})
ALL_FIELD_NAMES = sorted(
    set(TOP_KEYS) | {k for v in SECTION_FIELDS.values() for k in v} | set(PRESET_PARAMS)
)
#: every dotted key ``--set`` knows (lists such as ``loops`` are one value)
DOTTED_KEYS = sorted(
    [k for k in TOP_KEYS if k not in SECTION_FIELDS or k == "loops"]
    + [f"{s}.{k}" for s, ks in SECTION_FIELDS.items() if s != "loops" for k in ks]
    + [f"initial.params.{k}" for k in PRESET_PARAMS]
)
FIELD_CHOICES = {k: sorted(v) for k, v in FIELD_CHOICES.items()} | {
    "preset": PRESET_NAMES,
    "balance": ["geostrophic", "gradient_wind"],
}
LITERAL_CHOICES = sorted({c for v in FIELD_CHOICES.values() for c in v})


# --------------------------------------------------------------------------------------
# one example: a fresh working directory, a guarded call, the checks


@contextmanager
def sandbox():
    """A fresh, empty directory for one example (removed afterwards)."""
    path = Path(tempfile.mkdtemp(prefix="sphswe-fuzz-"))
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)


class Hang(BaseException):
    """An invocation ran past its watchdog (a BaseException: no ``except Exception`` in the
    library turns it into an ordinary error)."""


def _vm_size():
    try:
        text = Path("/proc/self/status").read_text()
    except OSError:
        return None
    m = re.search(r"VmSize:\s+(\d+) kB", text)
    return int(m.group(1)) * 1024 if m else None


def _cap_address_space(headroom):
    """Cap this process's address space at its present size plus ``headroom`` bytes."""
    now = _vm_size()
    if resource is None or not headroom or now is None:
        return
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    soft = now + headroom if hard == resource.RLIM_INFINITY else min(now + headroom, hard)
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextmanager
def _watchdog(seconds):
    """Raise :class:`Hang` in the main thread after ``seconds`` of wall time."""

    def fire(signum, frame):
        raise Hang(f"the invocation ran past the {seconds:g} s watchdog")

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


#: what the worker runs before it takes requests: every import, and the numba kernels of
#: runs with and without loops loaded, so that the deadlines measure the input paths
WARM_UP = (
    SMALL + "loops:\n  - kind: tracer\n  - kind: particles\n    shape: rectangle\n"
    "    size: [0.4, 0.3]\n"
)


def _serve(conn, headroom):
    """The worker: warm up, cap the address space, then run ``(args, cwd, watchdog_s)``
    requests with ``cli`` and send back what each did."""
    with sandbox() as d:
        (d / "warm.yaml").write_text(WARM_UP)
        os.chdir(d)
        for args in (("run", "warm.yaml", "-o", "RUN", "-q"), ("validate", "warm.yaml")):
            res = cli(*args)
            if res.exit_code != 0:
                conn.send(f"warm-up {args} failed: {res.stderr} {res.exception!r}")
                return
        os.chdir("/")
    _cap_address_space(headroom)
    conn.send("ready")
    while True:
        try:
            args, cwd, watchdog_s = conn.recv()
        except EOFError:
            return
        os.chdir(cwd)
        try:
            with _watchdog(watchdog_s):
                res = cli(*args)
            out = Outcome.of(res)
        except BaseException as exc:  # Hang, or MemoryError outside the CLI's call
            out = Outcome.of_error(exc)
        finally:
            os.chdir("/")
        try:
            conn.send(out)
        except MemoryError as exc:
            del out
            conn.send(Outcome.of_error(exc))


def _origin(exc):
    """``file:line`` of the frame that raised ``exc`` (tells findings apart)."""
    frames = traceback.extract_tb(exc.__traceback__)
    return f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else "?"


#: the most characters of each stream the worker sends back (their lengths come in full)
KEEP = 1_000_000


@dataclass
class Outcome:
    """What one invocation did. ``stdout``, ``stderr``, ``output`` (both, interleaved) are
    cut at :data:`KEEP` characters, ``output_size`` is the full length; ``error``: the
    uncaught exception's type (None when it exited normally), ``crash``: the signal that
    killed the worker, ``hang``: it was killed after its time ran out."""

    exit_code: int | None
    stdout: str = ""
    stderr: str = ""
    output: str = ""
    output_size: int = 0
    error: str | None = None
    traceback: str = ""
    origin: str = ""
    crash: int | None = None
    hang: bool = False

    @classmethod
    def of(cls, res):
        out = cls(
            res.exit_code, res.stdout[:KEEP], res.stderr[:KEEP], res.output[:KEEP], len(res.output)
        )
        exc = res.exception
        if exc is not None and not isinstance(exc, SystemExit):
            out.error, out.origin = type(exc).__name__, _origin(exc)
            out.traceback = "".join(traceback.format_exception(*res.exc_info))[-20_000:]
        return out

    @classmethod
    def of_error(cls, exc):
        try:
            tb = "".join(traceback.format_exception(exc))[-20_000:]
        except MemoryError:
            tb = f"{type(exc).__name__} (no memory left to format its traceback)"
        return cls(None, error=type(exc).__name__, traceback=tb, origin=_origin(exc))


class Worker:
    """The process that runs the CLI: started by the ``worker`` fixture, and again after it
    crashed or hung."""

    START_TIMEOUT = 600.0

    def __init__(self):
        self._proc = self._conn = None

    def start(self):
        """Spawn the worker and wait until it has warmed up."""
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, MEMORY_HEADROOM), daemon=True)
        self._proc.start()
        child.close()
        if not self._conn.poll(self.START_TIMEOUT):
            self.close()
            raise RuntimeError("the fuzz worker did not start")
        try:
            msg = self._conn.recv()
        except EOFError:
            self._proc.join()
            msg = f"the fuzz worker died while warming up (exit code {self._proc.exitcode})"
        if msg != "ready":
            self.close()
            raise RuntimeError(msg)

    def close(self):
        if self._proc is not None:
            self._proc.kill()
            self._proc.join()
        self._proc = self._conn = None

    def invoke(self, cwd, *args, watchdog_s=60.0):
        """``sphswe ARGS`` with working directory ``cwd``: an :class:`Outcome`. Past
        ``watchdog_s`` the worker raises :class:`Hang` (with its traceback); 30 s later
        still it is killed."""
        if self._proc is None or not self._proc.is_alive():
            self.start()
        args = [str(a) for a in args]
        self._conn.send((args, str(cwd), watchdog_s))
        if not self._conn.poll(watchdog_s + 30.0):
            self.close()
            return Outcome(None, hang=True)
        try:
            return self._conn.recv()
        except EOFError:
            self._proc.join()
            code = self._proc.exitcode
            self._proc = self._conn = None
            return Outcome(None, crash=-code if code and code < 0 else code)


def output_limit(input_size):
    """The most output an input of ``input_size`` characters may produce: a generous
    multiple (echoing the input a few times is fine, an alias bomb expanded is not)."""
    return 100_000 + 50 * input_size


def _tail(text, n=8):
    return "\n".join(text.rstrip().splitlines()[-n:])


_FINDINGS = {}


def _finding(kind, where):
    """An AssertionError subclass per kind of failure and place: hypothesis tells distinct
    failures apart by their exception type and reports each one, shrunk."""
    name = re.sub(r"\W", "_", f"{kind}_at_{where}")
    if name not in _FINDINGS:
        _FINDINGS[name] = type(name, (AssertionError,), {})
    return _FINDINGS[name]


def check_result(res, args, codes, input_size):
    """What every example must show: the worker neither crashed nor hung, a known exit
    code, no uncaught exception and no traceback, bounded output, and for exit 2 one
    ``sphswe: error:`` line on stderr (after any warnings and plan lines) and nothing on
    stdout."""
    shown = " ".join(repr(str(a))[:300] for a in args)
    if res.crash is not None:
        raise _finding("crash", res.crash)(f"sphswe {shown}: the process died (signal {res.crash})")
    if res.hang:
        raise _finding("hang", "")(f"sphswe {shown}: no answer, killed")
    if res.error is not None:
        raise _finding(res.error, res.origin)(
            f"sphswe {shown}: uncaught {res.error} (exit {res.exit_code}):\n"
            f"{_tail(res.traceback, 12)}"
        )
    assert res.exit_code in codes, (
        f"sphswe {shown}: exit {res.exit_code}, expected one of {sorted(codes)}; stderr:\n"
        f"{_tail(res.stderr)}"
    )
    assert TRACEBACK not in res.output, f"sphswe {shown}: a traceback:\n{_tail(res.output)}"
    if res.output_size > output_limit(input_size):
        raise _finding("output_size", "")(
            f"sphswe {shown}: {res.output_size:,} characters of output for {input_size:,} of "
            f"input; stderr starts {res.stderr[:300]!r}"
        )
    if res.exit_code == 2:
        lines = [
            ln
            for ln in res.stderr.rstrip("\n").split("\n")
            if not ln.startswith(("sphswe: warning: ", "# "))
        ]
        if not (len(lines) == 1 and lines[0].startswith("sphswe: error: ")):
            raise _finding("message", "")(
                f"sphswe {shown}: exit 2 without a one-line error message; stderr:\n"
                f"{res.stderr[:2000]}"
            )
        assert res.stdout == "", f"sphswe {shown}: exit 2 but stdout {res.stdout[:300]!r}"


def check_files(where, before, allowed=()):
    """Nothing but the names in ``allowed`` appeared or changed in ``where`` (compared with
    the :func:`tree` snapshot ``before``), and the sentinel was never created."""
    assert not (where / SENTINEL).exists(), "an input ran code: the sentinel file exists"
    after = tree(where)
    changed = set(after) ^ set(before)
    stray = sorted({name for name, _, _ in changed if Path(name).parts[0] not in allowed})
    assert not stray, f"files written outside the named output: {stray[:20]}"

"""What every command shares: library exceptions become exit codes and one-paragraph
messages here alone (0 success, 2 invalid input or usage, 3 stopped as numerically
unstable, 130 interrupted, 1 anything else), the thread count, and the plan's warnings.
"""

import functools
import os
import shlex
import sys
import warnings

import click
import numba

from ..errors import InputError, RunStopped, SphsweError, one_line
from ..io import netcdf

EXIT_INTERRUPTED = 130


def command(f):
    """The one place where library exceptions become exit codes and one-paragraph messages
    (no traceback): :class:`~sphswe_cli.errors.SphsweError` carries its exit code; a Ctrl-C
    outside a run's own handling exits 130 having written nothing."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        try:
            with warnings.catch_warnings():
                # numpy's overflow and invalid-value warnings: the numbers they are about
                # are checked (refused up front, or caught as non-finite by the run)
                warnings.simplefilter("ignore", RuntimeWarning)
                return f(*args, **kwargs)
        except RunStopped as exc:
            click.echo(f"sphswe: error: {one_line(exc)}", err=True)
            if exc.hint:
                click.echo(f"sphswe: {exc.hint}", err=True)
            sys.exit(exc.exit_code)
        except SphsweError as exc:
            click.echo(f"sphswe: error: {one_line(exc)}", err=True)
            _exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("sphswe: interrupted before the run started; nothing written", err=True)
            sys.exit(EXIT_INTERRUPTED)

    return wrapper


def _exit(code):
    """``sys.exit``, unless a failed write left a netCDF file that netCDF-C cannot close:
    then leave without the interpreter's clean-up, which would crash trying."""

    if netcdf.unclosable():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def default_threads():
    """The run's thread count when ``--threads`` is not given: ``NUMBA_NUM_THREADS``, else
    ``OMP_NUM_THREADS``, else the cores this process may use (``os.sched_getaffinity``: a
    ``taskset`` or a batch system's CPU set counts, not the machine's cores)."""
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS"):
        try:
            n = int(os.environ.get(var, ""))
        except ValueError:
            continue
        if n >= 1:
            return n
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def set_threads(threads):
    """Set the run's threads; returns whether the count was left to sphswe (neither
    ``--threads`` nor an environment variable chose it), so that the run may adapt it."""

    limit = numba.config.NUMBA_NUM_THREADS
    if threads is None:
        n = min(default_threads(), limit)
        numba.set_num_threads(n)
        chosen = any(
            os.environ.get(v, "").strip() for v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")
        )
        return n > 1 and not chosen
    if not 1 <= threads <= limit:
        raise InputError(
            f"--threads {threads}: must be between 1 and {limit} (the CPUs numba can use here)"
        )
    numba.set_num_threads(threads)
    return False


def warn(plan, strict, extra=()):
    """The plan's warnings (and ``extra`` ones, the built state's) on stderr (always:
    --quiet silences progress only); with ``strict`` they refuse the run."""
    warnings = tuple(plan.warnings) + tuple(extra)
    for w in warnings:
        click.echo(f"sphswe: warning: {w}", err=True)
    if strict and warnings:
        raise InputError(
            f"--strict: the scenario draws {len(warnings)} warning(s) (above); nothing was written"
        )


def command_line():
    return " ".join(shlex.quote(a) for a in sys.argv)


SET_HELP = (
    "Override a scenario value, e.g. --set kernel.support=3 (repeatable; for the "
    "same key the last wins)."
)


#: ``--target-error`` of run and validate: ``accuracy.target_error``
target_error_option = click.option(
    "--target-error",
    "target_error",
    type=click.FloatRange(min=0, max=1, min_open=True, max_open=True),
    default=None,
    help="Choose the cheapest settings predicted to reach this relative depth error "
    "(accuracy.target_error; the keys --set gives, and those the file sets to other than "
    "their defaults, stay fixed).",
)


def with_target(overrides, target_error):
    """The overrides with ``--target-error`` as ``accuracy.target_error``."""
    if target_error is None:
        return tuple(overrides)
    return (*overrides, f"accuracy.target_error={target_error!r}")


def announce_choice(scenario):
    """Say on stderr what ``accuracy.target_error`` chose, and the runner-up."""
    choice = scenario.accuracy.choice
    if not choice or scenario.accuracy.target_error is None:
        return

    def what(c):
        settings = ", ".join(f"{k}={v}" for k, v in c["settings"].items() if v is not None)
        return (
            f"{settings} (predicted error {c['predicted_error']:.2g}, about "
            f"{c['predicted_seconds']:.3g} s of force evaluations)"
        )

    lines = [f"accuracy.target_error={choice['target_error']:g}: chose {what(choice['chosen'])}"]
    if choice.get("runner_up"):
        lines.append(f"runner-up: {what(choice['runner_up'])}")
    r = choice.get("remesh")
    if r:
        lines.append(
            f"remeshed every {r['every_time']:.3g} (the flow's mixing index is "
            f"{r['mixing_run']:.2g} over the run, {r['mixing_between']:.2g} between remeshes; "
            f"its lattice's strain {r['strain_run']:.2g} and {r['strain_between']:.2g}; "
            "trajectories.nc is off, as a remesh requires)"
        )
    lines += [f"caveat: {c}" for c in choice.get("caveats") or ()]
    for line in lines:
        click.echo(f"sphswe: {line}", err=True)

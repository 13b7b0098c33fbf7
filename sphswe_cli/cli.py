"""Command-line entry point (``sphswe``): a thin layer over the library.

Library exceptions map to exit codes here alone:
0 success, 2 invalid input or usage, 3 stopped as numerically unstable, 130 interrupted,
1 anything else.
"""

import functools
import json
import math
import os
import shlex
import sys
import warnings
from pathlib import Path

import click
import numba

from sphswe_cli import __version__, rundir, runner
from sphswe_cli import analyze as an
from sphswe_cli import sweep as sw
from sphswe_cli.build import build
from sphswe_cli.errors import InputError, RunStopped, SphsweError
from sphswe_cli.io import netcdf
from sphswe_cli.plan import make_plan
from sphswe_cli.presets import PRESETS
from sphswe_cli.progress import Progress, QuietProgress
from sphswe_cli.scenario.reference import commented_yaml, render
from sphswe_cli.scenario.resolve import load, resolve, to_yaml

EXIT_INTERRUPTED = 130


def _command(f):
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
            click.echo(f"sphswe: error: {_one_line(exc)}", err=True)
            if exc.hint:
                click.echo(f"sphswe: {exc.hint}", err=True)
            sys.exit(exc.exit_code)
        except SphsweError as exc:
            click.echo(f"sphswe: error: {_one_line(exc)}", err=True)
            _exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("sphswe: interrupted before the run started; nothing written", err=True)
            sys.exit(EXIT_INTERRUPTED)

    return wrapper


def _one_line(exc):
    """The message as one line: line breaks the user typed (in a key, a value) escaped."""
    return str(exc).replace("\r", "\\r").replace("\n", "\\n")


def _exit(code):
    """``sys.exit``, unless a failed write left a netCDF file that netCDF-C cannot close:
    then leave without the interpreter's clean-up, which would crash trying."""

    if netcdf.unclosable():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _load(source, overrides):
    return load(source, overrides)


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


def _set_threads(threads):
    """Set the run's threads; returns whether the count was left to sphswe (neither
    ``--threads`` nor an environment variable chose it), so that the run may adapt it."""

    limit = numba.config.NUMBA_NUM_THREADS
    if threads is None:
        n = min(default_threads(), limit)
        numba.set_num_threads(n)
        chosen = any(os.environ.get(v, "").strip() for v in ("NUMBA_NUM_THREADS",
                                                             "OMP_NUM_THREADS"))
        return n > 1 and not chosen
    if not 1 <= threads <= limit:
        raise InputError(f"--threads {threads}: must be between 1 and {limit} (the CPUs "
                         "numba can use here)")
    numba.set_num_threads(threads)
    return False


def _warn(plan, strict, extra=()):
    """The plan's warnings (and ``extra`` ones, the built state's) on stderr (always:
    --quiet silences progress only); with ``strict`` they refuse the run."""
    warnings = tuple(plan.warnings) + tuple(extra)
    for w in warnings:
        click.echo(f"sphswe: warning: {w}", err=True)
    if strict and warnings:
        raise InputError(f"--strict: the scenario draws {len(warnings)} warning(s) (above); "
                         "nothing was written")


def _command_line():
    return " ".join(shlex.quote(a) for a in sys.argv)


SET_HELP = ("Override a scenario value, e.g. --set kernel.support=3 (repeatable; for the "
            "same key the last wins).")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sphswe")
def main() -> None:
    """SPH for the rotating shallow water equations, with its conservation laws measured.

    Exit codes: 0 success (or paused by --max-wall), 2 invalid input or usage, 3 run
    stopped as numerically unstable, 130 interrupted (SIGINT), 143 terminated (SIGTERM),
    1 anything else.
    """


@main.command()
@click.argument("scenario", required=False, type=click.Path(dir_okay=True))
@click.option("-o", "--output", "run_dir", type=click.Path(),
              help="Run directory to create (RUN/; written as RUN.partial/ until the end).")
@click.option("--resume", "resume_dir", type=click.Path(), default=None,
              help="Continue RUN (or RUN.partial) from its last checkpoint; with --set "
              "time.t_end=... extend a finished run.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--overwrite", is_flag=True, help="Replace an existing run directory.")
@click.option("--skip-existing", is_flag=True, help="Do nothing (exit 0) when RUN exists "
              "and is complete, resume it when it stopped before its end: for shell sweeps "
              "that are run again.")
@click.option("--max-wall", "max_wall", type=click.FloatRange(min=0, min_open=True,
                                                                max=1e12),
              default=None, metavar="MINUTES",
              help="Pause (checkpoint, exit 0, run_status paused) after this much wall time.")
@click.option("--quiet", "-q", is_flag=True, help="No progress output (warnings still).")
@click.option("--strict", is_flag=True, help="Refuse (exit 2) a scenario that draws warnings.")
@click.option("--force", is_flag=True, help="Run a time step the stability estimate says is "
              "unstable (to watch it fail: exit 3), with a warning instead of the refusal.")
@click.option("--threads", type=int, default=None, help="Numba threads (default: "
              "NUMBA_NUM_THREADS, else OMP_NUM_THREADS, else the cores this process may use).")
@_command
def run(scenario, run_dir, resume_dir, overrides, overwrite, skip_existing, max_wall, quiet,
        strict, force, threads):
    """Run SCENARIO (a YAML file, or a run directory to repeat) into RUN, or continue a
    run with --resume RUN."""

    progress = QuietProgress() if quiet else Progress()
    if max_wall is not None and not math.isfinite(max_wall):
        raise InputError(f"--max-wall {max_wall}: give a finite, positive number of minutes")
    if resume_dir is not None:
        if scenario is not None or run_dir is not None or overwrite:
            raise InputError("--resume RUN continues RUN in place: give no SCENARIO, -o or "
                             "--overwrite with it")
        adaptive = _set_threads(threads)
        result = runner.resume(resume_dir, overrides, command_line=_command_line(),
                               progress=progress, max_wall=max_wall, adaptive_threads=adaptive)
    else:
        if scenario is None or run_dir is None:
            raise InputError("give a SCENARIO and -o RUN (or --resume RUN); see sphswe run "
                             "--help")

        rundir.check_path(run_dir, protect=(scenario,))
        sc, params, _ = _load(scenario, overrides)
        if skip_existing and rundir.completed(run_dir):
            click.echo(f"sphswe: {run_dir} exists and is complete; skipped", err=True)
            click.echo(str(run_dir))
            return
        if skip_existing and runner.resumable(run_dir):
            click.echo(f"sphswe: {run_dir} exists and stopped before its end; resuming it",
                       err=True)
            adaptive = _set_threads(threads)
            result = runner.resume(run_dir, command_line=_command_line(), progress=progress,
                                   max_wall=max_wall, adaptive_threads=adaptive)
        else:
            adaptive = _set_threads(threads)
            prepared = runner.prepare(sc, params, run_dir, overwrite=overwrite,
                                      protect=(scenario,), force=force)
            _warn(prepared.plan, strict)
            result = runner.start_prepared(prepared, command_line=_command_line(),
                                           progress=progress, max_wall=max_wall,
                                           adaptive_threads=adaptive)
    b = result.breakdown
    if result.status == "paused":
        click.echo(f"sphswe: {result.message}; resume with: sphswe run --resume "
                   f"{result.run_dir}", err=True)
    elif not quiet and b["core_s"] > 0:
        click.echo(f"sphswe: {result.steps} steps of {result.particles} particles in "
                   f"{b['total_s']:.2f} s ({result.particles * result.steps / b['core_s']:.3g} "
                   f"particle-steps/s in the core)", err=True)
    click.echo(str(result.run_dir))


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=True))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--build", "build_state", is_flag=True,
              help="Also build the initial state (the interpolate-mass solve, positive "
              "masses, loops) to check it.")
@click.option("--json", "as_json", is_flag=True,
              help="Print {\"scenario\": ..., \"plan\": ...} as JSON instead.")
@click.option("--strict", is_flag=True, help="Exit 2 when the scenario draws warnings.")
@_command
def validate(scenario, overrides, build_state, as_json, strict):
    """Check SCENARIO (a file or a run directory); print it fully resolved, and its plan.

    The resolved YAML goes to stdout; the run plan (every derived number: particles,
    kernel, dt, steps, cadences, grid, stability and accuracy estimates, warnings) to
    stderr. With --json both go to stdout as one JSON document.
    """

    sc, params, _ = _load(scenario, overrides)
    plan = make_plan(sc, params)
    built = ()
    if build_state:
        built = build(plan, sc, params).warnings
    if as_json:
        if strict:
            _warn(plan, strict, built)
        doc = {"scenario": sc.model_dump(mode="json"), "plan": plan.to_dict()}
        if build_state:
            doc["state_warnings"] = list(built)
        click.echo(json.dumps(doc, indent=2))
        return
    click.echo(to_yaml(sc), nl=False)
    click.echo("# plan" + (" (initial state built and checked)" if build_state else ""),
               err=True)
    for line in plan.lines():
        if not line.startswith("warning: "):
            click.echo(f"#   {line}", err=True)
    _warn(plan, strict, built)


@main.command()
def presets():
    """List the named initial states."""

    width = max(len(n) for n in PRESETS)
    for name, mod in PRESETS.items():
        click.echo(f"{name:<{width}}  {mod.SUMMARY}")


@main.command()
@click.argument("preset")
@click.option("-o", "--output", "path", type=click.Path(), default=None,
              help="File to write (default: stdout).")
@click.option("--overwrite", is_flag=True, help="Replace an existing file.")
@_command
def init(preset, path, overwrite):
    """Write a complete, commented scenario for PRESET."""


    sc, params = resolve({"initial": {"preset": preset}}, where="preset")
    text = commented_yaml(
        sc, header=f"sphswe scenario: preset {preset} — {PRESETS[preset].SUMMARY}\n"
        f"Run it with: sphswe run <this file> -o RUN", params_model=PRESETS[preset].Params)
    if path is None:
        click.echo(text, nl=False)
        return
    p = Path(path)
    if p.exists() and not overwrite:
        raise InputError(f"{path} exists; pass --overwrite to replace it")
    try:
        p.write_text(text)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None
    click.echo(path, err=True)


@main.command()
@click.argument("runs", nargs=-1, required=True, type=click.Path())
@click.option("--format", "fmt", type=click.Choice(["table", "json", "csv", "markdown"]),
              default="table", show_default=True,
              help="Output format (json keys: docs/analyze.md).")
@click.option("--columns", "wanted", default=None, metavar="COLS",
              help="Comma-separated columns of the table, csv or markdown (names or globs: "
              "'E_*,loop*_health'), or 'all'; the run is always first. Without it the "
              "table holds what fits in 100 characters (one run: a vertical report).")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False), default=None,
              help="Write figures of each run into this directory (PNG, 150 dpi).")
@click.option("--plot-format", "plot_formats", default="png", show_default=True,
              metavar="FORMATS", help="Comma-separated figure formats: png, pdf, svg.")
@click.option("--no-loops", "no_loops", is_flag=True,
              help="With --plot: draw the field figures without the loops.")
@click.option("--movie", "movie_field", default=None, metavar="FIELD",
              help="With --plot: also an animation of FIELD over the output frames "
              "(particles, depth, vorticity, hq, u, v), at least 5 s long: MP4 with "
              "ffmpeg, else GIF.")
@click.option("--reference", "reference", default=None, metavar="REF",
              help="Report solution errors against REF: another run, a netCDF file with "
              "depth (u, v) on a periodic grid and a time axis, or 'analytic'; REF is "
              "interpolated in time between its records, and a reference run's own quality "
              "is reported (and warned of where worse than the run's).")
@click.option("--strict", is_flag=True, help="Refuse (exit 2) an argument that is not a run "
              "or a folder of runs, instead of skipping it with a note.")
@_command
def analyze(runs, fmt, wanted, plot_dir, plot_formats, no_loops, movie_field, reference,
            strict):
    """Report what RUNS conserved: energies, momenta, mass, enstrophies, circulation,
    quality and cost; one row per run, with the scenario values that differ as columns.

    RUNS are run directories, folders of runs, or glob patterns. Reads only the files of
    the runs (finished, stopped or still RUN.partial/).
    """

    runs, notes = an.expand_runs(runs, strict=strict)
    for note in notes:
        click.echo(f"sphswe: note: {note}", err=True)
    reports = [an.summarize(r, reference=reference) for r in runs]
    written = []
    if plot_dir is not None:
        formats = [f.strip().lower() for f in plot_formats.split(",") if f.strip()]
        bad = [f for f in formats if f not in an.FIGURE_FORMATS]
        if bad or not formats:
            raise InputError(f"--plot-format {plot_formats!r}: choose among "
                             f"{', '.join(an.FIGURE_FORMATS)}")
        stems = an.figure_stems(runs)
        try:
            for r, report in zip(runs, reports):
                written += an.plot(r, plot_dir, stem=stems[str(r)], formats=formats,
                                   report=report, reference=reference, loops=not no_loops)
                if movie_field is not None:
                    target, note = an.movie(r, plot_dir, movie_field, stem=stems[str(r)])
                    written.append(target)
                    click.echo(f"sphswe: note: {target.name}: {note}", err=True)
        except OSError as exc:
            raise InputError(f"--plot {plot_dir}: cannot write the figures there "
                             f"({exc.strerror or exc})") from None
    elif movie_field is not None or plot_formats != "png" or no_loops:
        raise InputError("--movie, --plot-format and --no-loops need --plot DIR")
    if wanted is not None and fmt == "json":
        raise InputError("--columns applies to the table, csv and markdown formats, not json")
    wanted = [c.strip() for c in wanted.split(",") if c.strip()] if wanted else None
    text = {"table": an.as_table, "json": an.as_json, "csv": an.as_csv,
            "markdown": an.as_markdown}[fmt](reports, wanted)
    click.echo(text, nl=False)
    for line in an.health_warnings(reports) + an.reference_warnings(reports):
        click.echo(f"sphswe: warning: {line}", err=True)
    for w in written:
        click.echo(f"sphswe: wrote {w}", err=True)


@main.command()
@click.argument("sweep_file", type=click.Path(dir_okay=False))
@click.option("-o", "out", required=True, type=click.Path(file_okay=False),
              help="Directory of the sweep: one run directory per grid point, summaries.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Worker processes of the local cluster (default: usable cores / "
              "threads per run).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Use this running dask.distributed scheduler instead of a local cluster.")
@click.option("--threads-per-run", "threads", type=click.IntRange(min=1), default=1,
              show_default=True, help="Numba threads of each run.")
@_command
def sweep(sweep_file, out, workers, scheduler, threads):
    """Run every point of the parameter grid in SWEEP_FILE into -o DIR on dask.distributed;
    write DIR/summary.json and DIR/summary.csv. Complete runs are skipped, stopped ones
    resumed, so running it again finishes what is left."""

    reports, failures = sw.sweep(sweep_file, out, workers=workers, scheduler=scheduler,
                                 threads_per_run=threads,
                                 echo=lambda m: click.echo(m, err=True))
    click.echo(str(Path(out) / "summary.csv"))
    if failures:
        raise SphsweError(f"{len(failures)} of the sweep's runs failed: " + "; ".join(
            f"{Path(f['run']).name}: {f['message'] or f['status']}" for f in failures) +
            f" (the others are in {out}/summary.csv)")


@main.command()
def reference():
    """Print the scenario reference (Markdown) generated from the schema."""

    click.echo(render())


if __name__ == "__main__":  # pragma: no cover
    main()

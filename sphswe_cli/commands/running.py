"""``sphswe run``: a scenario into a run directory, or a run continued."""

import math

import click

from .. import rundir, runner
from ..errors import InputError
from ..progress import Progress, QuietProgress
from ..scenario.resolve import load
from ..target import settle
from .common import (
    SET_HELP,
    announce_choice,
    command,
    command_line,
    set_threads,
    target_error_option,
    warn,
    with_target,
)


@click.command()
@click.argument("scenario", required=False, type=click.Path(dir_okay=True))
@click.option(
    "-o",
    "--output",
    "run_dir",
    type=click.Path(),
    help="Run directory to create (RUN/; written as RUN.partial/ until the end).",
)
@click.option(
    "--resume",
    "resume_dir",
    type=click.Path(),
    default=None,
    help="Continue RUN (or RUN.partial) from its last checkpoint; with --set "
    "time.t_end=... extend a finished run.",
)
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--overwrite", is_flag=True, help="Replace an existing run directory.")
@click.option(
    "--skip-existing",
    is_flag=True,
    help="Do nothing (exit 0) when RUN exists "
    "and is complete, resume it when it stopped before its end: for shell sweeps "
    "that are run again.",
)
@click.option(
    "--max-wall",
    "max_wall",
    type=click.FloatRange(min=0, min_open=True, max=1e12),
    default=None,
    metavar="MINUTES",
    help="Pause (checkpoint, exit 0, run_status paused) after this much wall time.",
)
@click.option("--quiet", "-q", is_flag=True, help="No progress output (warnings still).")
@click.option("--strict", is_flag=True, help="Refuse (exit 2) a scenario that draws warnings.")
@click.option(
    "--force",
    is_flag=True,
    help="Run a time step the stability estimate says is "
    "unstable (to watch it fail: exit 3), with a warning instead of the refusal.",
)
@click.option(
    "--threads",
    type=int,
    default=None,
    help="Numba threads (default: "
    "NUMBA_NUM_THREADS, else OMP_NUM_THREADS, else the cores this process may use).",
)
@target_error_option
@command
def run(
    scenario,
    run_dir,
    resume_dir,
    overrides,
    overwrite,
    skip_existing,
    max_wall,
    quiet,
    strict,
    force,
    threads,
    target_error,
):
    """Run SCENARIO (a YAML file, or a run directory to repeat) into RUN, or continue a
    run with --resume RUN."""

    progress = QuietProgress() if quiet else Progress()
    if max_wall is not None and not math.isfinite(max_wall):
        raise InputError(f"--max-wall {max_wall}: give a finite, positive number of minutes")
    if resume_dir is not None:
        if scenario is not None or run_dir is not None or overwrite:
            raise InputError(
                "--resume RUN continues RUN in place: give no SCENARIO, -o or --overwrite with it"
            )
        adaptive = set_threads(threads)
        result = runner.resume(
            resume_dir,
            overrides,
            command_line=command_line(),
            progress=progress,
            max_wall=max_wall,
            adaptive_threads=adaptive,
        )
    else:
        if scenario is None or run_dir is None:
            raise InputError("give a SCENARIO and -o RUN (or --resume RUN); see sphswe run --help")

        rundir.check_path(run_dir, protect=(scenario,))
        sc, params, _ = load(scenario, with_target(overrides, target_error))
        sc = settle(sc, params)
        announce_choice(sc)
        if skip_existing and rundir.completed(run_dir):
            click.echo(f"sphswe: {run_dir} exists and is complete; skipped", err=True)
            click.echo(str(run_dir))
            return
        if skip_existing and runner.resumable(run_dir):
            click.echo(
                f"sphswe: {run_dir} exists and stopped before its end; resuming it", err=True
            )
            adaptive = set_threads(threads)
            result = runner.resume(
                run_dir,
                command_line=command_line(),
                progress=progress,
                max_wall=max_wall,
                adaptive_threads=adaptive,
            )
        else:
            adaptive = set_threads(threads)
            prepared = runner.prepare(
                sc, params, run_dir, overwrite=overwrite, protect=(scenario,), force=force
            )
            warn(prepared.plan, strict)
            result = runner.start_prepared(
                prepared,
                command_line=command_line(),
                progress=progress,
                max_wall=max_wall,
                adaptive_threads=adaptive,
            )
    b = result.breakdown
    if result.status == "paused":
        click.echo(
            f"sphswe: {result.message}; resume with: sphswe run --resume {result.run_dir}", err=True
        )
    elif not quiet and b["core_s"] > 0:
        click.echo(
            f"sphswe: {result.steps} steps of {result.particles} particles in "
            f"{b['total_s']:.2f} s ({result.particles * result.steps / b['core_s']:.3g} "
            f"particle-steps/s in the core)",
            err=True,
        )
    click.echo(str(result.run_dir))

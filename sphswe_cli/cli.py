"""Command-line entry point (``sphswe``): a thin layer over the library.

Heavy modules (numba, netCDF4, xarray, pydantic) are imported inside command bodies only, so
that ``sphswe --help`` stays instant. Library exceptions map to exit codes here alone:
0 success, 2 invalid input or usage, 3 stopped as numerically unstable, 130 interrupted,
1 anything else.
"""

import shlex
import sys

import click

from sphswe_cli import __version__

EXIT_OK, EXIT_ERROR, EXIT_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _fail(exc):
    from sphswe_cli.errors import SphsweError

    code = exc.exit_code if isinstance(exc, SphsweError) else EXIT_ERROR
    click.echo(f"sphswe: error: {exc}", err=True)
    sys.exit(code)


def _load(source, overrides):
    from sphswe_cli.scenario.resolve import load

    return load(source, overrides)


def _set_threads(threads):
    if threads is None:
        return
    import numba

    limit = numba.config.NUMBA_NUM_THREADS
    if not 1 <= threads <= limit:
        from sphswe_cli.errors import InputError

        raise InputError(f"--threads {threads}: must be between 1 and {limit} (the CPUs "
                         "numba can use here)")
    numba.set_num_threads(threads)


SET_HELP = "Override a scenario value, e.g. --set kernel.support=3 (repeatable)."


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sphswe")
def main() -> None:
    """SPH for the rotating shallow water equations, with its conservation laws measured.

    Exit codes: 0 success, 2 invalid input or usage, 3 run stopped as numerically
    unstable, 130 interrupted, 1 anything else.
    """


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=True))
@click.option("-o", "--output", "run_dir", required=True, type=click.Path(),
              help="Run directory to create (RUN/; written as RUN.partial/ until the end).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--overwrite", is_flag=True, help="Replace an existing run directory.")
@click.option("--quiet", "-q", is_flag=True, help="No progress output.")
@click.option("--threads", type=int, default=None, help="Numba threads (default: all).")
def run(scenario, run_dir, overrides, overwrite, quiet, threads):
    """Run SCENARIO (a YAML file, or a run directory to repeat) into RUN."""
    try:
        from sphswe_cli import runner

        sc, params, _ = _load(scenario, overrides)
        runner.check_destination(run_dir, overwrite)
        _set_threads(threads)
        prep = runner.prepare(sc, params)
        if not quiet:
            for w in prep.warnings:
                click.echo(f"sphswe: warning: {w}", err=True)
        from sphswe_cli.progress import NullProgress, Progress

        progress = NullProgress() if quiet else Progress()
        result = runner.execute(prep, run_dir, overwrite=overwrite, progress=progress,
                                command_line=" ".join(shlex.quote(a) for a in sys.argv))
    except KeyboardInterrupt:
        click.echo("sphswe: interrupted before the run started; nothing written", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except Exception as exc:  # mapped to exit codes; tracebacks are for bugs only
        from sphswe_cli.errors import SphsweError

        if not isinstance(exc, SphsweError):
            raise
        _fail(exc)
    b = result.breakdown
    if not quiet:
        click.echo(f"sphswe: {result.steps} steps of {result.particles} particles in "
                   f"{b['total_s']:.2f} s ({result.particles * result.steps / b['core_s']:.3g} "
                   f"particle-steps/s in the core)", err=True)
    click.echo(str(result.run_dir))


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=True))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
def validate(scenario, overrides):
    """Check SCENARIO (a file or a run directory) and print it fully resolved.

    The resolved YAML goes to stdout; a summary of the derived run (particles, dt, steps,
    stability) to stderr.
    """
    try:
        from sphswe_cli import runner
        from sphswe_cli.scenario.resolve import to_yaml

        sc, params, _ = _load(scenario, overrides)
        prep = runner.prepare(sc, params)
    except Exception as exc:
        from sphswe_cli.errors import SphsweError

        if not isinstance(exc, SphsweError):
            raise
        _fail(exc)
    click.echo(to_yaml(sc), nl=False)
    for w in prep.warnings:
        click.echo(f"sphswe: warning: {w}", err=True)
    e = prep.estimate
    click.echo(f"# valid: {prep.state.n} particles, dt={prep.dt:.6g}, {prep.steps} steps, "
               f"omega_max*dt={e.omega_max_dt:.4g}, f0*dt={e.f0_dt:.4g}, growth per step "
               f"{e.growth:.6g}", err=True)


@main.command()
def presets():
    """List the named initial states."""
    from sphswe_cli.presets import PRESETS

    width = max(len(n) for n in PRESETS)
    for name, mod in PRESETS.items():
        click.echo(f"{name:<{width}}  {mod.SUMMARY}")


@main.command()
@click.argument("preset")
@click.option("-o", "--output", "path", type=click.Path(), default=None,
              help="File to write (default: stdout).")
@click.option("--overwrite", is_flag=True, help="Replace an existing file.")
def init(preset, path, overwrite):
    """Write a complete, commented scenario for PRESET."""
    try:
        from pathlib import Path

        from sphswe_cli.errors import InputError
        from sphswe_cli.presets import PRESETS
        from sphswe_cli.scenario.reference import commented_yaml
        from sphswe_cli.scenario.resolve import resolve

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
    except Exception as exc:
        from sphswe_cli.errors import SphsweError

        if not isinstance(exc, SphsweError):
            raise
        _fail(exc)
    click.echo(path, err=True)


@main.command()
@click.argument("runs", nargs=-1, required=True, type=click.Path())
@click.option("--format", "fmt", type=click.Choice(["table", "json", "csv"]), default="table",
              show_default=True, help="Output format (json keys: see the README).")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False), default=None,
              help="Write PNG figures of each run into this directory.")
def analyze(runs, fmt, plot_dir):
    """Report what RUNS conserved: energies, momenta, mass, enstrophies, circulation,
    quality and cost; one row per run, with the scenario values that differ as columns.

    Reads only the files of the runs (finished, stopped or still RUN.partial/).
    """
    try:
        from sphswe_cli import analyze as an

        reports = [an.summarize(r) for r in runs]
        written = []
        if plot_dir is not None:
            for r in runs:
                written += an.plot(r, plot_dir)
    except Exception as exc:
        from sphswe_cli.errors import SphsweError

        if not isinstance(exc, SphsweError):
            raise
        _fail(exc)
    text = {"table": an.as_table, "json": an.as_json, "csv": an.as_csv}[fmt](reports)
    click.echo(text, nl=False)
    for w in written:
        click.echo(f"sphswe: wrote {w}", err=True)


@main.command()
def reference():
    """Print the scenario reference (Markdown) generated from the schema."""
    from sphswe_cli.scenario.reference import render

    click.echo(render())


if __name__ == "__main__":  # pragma: no cover
    main()

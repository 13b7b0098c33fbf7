"""``sphswe analyze``: what runs conserved, as a report, a table or figures."""

import click

from .. import analyze as an
from ..errors import InputError
from .common import command


@click.command()
@click.argument("runs", nargs=-1, required=True, type=click.Path())
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "json", "csv", "markdown"]),
    default="table",
    show_default=True,
    help="Output format (json keys: docs/analyze.md).",
)
@click.option(
    "--columns",
    "wanted",
    default=None,
    metavar="COLS",
    help="Comma-separated columns of the table, csv or markdown (names or globs: "
    "'E_*,loop*_health'), or 'all'; the run is always first. Without it the "
    "table holds what fits in 100 characters (one run: a vertical report).",
)
@click.option(
    "--plot",
    "plot_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Write figures of each run into this directory (PNG, 150 dpi).",
)
@click.option(
    "--plot-format",
    "plot_formats",
    default="png",
    show_default=True,
    metavar="FORMATS",
    help="Comma-separated figure formats: png, pdf, svg.",
)
@click.option(
    "--no-loops",
    "no_loops",
    is_flag=True,
    help="With --plot: draw the field figures without the loops.",
)
@click.option(
    "--movie",
    "movie_field",
    default=None,
    metavar="FIELD",
    help="With --plot: also an animation of FIELD over the output frames "
    "(particles, depth, vorticity, hq, u, v), at least 5 s long: MP4 with "
    "ffmpeg, else GIF.",
)
@click.option(
    "--reference",
    "reference",
    default=None,
    metavar="REF",
    help="Report solution errors against REF: another run, a netCDF file with "
    "depth (u, v) on a periodic grid and a time axis, or 'analytic'; REF is "
    "interpolated in time between its records, and a reference run's own quality "
    "is reported (and warned of where worse than the run's).",
)
@click.option(
    "--strict",
    is_flag=True,
    help="Refuse (exit 2) an argument that is not a run "
    "or a folder of runs, instead of skipping it with a note.",
)
@command
def analyze(runs, fmt, wanted, plot_dir, plot_formats, no_loops, movie_field, reference, strict):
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
            raise InputError(
                f"--plot-format {plot_formats!r}: choose among {', '.join(an.FIGURE_FORMATS)}"
            )
        stems = an.figure_stems(runs)
        try:
            for r, report in zip(runs, reports):
                written += an.plot(
                    r,
                    plot_dir,
                    stem=stems[str(r)],
                    formats=formats,
                    report=report,
                    reference=reference,
                    loops=not no_loops,
                )
                if movie_field is not None:
                    target, note = an.movie(r, plot_dir, movie_field, stem=stems[str(r)])
                    written.append(target)
                    click.echo(f"sphswe: note: {target.name}: {note}", err=True)
        except OSError as exc:
            raise InputError(
                f"--plot {plot_dir}: cannot write the figures there ({exc.strerror or exc})"
            ) from None
    elif movie_field is not None or plot_formats != "png" or no_loops:
        raise InputError("--movie, --plot-format and --no-loops need --plot DIR")
    if wanted is not None and fmt == "json":
        raise InputError("--columns applies to the table, csv and markdown formats, not json")
    wanted = [c.strip() for c in wanted.split(",") if c.strip()] if wanted else None
    text = {"table": an.as_table, "json": an.as_json, "csv": an.as_csv, "markdown": an.as_markdown}[
        fmt
    ](reports, wanted)
    click.echo(text, nl=False)
    for line in an.health_warnings(reports) + an.reference_warnings(reports):
        click.echo(f"sphswe: warning: {line}", err=True)
    for w in written:
        click.echo(f"sphswe: wrote {w}", err=True)

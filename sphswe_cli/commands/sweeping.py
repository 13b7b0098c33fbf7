"""``sphswe sweep``: a parameter grid of runs on dask.distributed."""

from pathlib import Path

import click

from .. import sweep as sw
from ..errors import SphsweError
from .common import command


@click.command()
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
@command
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


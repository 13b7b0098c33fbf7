"""``sphswe sweep``: a parameter grid of runs on dask.distributed."""

from pathlib import Path

import click

from .. import sweep as sw
from ..errors import SphsweError
from .common import command


@click.command()
@click.argument("sweep_file", type=click.Path(dir_okay=False))
@click.option(
    "-o",
    "out",
    required=True,
    type=click.Path(file_okay=False),
    help="Directory of the sweep: one run directory per grid point, summaries.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes of the local cluster (default: usable cores / threads per run).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Use this running dask.distributed scheduler instead of a local cluster.",
)
@click.option(
    "--cluster",
    type=click.Choice(["slurm", "pbs", "lsf", "sge"]),
    default=None,
    help="Run on batch jobs through dask-jobqueue (pip install 'sphswe[cluster]'); "
    "settings from dask's jobqueue configuration (docs/sweeps.md).",
)
@click.option(
    "--cluster-option",
    "cluster_option",
    multiple=True,
    metavar="KEY=VALUE",
    help="A dask-jobqueue setting over the configuration's, e.g. queue=short, "
    "cores=4, memory=8GB, walltime=01:00:00 (repeatable).",
)
@click.option(
    "--max-jobs",
    "max_jobs",
    type=click.IntRange(min=1),
    default=None,
    help="With --cluster: at most this many batch jobs at once (default: one per run to do).",
)
@click.option(
    "--threads-per-run",
    "threads",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Numba threads of each run.",
)
@command
def sweep(sweep_file, out, workers, scheduler, cluster, cluster_option, max_jobs, threads):
    """Run every point of the parameter grid in SWEEP_FILE into -o DIR on dask.distributed;
    write DIR/summary.json and DIR/summary.csv. Complete runs are skipped, stopped ones
    resumed, so running it again finishes what is left. On batch jobs (--cluster) a run
    pauses with a checkpoint before the job's walltime and resumes in the next job."""

    reports, failures = sw.sweep(
        sweep_file,
        out,
        workers=workers,
        scheduler=scheduler,
        cluster=cluster,
        cluster_option=cluster_option,
        max_jobs=max_jobs,
        threads_per_run=threads,
        echo=lambda m: click.echo(m, err=True),
    )
    click.echo(str(Path(out) / "summary.csv"))
    if failures:
        raise SphsweError(
            f"{len(failures)} of the sweep's runs failed: "
            + "; ".join(f"{Path(f['run']).name}: {f['message'] or f['status']}" for f in failures)
            + f" (the others are in {out}/summary.csv)"
        )

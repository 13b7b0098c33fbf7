"""sphswe: smoothed particle hydrodynamics for the rotating shallow water equations.

The numerical core lives in :mod:`sphswe_cli.core` (numpy, numba and math only);
:func:`open_run` reads a run's files into xarray.
"""

__version__ = "0.1.0"


def open_run(path):
    """The xarray datasets of the run at ``path`` (:func:`sphswe_cli.runs.open_run`)."""
    from .runs import open_run as _open_run

    return _open_run(path)

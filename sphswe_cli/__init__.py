"""sphswe: smoothed particle hydrodynamics for the rotating shallow water equations.

The numerical core lives in :mod:`sphswe_cli.core` (numpy, numba and math only);
:func:`open_run` reads a run's files into xarray.
"""

from ._version import __version__

__all__ = ["__version__", "open_run"]


def open_run(path):
    """The xarray datasets of the run at ``path`` (:func:`sphswe_cli.runs.open_run`).

    Imported here on first use, the package's one function-level import: importing the
    package (and with it the core) loads neither netCDF4 nor xarray."""
    from .runs import open_run as _open_run

    return _open_run(path)

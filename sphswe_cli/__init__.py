"""sphswe: smoothed particle hydrodynamics for the rotating shallow water equations.

The numerical core lives in :mod:`sphswe_cli.core` (numpy, numba and math only).
"""

__version__ = "0.1.0"

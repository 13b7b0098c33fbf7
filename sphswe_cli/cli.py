"""Command-line entry point (``sphswe``).

Heavy modules (numba, netCDF4, xarray) are imported inside command bodies only, so that
``sphswe --help`` stays instant.
"""

import click

from sphswe_cli import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sphswe")
def main() -> None:
    """SPH for the rotating shallow water equations, with its conservation laws measured."""


if __name__ == "__main__":  # pragma: no cover
    main()

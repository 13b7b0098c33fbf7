"""``sphswe --help`` lists the commands without importing them (docs/running.md): every
listed command resolves to a click command of that name, and the listing loads neither
numba nor netCDF4 nor the package's core."""

import subprocess
import sys

import click

from sphswe_cli.cli import COMMANDS, main

PROBE = """
import sys
from click.testing import CliRunner
from sphswe_cli.cli import main
res = CliRunner().invoke(main, ["--help"])
assert res.exit_code == 0, res.output
heavy = [m for m in ("numba", "netCDF4", "xarray", "sphswe_cli.core", "sphswe_cli.runner")
         if m in sys.modules]
print(",".join(heavy))
"""


def test_the_listing_imports_no_command_module():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"sphswe --help imported {out.stdout.strip()}"


def test_every_listed_command_resolves_with_its_name_and_help():
    ctx = click.Context(main)
    assert main.list_commands(ctx) == sorted(COMMANDS)
    for name, (_, _, short) in COMMANDS.items():
        command = main.get_command(ctx, name)
        assert isinstance(command, click.Command) and command.name == name
        assert command.help and short.endswith(".") and len(short) <= 60
    assert main.get_command(ctx, "nosuch") is None

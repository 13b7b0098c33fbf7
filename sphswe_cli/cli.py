"""Command-line entry point (``sphswe``): a thin layer over the library.

The commands live in :mod:`sphswe_cli.commands`, one module per family, and are imported
when one is run: ``sphswe --help`` lists them by name and short help without loading numba,
netCDF or the core. Library exceptions map to exit codes in
:func:`sphswe_cli.commands.common.command` alone.
"""

import importlib

import click

from ._version import __version__

#: name -> (module under sphswe_cli.commands, function, the short help ``--help`` lists)
COMMANDS = {
    "analyze": ("reports", "analyze", "Report what runs conserved, against a reference."),
    "init": ("scenarios", "init", "Write a complete, commented scenario for PRESET."),
    "presets": ("scenarios", "presets", "List the named initial states."),
    "reference": ("scenarios", "reference", "Print the scenario reference (Markdown)."),
    "run": ("running", "run", "Run a scenario into a run directory, or resume one."),
    "sweep": ("sweeping", "sweep", "Run a parameter grid of scenarios on dask."),
    "validate": ("scenarios", "validate", "Check a scenario; print it resolved and its plan."),
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use (click's lazy-loading pattern)."""

    def list_commands(self, ctx):
        return sorted(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        module, function, _ = COMMANDS[name]
        return getattr(importlib.import_module(f"sphswe_cli.commands.{module}"), function)

    def format_commands(self, ctx, formatter):
        """The listing of ``--help`` from :data:`COMMANDS`, importing nothing."""
        rows = [(name, COMMANDS[name][2]) for name in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sphswe")
def main() -> None:
    """SPH for the rotating shallow water equations, with its conservation laws measured.

    Exit codes: 0 success (or paused by --max-wall), 2 invalid input or usage, 3 run
    stopped as numerically unstable, 130 interrupted (SIGINT), 143 terminated (SIGTERM),
    1 anything else.
    """


if __name__ == "__main__":  # pragma: no cover
    main()

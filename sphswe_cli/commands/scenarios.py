"""The scenario commands: ``validate``, ``presets``, ``init`` and ``reference``."""

import json
from pathlib import Path

import click

from ..build import build
from ..errors import InputError
from ..plan import make_plan
from ..presets import PRESETS
from ..scenario.reference import commented_yaml, render
from ..scenario.resolve import load, resolve, to_yaml
from ..target import settle
from .common import (
    SET_HELP,
    announce_choice,
    command,
    target_error_option,
    warn,
    with_target,
)


@click.command()
@click.argument("scenario", type=click.Path(dir_okay=True))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option(
    "--build",
    "build_state",
    is_flag=True,
    help="Also build the initial state (the interpolate-mass solve, positive "
    "masses, loops) to check it.",
)
@click.option(
    "--json", "as_json", is_flag=True, help='Print {"scenario": ..., "plan": ...} as JSON instead.'
)
@click.option("--strict", is_flag=True, help="Exit 2 when the scenario draws warnings.")
@target_error_option
@command
def validate(scenario, overrides, build_state, as_json, strict, target_error):
    """Check SCENARIO (a file or a run directory); print it fully resolved, and its plan.

    The resolved YAML goes to stdout; the run plan (every derived number: particles,
    kernel, dt, steps, cadences, grid, stability and accuracy estimates, warnings) to
    stderr. With --json both go to stdout as one JSON document.
    """

    sc, params, _ = load(scenario, with_target(overrides, target_error))
    sc = settle(sc, params)
    announce_choice(sc)
    plan = make_plan(sc, params)
    built = ()
    if build_state:
        built = build(plan, sc, params).warnings
    if as_json:
        if strict:
            warn(plan, strict, built)
        doc = {"scenario": sc.model_dump(mode="json"), "plan": plan.to_dict()}
        if build_state:
            doc["state_warnings"] = list(built)
        click.echo(json.dumps(doc, indent=2))
        return
    click.echo(to_yaml(sc), nl=False)
    click.echo("# plan" + (" (initial state built and checked)" if build_state else ""), err=True)
    for line in plan.lines():
        if not line.startswith("warning: "):
            click.echo(f"#   {line}", err=True)
    warn(plan, strict, built)


@click.command()
def presets():
    """List the named initial states."""

    width = max(len(n) for n in PRESETS)
    for name, mod in PRESETS.items():
        click.echo(f"{name:<{width}}  {mod.SUMMARY}")


@click.command()
@click.argument("preset")
@click.option(
    "-o",
    "--output",
    "path",
    type=click.Path(),
    default=None,
    help="File to write (default: stdout).",
)
@click.option("--overwrite", is_flag=True, help="Replace an existing file.")
@command
def init(preset, path, overwrite):
    """Write a complete, commented scenario for PRESET."""

    sc, params = resolve({"initial": {"preset": preset}}, where="preset")
    text = commented_yaml(
        sc,
        header=f"sphswe scenario: preset {preset} — {PRESETS[preset].SUMMARY}\n"
        f"Run it with: sphswe run <this file> -o RUN",
        params_model=PRESETS[preset].Params,
    )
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
    click.echo(path, err=True)


@click.command()
def reference():
    """Print the scenario reference (Markdown) generated from the schema."""

    click.echo(render())

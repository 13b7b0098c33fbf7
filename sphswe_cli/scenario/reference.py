"""The scenario reference page and commented scenario files, generated from the schema."""

import typing

import yaml
from pydantic import BaseModel

from ..presets import PRESETS
from . import yaml12
from .schema import Scenario


def _type_name(tp):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Literal:
        return " | ".join(repr(a) for a in args)
    if origin in (typing.Union, __import__("types").UnionType):
        return " or ".join(_type_name(a) for a in args)
    if origin is list:
        return f"list of {_type_name(args[0])}" if args else "list"
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", str(tp))


def _strip(tp):
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if typing.get_origin(tp) in (typing.Union, __import__("types").UnionType) and len(args) == 1:
        return args[0]
    return tp


#: what an empty list of sections looks like filled, in ``sphswe init``'s comments
EXAMPLES = {
    "loops": "[{kind: particles, shape: circle, radius: 0.2}]",
    "superpose": "[{preset: balanced_vortex, params: {amplitude: 0.05, x0: 0.3}}]",
}


def _section(tp):
    for t in (tp, *typing.get_args(tp)):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
        for a in typing.get_args(t):
            if isinstance(a, type) and issubclass(a, BaseModel):
                return a
    return None


def _inline(value):
    """A default as one line of YAML (flow style: ``[x, y]``, ``{f0: 1.0}``)."""
    return (
        yaml.safe_dump(value, default_flow_style=True, width=10**6)
        .strip()
        .removesuffix("...")
        .strip()
    )


def _cell(text):
    """Text for a markdown table cell: its pipes escaped, so they do not split the cell."""
    return str(text).replace("|", "\\|")


def _flat(d, prefix=""):
    """``{"time": {"steps": 400}}`` as ``["time.steps: 400"]``."""
    out = []
    for k, v in d.items():
        out += _flat(v, f"{prefix}{k}.") if isinstance(v, dict) else [f"{prefix}{k}: {_inline(v)}"]
    return out


def _rows(model, prefix=""):
    for name, field in model.model_fields.items():
        sub = _section(field.annotation)
        if sub is not None:
            is_list = typing.get_origin(_strip(field.annotation)) is list
            yield from _rows(sub, f"{prefix}{name}{'[]' if is_list else ''}.")
            continue
        shown = (
            "(required)"
            if field.is_required()
            else _inline(field.get_default(call_default_factory=True))
        )
        yield (f"{prefix}{name}", _type_name(field.annotation), shown, field.description or "")


def render():
    """Markdown for ``docs/scenario.md``."""
    out = [
        "# Scenario reference",
        "",
        "Generated from the schema (`sphswe reference`); do not edit by hand.",
        "",
        "A scenario is one YAML 1.2 file (`1e-3` is a float). Values are layered: built-in "
        "defaults, then the preset's defaults, then the file, then `--set KEY=VALUE` "
        "(dotted keys, typed by this schema; repeated, the last one for a key wins). "
        "Unknown keys are errors. A key given twice within one YAML mapping (in a file, "
        "or in a `--set` value such as `{a: 1, a: 2}`) is an error naming both places: "
        "YAML 1.2 requires unique keys.",
        "",
    ]
    out += ["| key | type | default | meaning |", "|---|---|---|---|"]
    for key, tp, default, desc in _rows(Scenario):
        out.append(f"| `{key}` | {_cell(tp)} | `{_cell(default)}` | {_cell(desc)} |")
    out += ["", "## Presets (`initial.preset`) and their `initial.params`", ""]
    for pname, mod in PRESETS.items():
        out += [f"### `{pname}`", "", (mod.__doc__ or "").strip(), ""]
        if mod.DEFAULTS:
            out += [
                "Preset defaults: " + ", ".join(f"`{line}`" for line in _flat(mod.DEFAULTS)),
                "",
            ]
        out += ["| param | type | default | meaning |", "|---|---|---|---|"]
        for key, tp, default, desc in _rows(mod.Params):
            out.append(f"| `{key}` | {_cell(tp)} | `{_cell(default)}` | {_cell(desc)} |")
        out.append("")
    return "\n".join(out)


def commented_yaml(scenario, header="", params_model=None):
    """The scenario as YAML with each key's description as a comment above it; the preset's
    parameters are commented from ``params_model``."""
    data = scenario.model_dump(mode="python")
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]

    def emit(model, values, indent):
        pad = "  " * indent
        for name, field in model.model_fields.items():
            value = values[name]
            desc = field.description or ""
            sub = _section(field.annotation)
            if desc:
                lines.append(f"{pad}# {desc}")
            if sub is None and name == "params" and params_model is not None and value:
                sub = params_model
            if isinstance(value, list) and sub is not None:
                text = yaml12.dump({name: value}).rstrip()
                lines.append(
                    f"{pad}# e.g. {name}: {EXAMPLES.get(name, '[]')}"
                    if not value
                    else f"{pad}{text}"
                )
                if not value:
                    lines.append(f"{pad}{text}")
                continue
            if sub is not None:
                lines.append(f"{pad}{name}:")
                emit(sub, value, indent + 1)
            elif isinstance(value, dict) and value:
                lines.append(f"{pad}{name}:")
                for line in yaml12.dump(value).rstrip().splitlines():
                    lines.append(f"{pad}  {line}")
            else:
                text = yaml12.dump({name: value}).rstrip()
                for line in text.splitlines():
                    lines.append(f"{pad}{line}")

    emit(Scenario, data, 0)
    return "\n".join(lines) + "\n"

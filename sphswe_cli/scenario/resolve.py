"""From a YAML file (or a finished run) to a validated, fully resolved :class:`Scenario`.

Layering, later wins: built-in defaults (the schema), the preset's ``DEFAULTS``, the file,
then ``--set key=value`` overrides. An override's value is typed by the schema: a string
field takes the text as it is, any other field parses it as YAML 1.2 (``1e-3`` is a float).
Every error names the key; unknown keys come with a did-you-mean.
"""

import copy
import difflib
import re
import types
import typing
from pathlib import Path

from pydantic import BaseModel, ValidationError

from .. import layout, rundir
from ..errors import InputError, shorten
from ..presets import PRESETS
from . import expressions, yaml12
from .schema import Scenario


def _presets():
    return PRESETS


def read_source(source):
    """The scenario text of a YAML file or of a run directory (its stored scenario)."""
    path = Path(source)
    if path.is_dir():
        try:
            files = rundir.find_run(path)
        except InputError:
            raise InputError(
                f"{source}: a directory, but not a sphswe run (no "
                f"{layout.RUN_FILES[0]} with a stored scenario)"
            ) from None
        rundir.verify_once(files)  # a damaged file is named, never read
        text = rundir.run_attribute(files / layout.DIAGNOSTICS, layout.SCENARIO_ATTR)
        if text is None:
            raise InputError(f"{source}: {files / layout.DIAGNOSTICS} holds no stored scenario")
        return text, f"{path} (stored scenario)"
    try:
        return path.read_text(), str(path)
    except FileNotFoundError:
        raise InputError(f"scenario file {source} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read scenario file {source}: {exc}") from None


def parse_yaml(text, where):
    try:
        data = yaml12.load(text)
    except yaml12.DuplicateKeyError as exc:
        raise InputError(f"{where}: {exc}") from None
    except yaml12.DocumentError as exc:
        raise InputError(f"{where}: refused: {exc}") from None
    except Exception as exc:  # yaml.YAMLError and its marks
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{where}: malformed YAML{at}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(
            f"{where}: a scenario must be a mapping of sections (domain, "
            f"physics, ...), not a {type(data).__name__}"
        )
    return data


def _strip_optional(tp):
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in args if a is not type(None)]
        return args[0] if len(args) == 1 else tp
    return tp


def _is_text(tp):
    tp = _strip_optional(tp)
    if tp is str:
        return True
    if typing.get_origin(tp) is typing.Literal:
        return all(isinstance(a, str) for a in typing.get_args(tp))
    return False


def _field_type(path, preset_params):
    """The annotation of the field at a dotted path, or an InputError naming the bad part."""
    model = Scenario
    parts = path.split(".")
    for i, part in enumerate(parts):
        if model is dict:
            return typing.Any
        if part not in model.model_fields:
            choices = list(model.model_fields)
            close = difflib.get_close_matches(part, choices, n=1)
            hint = (
                f"; did you mean {'.'.join(parts[:i] + close)!r}?"
                if close
                else f"; valid keys here: {', '.join(choices)}"
            )
            raise InputError(f"--set {path}: unknown key {'.'.join(parts[: i + 1])!r}{hint}")
        tp = _strip_optional(model.model_fields[part].annotation)
        if path.startswith("initial.params.") and i == 1:
            if preset_params is None:
                raise InputError(f"--set {path}: initial.params needs a preset")
            model = preset_params
            continue
        if i < len(parts) - 1:
            if not (isinstance(tp, type) and issubclass(tp, BaseModel)):
                raise InputError(
                    f"--set {path}: {'.'.join(parts[: i + 1])!r} is a value, not a section"
                )
            model = tp
        else:
            return tp
    return model


def apply_override(data, item, preset_params=None):
    """Apply one ``key=value`` to the nested dict ``data`` (typed by the schema)."""
    if "=" not in item:
        raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. --set kernel.support=3")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise InputError(f"--set {item!r}: empty key")
    tp = _field_type(key, preset_params)
    if _is_text(tp):
        value = None if text.strip() in ("null", "~") else text
    else:
        try:
            value = yaml12.load(text) if text.strip() else None
        except yaml12.DuplicateKeyError as exc:
            raise InputError(
                f"--set {shorten(item)}: " + exc.describe((key,) + exc.path, text=text)
            ) from None
        except yaml12.DocumentError as exc:
            raise InputError(
                f"--set {yaml12.dotted((key,) + exc.path)}: refused: {exc.detail}"
            ) from None
        except Exception:
            raise InputError(f"--set {key}: cannot parse the value {shorten(text)}") from None
    node = data
    parts = key.split(".")
    for part in parts[:-1]:
        if node.get(part) is None:
            node[part] = {}
        if not isinstance(node[part], dict):
            raise InputError(f"--set {key}: {part!r} is not a section in the scenario")
        node = node[part]
    node[parts[-1]] = value


def deep_merge(base, over):
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _format_loc(loc):
    return ".".join(str(p) for p in loc)


def _model_at(loc, root):
    model = root
    for part in loc:
        if isinstance(part, int):
            continue
        f = model.model_fields.get(part)
        if f is None:
            return model
        tp = _strip_optional(f.annotation)
        if typing.get_origin(tp) is list and typing.get_args(tp):
            tp = typing.get_args(tp)[0]  # list of sections: the index is skipped above
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            model = tp
        else:
            return model
    return model


def format_validation_error(exc, where, root=Scenario, prefix=()):
    """One paragraph naming every offending key and value."""
    msgs = []
    for err in exc.errors():
        loc = tuple(prefix) + tuple(err["loc"])
        path = _format_loc(loc)
        if err["type"] == "extra_forbidden":
            parent = _model_at(err["loc"][:-1], root)
            key = str(err["loc"][-1])
            close = difflib.get_close_matches(key, list(parent.model_fields), n=1)
            hint = (
                f" (did you mean {_format_loc(loc[:-1] + (close[0],))!r}?)"
                if close
                else f" (valid keys: {', '.join(parent.model_fields)})"
            )
            msgs.append(f"unknown key {path!r}{hint}")
        elif err["type"] in ("value_error", "assertion_error"):
            msg = str(err["ctx"]["error"]) if "ctx" in err else err["msg"]
            msgs.append(msg if not path else f"{path}: {msg}")
        else:
            got = err.get("input")
            shown = f" (got {shorten(got)})" if not isinstance(got, dict) else ""
            if err["type"] == "literal_error" and isinstance(got, str):
                # a misspelt choice: the nearest of the choices the message lists
                choices = re.findall(r"'([^']*)'", str(err.get("ctx", {}).get("expected", "")))
                close = difflib.get_close_matches(got, choices, n=1)
                shown += f"; did you mean {close[0]!r}?" if close else ""
            msgs.append(f"{path or 'scenario'}: {err['msg'][0].lower() + err['msg'][1:]}{shown}")
    return f"invalid scenario {where}: " + "; ".join(msgs)


def _unwritable(text):
    """``(index, why)`` of the first character of ``text`` that the run's files cannot hold,
    or None: a lone surrogate (a ``"\\ud800"`` escape, or a byte of a command-line argument
    that was not UTF-8), which UTF-8 cannot encode, or NUL, which ends a netCDF attribute
    (the text would be cut there, or the character dropped, without a word)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        return exc.start, (
            "a lone surrogate (a \\ud800-style escape, or a byte that is not "
            "UTF-8) that UTF-8 cannot encode"
        )
    i = text.find("\0")
    if i >= 0:
        return i, "the NUL character, which ends a text in the netCDF files"
    return None


def check_text(data, where, path=()):
    """Refuse any key or string value of the nested ``data`` that the run's files (their
    attributes, the stored scenario) and the printed YAML cannot hold, naming its key."""
    stack = [(data, tuple(path))]
    while stack:
        node, at = stack.pop()
        if isinstance(node, dict):
            for k, v in node.items():
                sub = at + (k if isinstance(k, (str, int)) else "?",)
                if isinstance(k, str):
                    _check_string(k, sub, where, is_key=True)
                stack.append((v, sub))
        elif isinstance(node, (list, tuple)):
            stack.extend((v, at + (i,)) for i, v in enumerate(node))
        elif isinstance(node, str):
            _check_string(node, at, where)


def _check_string(text, path, where, is_key=False):
    bad = _unwritable(text)
    if bad is None:
        return
    i, why = bad
    what = "the key" if is_key else "the text"
    name = yaml12.dotted(path[:-1] if is_key else path) or "scenario"
    raise InputError(
        f"{where}: {name}: {what} {shorten(text)} holds {text[i]!r} at "
        f"character {i + 1}, {why}, so it cannot be written to the run's files; "
        "remove it"
    )


#: keys that come in pairs, one of which is given (the other null): a layer that gives one
#: clears the other in the layers below it (defaults, a preset's, the file under --set)
PAIRS = (("time", "steps", "t_end"), ("output", "every_steps", "every_time"))


def _given(data, section, key):
    part = data.get(section)
    return isinstance(part, dict) and part.get(key) is not None


def _yield_to(lower, upper):
    """``lower`` without the partners of the pair keys that ``upper`` gives."""
    lower = copy.deepcopy(lower)
    for section, a, b in PAIRS:
        for mine, other in ((a, b), (b, a)):
            if _given(upper, section, mine) and isinstance(lower.get(section), dict):
                lower[section].pop(other, None)
    return lower


def _cooperate(data, overrides):
    """After the overrides: a pair key an override gives clears its partner unless an
    override gives that too; a pair key the file gives alone clears the schema's default of
    its partner."""
    keys = {item.split("=", 1)[0].strip() for item in overrides}
    for section, a, b in PAIRS:
        for mine, other in ((a, b), (b, a)):
            if (
                f"{section}.{mine}" in keys
                and f"{section}.{other}" not in keys
                and _given(data, section, mine)
            ):
                data[section][other] = None
            if _given(data, section, mine) and other not in data[section]:
                data[section][other] = None


def resolve(data, overrides=(), where="scenario"):
    """Validate ``data`` (a nested dict) with presets and overrides into a Scenario.

    Returns ``(scenario, preset_params)``; ``preset_params`` is None for expressions.
    """
    presets = _presets()
    data = copy.deepcopy(data)
    # the preset named after the overrides decides which defaults and params apply
    probe = copy.deepcopy(data)
    for item in overrides:
        if item.split("=", 1)[0].strip() in ("initial.preset",):
            apply_override(probe, item)
    init = probe.get("initial") if isinstance(probe.get("initial"), dict) else {}
    uses_expressions = any(init.get(k) is not None for k in ("depth", "u", "v"))
    name = init.get("preset", None if uses_expressions else "rest") if init else "rest"
    module = None
    if name is not None:
        if not isinstance(name, str) or name not in presets:
            close = difflib.get_close_matches(str(name), list(presets), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise InputError(
                f"{where}: unknown preset initial.preset={name!r}{hint} "
                f"(choose one of {', '.join(presets)}; see 'sphswe presets')"
            )
        module = presets[name]
        data = deep_merge(_yield_to(module.DEFAULTS, data), data)
    elif isinstance(data.get("initial"), dict) and "preset" not in data["initial"]:
        data["initial"]["preset"] = None  # expressions given: no implicit 'rest' preset
    for item in overrides:
        apply_override(data, item, module.Params if module else None)
    _cooperate(data, overrides)
    check_text(data, where)
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, where)) from None
    scenario._overridden = frozenset(item.split("=", 1)[0].strip() for item in overrides)
    consts = initial_constants(scenario, where)
    params = None
    if module is not None:
        params = _preset_params(
            module, scenario.initial.params, consts, where, ("initial", "params")
        )
        scenario.initial.params = params.model_dump()
    for i, item in enumerate(scenario.initial.superpose):
        prefix = ("initial", f"superpose[{i}]", "params")
        if item.preset not in presets:
            close = difflib.get_close_matches(item.preset, list(presets), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise InputError(
                f"{where}: unknown preset initial.superpose[{i}].preset="
                f"{item.preset!r}{hint} (choose one of {', '.join(presets)})"
            )
        item.params = _preset_params(
            presets[item.preset], item.params, consts, where, prefix
        ).model_dump()
    return scenario, params


def initial_constants(scenario, where="scenario"):
    """The names every initial expression may use: ``Lx, Ly, c0, f0`` and
    ``initial.constants`` evaluated in order (an InputError names a bad one)."""
    base = {
        "Lx": scenario.domain.Lx,
        "Ly": scenario.domain.Ly,
        "c0": scenario.physics.c0,
        "f0": scenario.physics.f0,
    }
    try:
        return expressions.constants(scenario.initial.constants, base)
    except expressions.ExpressionError as exc:
        raise InputError(f"{where}: initial.constants.{exc}") from None


def _numeric(annotation):
    """Whether a field of this annotation takes a number (float or int, maybe optional)."""
    kinds = typing.get_args(annotation) or (annotation,)
    return any(k in (float, int) for k in kinds) and str not in kinds


def _preset_params(module, given, consts, where, prefix):
    """A preset's validated parameters, each string given for a number evaluated as a
    constant expression of ``consts`` (``amplitude: -A``)."""
    given = dict(given)
    fields = module.Params.model_fields
    for key, value in given.items():
        if isinstance(value, str) and key in fields and _numeric(fields[key].annotation):
            name = _format_loc(tuple(prefix) + (key,))
            try:
                number = expressions.Expression(value, consts, variables=()).value()
            except expressions.ExpressionError as exc:
                raise InputError(f"{where}: {name}: {exc}") from None
            if fields[key].annotation is int:
                if number != round(number):
                    raise InputError(f"{where}: {name}={value!r} is {number:g}, not a whole number")
                number = int(round(number))
            given[key] = number
    try:
        return module.Params.model_validate(given)
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, where, module.Params, prefix)) from None


def load(source, overrides=()):
    """Read, layer and validate: ``(scenario, preset_params, where)``."""
    text, where = read_source(source)
    return (*resolve(parse_yaml(text, where), overrides, where), where)


def to_yaml(scenario):
    """The fully resolved scenario as YAML text that reproduces it exactly."""
    return yaml12.dump(scenario.model_dump(mode="python"))

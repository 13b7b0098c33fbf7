"""YAML 1.2 (core schema) reading and writing on top of PyYAML.

PyYAML implements YAML 1.1, where ``1e-3`` is a string and ``yes``/``no``/``on``/``off`` are
booleans. Scenario files follow YAML 1.2: ``1e-3`` is a float, only ``true``/``false`` are
booleans. The resolvers below are those of the 1.2 core schema.
"""

import re

import yaml


class Loader12(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema for booleans, integers, floats and null."""


Loader12.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v
        if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:int",
                       "tag:yaml.org,2002:float", "tag:yaml.org,2002:null")]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}

_RESOLVERS = [
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$",
     "-+0123456789"),
    ("tag:yaml.org,2002:float",
     r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
     r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", "-+0123456789."),
]
for _tag, _rx, _first in _RESOLVERS:
    Loader12.add_implicit_resolver(_tag, re.compile(_rx), list(_first))


def _construct_int(loader, node):
    text = loader.construct_scalar(node)
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text)


def _construct_float(loader, node):
    text = loader.construct_scalar(node).lower()
    if text.endswith(".inf"):
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    return float(text)


Loader12.add_constructor("tag:yaml.org,2002:int", _construct_int)
Loader12.add_constructor("tag:yaml.org,2002:float", _construct_float)


#: the most values a document may expand to (aliases count each time they are used) and
#: the largest integer it may hold: beyond either it is refused, not built
MAX_NODES = 100_000
MAX_INT = 2**63 - 1


class DocumentError(ValueError):
    """A document too large once its aliases are expanded, or holding a huge integer."""


def check_size(data, max_nodes=MAX_NODES):
    """Raise :class:`DocumentError` if ``data`` expands to more than ``max_nodes`` values
    (shared sub-trees, as aliases make them, counted once per use, without expanding them)
    or holds an integer beyond 64 bits."""
    memo = {}

    def size(x, depth=0):
        if depth > 200:
            raise DocumentError("the document nests more than 200 levels deep")
        if isinstance(x, bool) or x is None or isinstance(x, (float, str)):
            return 1
        if isinstance(x, int):
            if abs(x) > MAX_INT:
                raise DocumentError("an integer beyond 64 bits (more than 19 digits)")
            return 1
        if not isinstance(x, (dict, list, tuple, set)):
            return 1  # a date, bytes: one value
        key = id(x)
        if key in memo:
            return memo[key]
        items = x.items() if isinstance(x, dict) else x
        n = 1
        for item in items:
            n += sum(size(i, depth + 1) for i in item) if isinstance(x, dict) else \
                size(item, depth + 1)
            if n > max_nodes:
                raise DocumentError(f"the document expands to more than {max_nodes:,} values "
                                    "(aliases repeating aliases?)")
        memo[key] = n
        return n

    size(data)
    return data


def load(text):
    """Parse YAML 1.2 text; :class:`DocumentError` for a document that :func:`check_size`
    refuses."""
    return check_size(yaml.load(text, Loader=Loader12))  # noqa: S506 - a SafeLoader subclass


class _Dumper(yaml.SafeDumper):
    pass


def _represent_float(dumper, value):
    # repr round-trips exactly; make sure the text reads back as a float under YAML 1.2
    if value != value:
        text = ".nan"
    elif value in (float("inf"), float("-inf")):
        text = ".inf" if value > 0 else "-.inf"
    else:
        text = repr(float(value))
        if "e" in text and "." not in text.split("e")[0]:
            mant, exp = text.split("e")
            text = f"{mant}.0e{exp}"
    return dumper.represent_scalar("tag:yaml.org,2002:float", text)


def _represent_str(dumper, value):
    style = "|" if "\n" in value else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(float, _represent_float)
_Dumper.add_representer(str, _represent_str)


def dump(data):
    """YAML text that :func:`load` reads back to equal data (floats bit for bit)."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True)

"""YAML 1.2 (core schema) reading and writing on top of PyYAML.

PyYAML implements YAML 1.1, where ``1e-3`` is a string and ``yes``/``no``/``on``/``off`` are
booleans. Scenario files follow YAML 1.2: ``1e-3`` is a float, only ``true``/``false`` are
booleans. The resolvers below are those of the 1.2 core schema.
"""

import re

import yaml

from ..errors import shorten


class Loader12(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema for booleans, integers, floats and null."""


Loader12.yaml_implicit_resolvers = {
    k: [
        (tag, rx)
        for tag, rx in v
        if tag
        not in (
            "tag:yaml.org,2002:bool",
            "tag:yaml.org,2002:int",
            "tag:yaml.org,2002:float",
            "tag:yaml.org,2002:null",
        )
    ]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}

_RESOLVERS = [
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    (
        "tag:yaml.org,2002:float",
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        "-+0123456789.",
    ),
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
MAX_DEPTH = 200


def dotted(path):
    """``('loops', 0, 'name')`` as ``'loops[0].name'``: how messages name a key."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


class DocumentError(ValueError):
    """A document too large once its aliases are expanded, holding a huge integer, or a
    mapping with a key given twice. ``path`` is where (a tuple of keys and list indices,
    empty for the whole document)."""

    def __init__(self, message, path=()):
        self.path = tuple(path)
        self.detail = message
        where = dotted(self.path)
        super().__init__(f"{where}: {message}" if where else message)


class DuplicateKeyError(DocumentError):
    """A key given twice in one mapping (YAML 1.2 requires unique keys). ``path`` is the
    key's full path, ``marks`` the ``(line, column)`` (1-based) of its two occurrences."""

    def __init__(self, path, marks):
        self.marks = tuple(marks)
        super().__init__(self.describe(path), path=())
        self.path = tuple(path)

    def describe(self, path, text=None):
        """The message for the key at ``path``; ``text``: the one-line text the document
        was (a ``--set`` value), whose columns are then given instead of its lines."""
        (l1, c1), (l2, c2) = self.marks
        at = (
            f"lines {l1} and {l2}"
            if l1 != l2
            else f"columns {c1} and {c2}"
            if text is not None
            else f"line {l1}, columns {c1} and {c2}"
        )
        if text is not None:
            at += f" of {shorten(text)}"
        return (
            f"duplicate key {dotted(path)!r} ({at}): YAML requires the keys of a mapping "
            "to be unique, and the later one would silently replace the earlier; keep "
            "one"
        )


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _key_identity(loader, node):
    """What makes two key nodes the same key: their values as Python compares them (the
    mapping is built as a dict, where ``1``, ``0x1``, ``1.0`` and ``true`` would collide);
    None for a key that cannot be compared so (a sequence or mapping as a key)."""
    if not isinstance(node, yaml.ScalarNode):
        return None
    try:
        value = loader.construct_object(node, deep=True)
        hash(value)
    except Exception:  # noqa: BLE001 - construction reports it
        return None
    return value


def check_unique_keys(loader, root):
    """Raise :class:`DuplicateKeyError` for the first mapping of the composed node tree
    ``root`` that holds a key twice (merge keys ``<<`` aside: a key given next to a merge
    overrides the merged one, as it is meant to). Each node is visited once, however many
    aliases point at it; iterative, so no nesting exhausts the stack."""
    seen = set()
    stack = [(root, ())]
    while stack:
        node, path = stack.pop()
        if node is None or id(node) in seen:
            continue
        seen.add(id(node))
        if len(path) > MAX_DEPTH:
            raise DocumentError(f"the document nests more than {MAX_DEPTH} levels deep")
        if isinstance(node, yaml.SequenceNode):
            stack.extend((item, path + (i,)) for i, item in reversed(list(enumerate(node.value))))
        elif isinstance(node, yaml.MappingNode):
            first = {}
            children = []
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE_TAG:
                    children.append((value_node, path))
                    continue
                ident = _key_identity(loader, key_node)
                name = key_node.value if isinstance(key_node, yaml.ScalarNode) else "?"
                if ident is not None:
                    mark = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
                    if ident in first:
                        raise DuplicateKeyError(path + (name,), (first[ident], mark))
                    first[ident] = mark
                children.append((value_node, path + (name,)))
            stack.extend(reversed(children))


def check_size(data, max_nodes=MAX_NODES):
    """Raise :class:`DocumentError` if ``data`` expands to more than ``max_nodes`` values
    (shared sub-trees, as aliases make them, counted once per use, without expanding them)
    or holds an integer beyond 64 bits (the error's ``path`` says where)."""
    memo = {}

    def size(x, path):
        if len(path) > MAX_DEPTH:
            raise DocumentError(f"the document nests more than {MAX_DEPTH} levels deep")
        if isinstance(x, bool) or x is None or isinstance(x, (float, str)):
            return 1
        if isinstance(x, int):
            if abs(x) > MAX_INT:
                raise DocumentError(
                    f"{shorten(x, 40)} is an integer beyond 64 bits (more than 19 digits)", path
                )
            return 1
        if not isinstance(x, (dict, list, tuple, set)):
            return 1  # a date, bytes: one value
        key = id(x)
        if key in memo:
            return memo[key]
        n = 1
        if isinstance(x, dict):
            for k, v in x.items():
                n += size(k, path + (k if isinstance(k, str) else "?",))
                n += size(v, path + (k if isinstance(k, (str, int)) else "?",))
                if n > max_nodes:
                    break
        else:
            for i, item in enumerate(x):
                n += size(item, path + (i,))
                if n > max_nodes:
                    break
        if n > max_nodes:
            raise DocumentError(
                f"the document expands to more than {max_nodes:,} values "
                "(aliases repeating aliases?)"
            )
        memo[key] = n
        return n

    size(data, ())
    return data


def load(text):
    """Parse YAML 1.2 text; :class:`DocumentError` for a document that :func:`check_size`
    refuses, :class:`DuplicateKeyError` for a mapping with a key given twice."""
    loader = Loader12(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        check_unique_keys(loader, node)
        return check_size(loader.construct_document(node))
    finally:
        loader.dispose()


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
    # NEL (U+0085) is a line break to the reader but written as it is, so in a plain, single
    # quoted or literal scalar it would read back as a space or a new line: escape it
    style = '"' if "\x85" in value else "|" if "\n" in value else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(float, _represent_float)
_Dumper.add_representer(str, _represent_str)


def dump(data):
    """YAML text that :func:`load` reads back to equal data (floats bit for bit)."""
    return yaml.dump(
        data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True
    )

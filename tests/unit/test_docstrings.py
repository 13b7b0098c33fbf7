"""Every public function and class of the core says what it takes and what it gives, in
numpydoc sections: a docstring for each; a ``Parameters`` section (``Attributes`` will do
for a class) wherever there are parameters other than ``self``/``cls``; a ``Returns`` (or
``Yields``) section wherever the source returns a value. Properties are attributes: they
need a docstring and no sections.

Checked over the names of ``sphswe_cli.core.__all__`` (and the public methods of its
classes), and over every public function and class of the core's modules that document
themselves so (the numba gathers' factories, the cell list, the flows, ...)."""

import ast
import importlib
import inspect
import re
import textwrap

import pytest

from sphswe_cli import core

PACKAGE = "sphswe_cli"

#: the core's modules whose every public function and class is documented so
DOCUMENTED_MODULES = (
    "diagnostics",
    "flows",
    "forces",
    "integrators",
    "interpolate",
    "kernels",
    "lattice",
    "loops",
    "model",
    "neighbours",
    "stability",
    "sums",
    "transforms",
)

_DASHES = re.compile(r"-{3,}")


def _unwrap(obj):
    """The Python function behind a numba dispatcher or a ``functools`` wrapper."""
    obj = getattr(obj, "py_func", obj)
    return inspect.unwrap(obj)


def _in_package(obj):
    return (getattr(obj, "__module__", None) or "").split(".")[0] == PACKAGE


def _sections(doc):
    """The numpydoc section headings of ``doc``: a line followed by a line of dashes."""
    lines = [line.strip() for line in inspect.cleandoc(doc or "").splitlines()]
    return {a for a, b in zip(lines, lines[1:]) if a and _DASHES.fullmatch(b)}


def _parameters(func):
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls")]


def _own_nodes(func_node):
    """The nodes of a function's body, not of the functions and classes nested in it."""
    stack = list(ast.iter_child_nodes(func_node))
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        yield node
        stack.extend(ast.iter_child_nodes(node))


def _gives(func):
    """``(returns, yields)``: whether the source has a ``return <value>`` (not ``None``)
    and whether it has a ``yield``."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    node = tree.body[0]
    returns = yields = False
    for sub in _own_nodes(node):
        if (
            isinstance(sub, ast.Return)
            and sub.value is not None
            and not (isinstance(sub.value, ast.Constant) and sub.value.value is None)
        ):
            returns = True
        elif isinstance(sub, (ast.Yield, ast.YieldFrom)):
            yields = True
    return returns, yields


def _class_init(cls):
    """The ``__init__`` a class takes its parameters from, when the package defines it."""
    for klass in cls.__mro__:
        init = vars(klass).get("__init__")
        if init is not None:
            return init if _in_package(init) else None
    return None


def _members(cls):
    """``(name, function, is_property)`` of the public methods and properties of ``cls``
    and of its bases in the package."""
    seen = set()
    for klass in cls.__mro__:
        if not _in_package(klass):
            continue
        for name, value in vars(klass).items():
            if name.startswith("_") or name in seen:
                continue
            is_property = isinstance(value, property)
            if is_property:
                value = value.fget
            elif isinstance(value, (staticmethod, classmethod)):
                value = value.__func__
            if inspect.isfunction(_unwrap(value)):
                seen.add(name)
                yield name, value, is_property


def _documented(pairs):
    """``(qualified name, object, kind)`` for the functions, classes and their members."""
    out = []
    for qualname, obj in pairs:
        target = _unwrap(obj)
        if inspect.isclass(target):
            out.append((qualname, target, "class"))
            for name, member, is_property in _members(target):
                out.append(
                    (f"{qualname}.{name}", member, "property" if is_property else "function")
                )
        elif inspect.isfunction(target):
            out.append((qualname, obj, "function"))
    return out


def _exported():
    return _documented((name, getattr(core, name)) for name in core.__all__)


def _module_names():
    pairs = []
    for short in DOCUMENTED_MODULES:
        module = importlib.import_module(f"{core.__name__}.{short}")
        for name, obj in vars(module).items():
            target = _unwrap(obj)
            if name.startswith("_") or getattr(target, "__module__", None) != module.__name__:
                continue
            if inspect.isclass(target) or inspect.isfunction(target):
                pairs.append((f"{short}.{name}", obj))
    return _documented(pairs)


def _problems(obj, kind):
    """What the docstring of ``obj`` lacks, as a list of words."""
    doc = obj.__doc__
    if not (doc and doc.strip()):
        return ["docstring"]
    if kind == "property":
        return []
    sections = _sections(doc)
    missing = []
    if kind == "class":
        init = _class_init(obj)
        if init is not None and _parameters(init) and not sections & {"Parameters", "Attributes"}:
            missing.append("Parameters")
        return missing
    func = _unwrap(obj)
    if _parameters(func) and "Parameters" not in sections:
        missing.append("Parameters")
    returns, yields = _gives(func)
    if (returns or yields) and not sections & {"Returns", "Yields"}:
        missing.append("Returns")
    return missing


EXPORTED = _exported()
MODULE_NAMES = _module_names()


def test_the_exports_are_found():
    names = {name for name, _, _ in EXPORTED}
    # functions, a class, a method and a property; a numba function, a functools wrapper
    assert {"make_kernel", "Stepper", "Stepper.step", "State.n", "circulation"} <= names
    assert {"kernels.kernel_w", "forces.particle_gather"} <= {n for n, _, _ in MODULE_NAMES}


@pytest.mark.parametrize(("name", "obj", "kind"), EXPORTED, ids=[n for n, _, _ in EXPORTED])
def test_exported_names_have_numpydoc_sections(name, obj, kind):
    assert _problems(obj, kind) == [], name


@pytest.mark.parametrize(("name", "obj", "kind"), MODULE_NAMES, ids=[n for n, _, _ in MODULE_NAMES])
def test_public_names_of_the_modules_have_numpydoc_sections(name, obj, kind):
    assert _problems(obj, kind) == [], name


def test_the_checks_see_a_missing_section():
    def bare(a):
        """Only a summary."""
        return a

    def generator(a):
        """A summary.

        Parameters
        ----------
        a : int
            A number.
        """
        yield a

    def quiet(a):
        """A summary.

        Parameters
        ----------
        a : int
            A number.
        """
        if a:
            return None

    assert _problems(bare, "function") == ["Parameters", "Returns"]
    assert _problems(generator, "function") == ["Returns"]
    assert _problems(quiet, "function") == []
    assert _problems(lambda: None, "function") == ["docstring"]

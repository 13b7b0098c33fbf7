"""Safe expressions in x and y for initial fields, evaluated over numpy arrays.

An expression is parsed with :mod:`ast` and walked node by node; nothing is passed to
``eval``. Allowed: number literals, the names of :data:`NAMES` (plus the scene's constants),
``+ - * / ** %``, unary minus, comparisons inside ``where``, and calls of the functions in
:data:`FUNCTIONS` with exactly their number of arguments (:data:`ARITY`: numpy's ufuncs take
an output array as a further positional argument, or as ``out=``, so neither is allowed).
Attribute access, subscripts, keywords, lambdas, strings and every other name are refused
with a message that says which. ``x`` and ``y`` are passed read-only: nothing an expression
does can change the coordinates it is evaluated at. Size is bounded before anything is
parsed or evaluated: at most :data:`MAX_LENGTH` characters and :data:`MAX_DEPTH` levels of
nesting (a sum of n terms nests n deep), so no expression can exhaust the stack or the
memory.
"""

import ast
import math
import operator

import numpy as np
from scipy import special

from ..errors import shorten

FUNCTIONS = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "arcsin": np.arcsin,
    "arccos": np.arccos,
    "arctan": np.arctan,
    "arctan2": np.arctan2,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "tanh": np.tanh,
    "exp": np.exp,
    "log": np.log,
    "log10": np.log10,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "hypot": np.hypot,
    "minimum": np.minimum,
    "maximum": np.maximum,
    "where": np.where,
    "floor": np.floor,
    "sign": np.sign,
    # erf for smooth steps and fronts, mod for periodic wrapping (mod(x - x0, Lx))
    "erf": special.erf,
    "mod": np.mod,
}
#: how many arguments each function takes: a ufunc's inputs only (a further positional
#: argument would be its ``out``, an array to write into: the coordinates themselves), and
#: ``where(condition, a, b)``'s three
ARITY = {name: getattr(f, "nin", 3) for name, f in FUNCTIONS.items()}
NAMES = {"pi": math.pi, "e": math.e}
VARIABLES = ("x", "y")
MAX_LENGTH = 10_000
MAX_DEPTH = 400

_BINOPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.Mod: operator.mod,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge}


class ExpressionError(ValueError):
    """A refused or malformed expression; the message says why."""


def constants(given, base):
    """The named numbers of ``given`` (numbers, or constant expressions of ``base`` and of
    the names before them), merged into a copy of ``base``.

    A name that is taken (``x``, ``y``, a function, ``pi``, ``e`` or one of ``base``) is
    refused, as is a value that is not one finite number; the message names the constant.
    """
    out = dict(base)
    for name, value in given.items():
        if name in VARIABLES or name in FUNCTIONS or name in NAMES or name in base:
            raise ExpressionError(
                f"{name!r} is taken (x, y, pi, e, the functions and "
                f"{', '.join(base)} are); choose another name"
            )
        try:
            if isinstance(value, str):
                number = Expression(value, out, variables=()).value()
            else:
                number = float(value)
                if not math.isfinite(number):
                    raise ExpressionError(f"{value!r} is not finite")
        except ExpressionError as exc:
            raise ExpressionError(f"{name}: {exc}") from None
        out[name] = number
    return out


def _depth(root):
    """Nesting depth of an AST, without recursion."""
    deepest, stack = 0, [(root, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _read_only(a):
    """``a`` as a float array that refuses writes (a view: the caller's array, often the
    particles' own coordinates, keeps its flags and is never written)."""
    view = np.asarray(a, float).view()
    view.flags.writeable = False
    return view


class Expression:
    """A parsed, checked expression; call it with arrays ``x, y``.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"1 + 0.1*exp(-((x-Lx/2)**2 + (y-Ly/2)**2)/0.01)"``.
    constants : dict
        Extra names (``Lx``, ``Ly``, ``c0``, ``f0``, ...).
    variables : tuple of str
        The names bound at evaluation; ``()`` for a constant expression (:meth:`value`).
    """

    def __init__(self, text, constants=None, variables=VARIABLES):
        if not isinstance(text, str):
            text = repr(text)
        self.text = text
        self.variables = tuple(variables)
        self.shown = shorten(text)  # how messages quote it
        self.constants = dict(NAMES, **(constants or {}))
        if len(text) > MAX_LENGTH:
            raise ExpressionError(
                f"expression of {len(text)} characters is longer than the "
                f"{MAX_LENGTH} allowed (starts {text[:40]!r})"
            )
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot parse {self.shown}: {exc.msg}") from None
        except (RecursionError, MemoryError):
            raise ExpressionError(
                f"{self.shown} is nested too deeply to parse (at most {MAX_DEPTH} levels)"
            ) from None
        depth = _depth(tree.body)
        if depth > MAX_DEPTH:
            raise ExpressionError(
                f"{self.shown} nests {depth} levels deep, more than the "
                f"{MAX_DEPTH} allowed (a sum of n terms nests n deep)"
            )
        self._check(tree.body)
        self._tree = tree.body

    def _check(self, node):
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"only numbers are allowed as literals in {self.shown}")
        elif isinstance(node, ast.Name):
            if node.id not in self.variables and node.id not in self.constants:
                allowed = ", ".join(list(self.variables) + sorted(self.constants))
                raise ExpressionError(
                    f"unknown name {node.id!r} in {self.shown}; allowed names: {allowed}"
                )
        elif isinstance(node, ast.BinOp):
            if type(node.op) not in _BINOPS:
                raise ExpressionError(
                    f"operator {type(node.op).__name__} is not allowed in {self.shown}"
                )
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.UnaryOp):
            if type(node.op) not in _UNARY:
                raise ExpressionError(
                    f"operator {type(node.op).__name__} is not allowed in {self.shown}"
                )
            self._check(node.operand)
        elif isinstance(node, ast.Compare):
            if len(node.ops) != 1 or type(node.ops[0]) not in _COMPARE:
                raise ExpressionError(
                    f"only single <, <=, >, >= comparisons are allowed in {self.shown}"
                )
            self._check(node.left)
            self._check(node.comparators[0])
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise ExpressionError(
                    f"attribute access and computed calls are not allowed in {self.shown}"
                )
            if node.func.id not in FUNCTIONS:
                raise ExpressionError(
                    f"function {node.func.id!r} is not allowed in "
                    f"{self.shown}; allowed: "
                    f"{', '.join(sorted(FUNCTIONS))}"
                )
            if node.keywords:
                words = ", ".join(f"{k.arg}=" if k.arg else "**" for k in node.keywords)
                raise ExpressionError(
                    f"keyword arguments ({words}) are not allowed in {self.shown}"
                )
            for a in node.args:  # a starred argument is refused here, before it is counted
                self._check(a)
            want = ARITY[node.func.id]
            if len(node.args) != want:
                raise ExpressionError(
                    f"{node.func.id}() takes {want} argument{'s' if want > 1 else ''}, "
                    f"{len(node.args)} given in {self.shown}"
                    + (
                        " (a further argument would be an output array to write into)"
                        if len(node.args) > want
                        else ""
                    )
                )
        elif isinstance(node, ast.Attribute):
            raise ExpressionError(
                f"attribute access ('.{node.attr}') is not allowed in {self.shown}"
            )
        else:
            raise ExpressionError(f"{type(node).__name__} is not allowed in {self.shown}")

    def _eval(self, node, env):
        if isinstance(node, ast.Constant):
            return np.float64(node.value)  # numpy semantics: 1/0 is inf, caught below
        if isinstance(node, ast.Name):
            return env[node.id]
        if isinstance(node, ast.BinOp):
            return _BINOPS[type(node.op)](self._eval(node.left, env), self._eval(node.right, env))
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._eval(node.operand, env))
        if isinstance(node, ast.Compare):
            return _COMPARE[type(node.ops[0])](
                self._eval(node.left, env), self._eval(node.comparators[0], env)
            )
        return FUNCTIONS[node.func.id](*[self._eval(a, env) for a in node.args])

    def _evaluate(self, env):
        with np.errstate(all="ignore"):
            try:
                return self._eval(self._tree, env)
            except (TypeError, ValueError, ArithmeticError) as exc:
                raise ExpressionError(f"cannot evaluate {self.shown}: {exc}") from None

    def value(self):
        """The number a constant expression (``variables=()``) stands for."""
        env = {k: np.float64(v) for k, v in self.constants.items()}
        out = np.asarray(self._evaluate(env), dtype=float)
        if out.shape != () or not np.isfinite(out):
            raise ExpressionError(f"{self.shown} is not one finite number")
        return float(out)

    def __call__(self, x, y):
        env = {k: np.float64(v) for k, v in self.constants.items()}
        env.update(x=_read_only(x), y=_read_only(y))
        out = self._evaluate(env)
        shape = np.broadcast(env["x"], env["y"]).shape
        try:
            out = np.broadcast_to(np.asarray(out, dtype=float), shape)
        except (TypeError, ValueError):
            raise ExpressionError(
                f"{self.shown} does not give one number per point (a "
                "function called with too few arguments?)"
            ) from None
        if not np.all(np.isfinite(out)):
            raise ExpressionError(f"{self.shown} gives non-finite values in the domain")
        return np.array(out)

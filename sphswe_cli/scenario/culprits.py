"""Which key of a scenario made a number overflow, underflow or come out non-finite.

When arithmetic on a scenario's numbers fails (an overflow, a division by an underflowed
zero, an array too large to allocate) the failing line knows only the numbers, not the keys
they came from. :func:`culprits` ranks the numeric keys a computation depends on by how
many orders of magnitude each lies from its default, and :func:`name` writes the most
extreme as ``key=value``: what a message names so that a user can find the value to fix.
"""

import math

from ..errors import shorten
from ..presets import PRESETS
from .schema import Loop, Scenario
from .yaml12 import dotted

#: a value this many orders of magnitude from its default is named on its own; below, the
#: single most extreme key a computation depends on is
EXTREME_ORDERS = 6.0


def numeric_leaves(data, path=()):
    """``{dotted key: number}`` of every int or float (not bool) in nested ``data``."""
    out = {}
    stack = [(data, tuple(path))]
    while stack:
        node, at = stack.pop()
        if isinstance(node, dict):
            stack.extend((v, at + (k,)) for k, v in node.items())
        elif isinstance(node, (list, tuple)):
            stack.extend((v, at + (i,)) for i, v in enumerate(node))
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            out[dotted(at)] = node
    return out


def _defaults(scenario):
    out = numeric_leaves(Scenario().model_dump())
    loop = numeric_leaves(Loop().model_dump())
    for i in range(len(scenario.loops)):
        out.update({f"loops[{i}].{k}": v for k, v in loop.items()})
    module = PRESETS.get(scenario.initial.preset) if scenario.initial.preset else None
    if module is not None:
        out.update(numeric_leaves(getattr(module, "DEFAULTS", {})))
        try:
            out.update(numeric_leaves(module.Params().model_dump(), ("initial", "params")))
        except Exception:  # noqa: BLE001 - a preset without defaults for every parameter
            pass
    return out


def _orders(value, default):
    """How many orders of magnitude ``value`` lies from ``default`` (from 1 where the
    default is 0 or absent); inf for a non-finite value."""
    try:
        v = abs(float(value))
    except OverflowError:  # an integer beyond floating point
        return math.inf
    if not math.isfinite(v):
        return math.inf
    if v == 0.0:
        return 0.0 if not default else 1.0  # a zero where the default is not: suspect
    try:
        d = abs(float(default)) if default else 1.0
    except (TypeError, ValueError, OverflowError):
        d = 1.0
    if not (math.isfinite(d) and d > 0):
        d = 1.0
    return abs(math.log10(v) - math.log10(d))


def _matches(key, prefixes):
    return not prefixes or any(key == p or key.startswith((p + ".", p + "[")) for p in prefixes)


def culprits(scenario, prefixes=(), values=None):
    """The keys under ``prefixes`` (dotted keys or sections; all keys if empty) that may
    have produced a failed number, most extreme first: every key at least
    :data:`EXTREME_ORDERS` orders of magnitude from its default, else the one furthest
    from it (none if every value is its default). ``values`` adds derived ``{key:
    value}`` pairs, e.g. the support in spacings that a default resolved to.

    Returns ``[(key, value), ...]``."""
    leaves = numeric_leaves(scenario.model_dump())
    leaves.update(values or {})
    defaults = _defaults(scenario)
    ranked = sorted(
        ((_orders(v, defaults.get(k)), k, v) for k, v in leaves.items() if _matches(k, prefixes)),
        key=lambda t: -t[0],
    )
    extreme = [(k, v) for o, k, v in ranked if o >= EXTREME_ORDERS]
    if extreme:
        return extreme
    return [(k, v) for o, k, v in ranked[:1] if o > 0]


def show(value):
    """A number as a message writes it."""
    if isinstance(value, float):
        return f"{value:.6g}"
    return shorten(value, 40)


def name(scenario, prefixes=(), values=None, fallback=None):
    """``"key=value, key=value"`` of :func:`culprits`, or ``fallback`` (default: the
    prefixes themselves) when no key stands out."""
    found = culprits(scenario, prefixes, values)
    if found:
        return ", ".join(f"{k}={show(v)}" for k, v in found[:3])
    return fallback if fallback is not None else (", ".join(prefixes) or "the scenario")

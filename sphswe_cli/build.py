"""Plan -> scene: the initial particles, masses, PV labels and loops, built once.

Everything goes through the core's public API (:mod:`sphswe_cli.core`); what can only be
checked once the particles exist (positive depth and masses at the particles, a particle
loop's curve long enough for three particles) is refused here with an
:class:`~.errors.InputError`.
"""

from dataclasses import dataclass

from . import initial, loopbuild
from .errors import InputError


@dataclass
class Scene:
    """The built initial state of a plan."""

    model: object
    state: object
    loops: object  # core.LoopSet or None
    initial: object  # initial.InitialState: masses, depths, the construction's figures


def build(plan, scenario, params):
    """The :class:`Scene` of ``plan`` (made by :func:`~.plan.make_plan` from ``scenario``)."""
    depth, velocity = initial.initial_fields(scenario, params)
    try:
        ini = initial.build_particles(plan, scenario, depth, velocity)
    except initial.InitialStateError as exc:
        msg = str(exc)
        if "depth" in msg and not any(k in msg for k in ("initial.", "particles.")):
            # name what made the depth
            from .plan import _initial_keys

            msg = f"{_initial_keys(scenario)}: {msg}"
        raise InputError(msg) from None
    except ValueError as exc:
        raise InputError(f"cannot build the initial state: {exc}") from None
    loops = loopbuild.build(scenario, ini.state, plan.spacing, velocity)
    return Scene(model=ini.model, state=ini.state, loops=loops, initial=ini)

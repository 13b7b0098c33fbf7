"""Plan -> scene: the initial particles, masses, PV labels and loops, built once.

Everything goes through the core's public API (:mod:`sphswe_cli.core`); what can only be
checked once the particles exist (positive depth and masses at the particles, a particle
loop's curve long enough for three particles) is refused here with an
:class:`~.errors.InputError`.
"""

from dataclasses import dataclass

from . import initial, loopbuild
from .errors import InputError
from .plan import _initial_keys

#: interpolated masses spread wider than this over the lattice masses ``h0 A / N`` are
#: warned about: a lattice jittered by ``j`` spacings has cell areas within a factor
#: ``((1 + 2 j) / (1 - 2 j))^2`` of each other (5.4 at the jitter 0.2), so masses spread
#: past twice that no longer stand for the particles' shares of the fluid: the solve fits
#: the kernel's structure below the spacing
MASS_SPREAD_WARNING = 10.0


@dataclass
class Scene:
    """The built initial state of a plan, and what its building warns of."""

    model: object
    state: object
    loops: object  # core.LoopSet or None
    initial: object  # initial.InitialState: masses, depths, the construction's figures
    warnings: tuple = ()


def _mass_spread(plan, scenario, ini):
    """The warning of interpolated masses spread past :data:`MASS_SPREAD_WARNING`."""
    if plan.masses != "interpolate":
        return ()
    share = ini.state.masses() / (
        ini.depth0 * (scenario.domain.Lx * scenario.domain.Ly / ini.state.n)
    )
    spread = float(share.max() / share.min())
    if not spread > MASS_SPREAD_WARNING:
        return ()
    return (
        f"particles.masses 'interpolate': the masses range from {share.min():.3g} to "
        f"{share.max():.3g} times the lattice masses (depth times area per particle), "
        f"a spread of {spread:.3g}, more than {MASS_SPREAD_WARNING:g}: they fit the "
        "kernel's structure below the spacing (on a jittered lattice, more than its "
        "cells' areas vary); use masses 'lattice', less particles.jitter or a wider "
        "kernel",
    )


def build(plan, scenario, params):
    """The :class:`Scene` of ``plan`` (made by :func:`~.plan.make_plan` from ``scenario``)."""
    depth, velocity = initial.initial_fields(scenario, params)
    try:
        ini = initial.build_particles(plan, scenario, depth, velocity)
    except initial.InitialStateError as exc:
        msg = str(exc)
        if "depth" in msg and not any(k in msg for k in ("initial.", "particles.")):
            # name what made the depth

            msg = f"{_initial_keys(scenario)}: {msg}"
        raise InputError(msg) from None
    except ValueError as exc:
        raise InputError(f"cannot build the initial state: {exc}") from None
    loops = loopbuild.build(scenario, ini.state, plan.spacing, velocity)
    return Scene(
        model=ini.model,
        state=ini.state,
        loops=loops,
        initial=ini,
        warnings=_mass_spread(plan, scenario, ini),
    )

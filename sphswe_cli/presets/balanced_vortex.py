"""A balanced Gaussian vortex: geostrophic, or in exact gradient-wind balance.

``h = H + A exp(-r^2/R^2)``. Geostrophic: ``f0 v = c0 dh/dr``. Gradient wind:
``v^2/r + f0 v = c0 dh/dr``, a steady state of the continuous equations (docs/model.md §6),
solved on its regular branch ``v/r = (-f0 + sign(f0) sqrt(f0^2 + 4 c0 h_r / r)) / 2``
(cyclostrophic ``v/r = sqrt(c0 h_r / r)`` when ``f0 = 0``, which needs a low, ``A < 0``).
"""

import numpy as np
from pydantic import Field

from ..section import Section
from ._common import offset

NAME = "balanced_vortex"
SUMMARY = "Gaussian vortex in geostrophic or exact gradient-wind balance"
DEFAULTS = {"physics": {"f0": 1.0}, "time": {"steps": 400}}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Background depth.")
    amplitude: float = Field(
        -0.1, description="Depth anomaly A at the centre (negative: a low, cyclonic for f0 > 0)."
    )
    radius: float = Field(
        0.1, gt=0, description="e-folding radius R, as a fraction of the shorter box side."
    )
    balance: str = Field("gradient_wind", description="'geostrophic' or 'gradient_wind'.")
    x0: float = Field(0.5, description="Centre x, as a fraction of Lx.")
    y0: float = Field(0.5, description="Centre y, as a fraction of Ly.")


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    c0, f0 = sc.physics.c0, sc.physics.f0
    R = p.radius * min(Lx, Ly)
    if p.balance not in ("geostrophic", "gradient_wind"):
        raise ValueError(
            f"initial.params.balance must be 'geostrophic' or 'gradient_wind', got {p.balance!r}"
        )
    if p.balance == "geostrophic" and f0 == 0:
        raise ValueError("initial.params.balance 'geostrophic' needs physics.f0 != 0")
    if p.balance == "gradient_wind" and f0 == 0 and p.amplitude > 0:
        raise ValueError(
            "initial.params: a cyclostrophic vortex (f0 = 0) must be a low (amplitude < 0)"
        )
    # the largest 4 c0 h_r / r is at the centre: -8 c0 A / R^2
    if p.balance == "gradient_wind" and f0 != 0 and f0 * f0 - 8 * c0 * p.amplitude / R**2 < 0:
        raise ValueError(
            "initial.params: this high is too strong for gradient-wind balance "
            "(f0^2 < 8 c0 amplitude / R^2); weaken it or use a low"
        )

    def depth(x, y):
        dx, dy = offset(x, y, p.x0 * Lx, p.y0 * Ly, Lx, Ly)
        return p.H + p.amplitude * np.exp(-(dx**2 + dy**2) / R**2)

    def velocity(x, y):
        dx, dy = offset(x, y, p.x0 * Lx, p.y0 * Ly, Lx, Ly)
        g = np.exp(-(dx**2 + dy**2) / R**2)
        hr_over_r = -2.0 * p.amplitude * g / R**2
        if p.balance == "geostrophic":
            omega = c0 * hr_over_r / f0
        elif f0 == 0:
            omega = np.sqrt(np.maximum(c0 * hr_over_r, 0.0))
        else:
            omega = 0.5 * (-f0 + np.sign(f0) * np.sqrt(f0 * f0 + 4 * c0 * hr_over_r))
        return -omega * dy, omega * dx

    return depth, velocity


def solution(p, sc):
    """The exact solution at time ``t`` of the gradient-wind vortex: the initial state (a
    steady state of the continuous equations). The geostrophic vortex has none."""
    if p.balance != "gradient_wind":
        raise ValueError(
            "the geostrophic vortex is not a steady state (it adjusts); only "
            "initial.params.balance 'gradient_wind' has an exact solution"
        )
    return lambda t: fields(p, sc)

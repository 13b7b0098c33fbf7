"""A Gaussian bump of depth at rest: the classic dam-break-like release of gravity waves
(and, with rotation, geostrophic adjustment)."""

import numpy as np
from pydantic import Field

from ..section import Section
from ._common import offset

NAME = "gaussian_bump"
SUMMARY = "Gaussian bump of depth at rest (gravity waves; geostrophic adjustment if f0 != 0)"
DEFAULTS = {"time": {"steps": 400}}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Background depth.")
    amplitude: float = Field(
        0.1,
        description="Height of the bump (H + amplitude at the "
        "centre; must keep the depth positive).",
    )
    width: float = Field(
        0.1,
        gt=0,
        description="Standard deviation of the bump, as a fraction of the shorter box side.",
    )
    x0: float = Field(0.5, description="Centre x, as a fraction of Lx.")
    y0: float = Field(0.5, description="Centre y, as a fraction of Ly.")


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    sigma = p.width * min(Lx, Ly)

    def depth(x, y):
        dx, dy = offset(x, y, p.x0 * Lx, p.y0 * Ly, Lx, Ly)
        return p.H + p.amplitude * np.exp(-(dx**2 + dy**2) / (2 * sigma**2))

    def velocity(x, y):
        return np.zeros(np.shape(x)), np.zeros(np.shape(x))

    return depth, velocity

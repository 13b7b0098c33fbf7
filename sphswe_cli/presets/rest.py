"""Fluid at rest on a uniform depth: every force cancels; a test of the lattice itself."""

import numpy as np
from pydantic import Field

from ..section import Section

NAME = "rest"
SUMMARY = "uniform depth H, no flow"
DEFAULTS = {}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Rest depth.")


def fields(p, sc):
    def depth(x, y):
        return np.full(np.shape(x), p.H)

    def velocity(x, y):
        return np.zeros(np.shape(x)), np.zeros(np.shape(x))

    return depth, velocity


def solution(p, sc):
    """The exact solution at time ``t``: the rest state itself."""
    return lambda t: fields(p, sc)

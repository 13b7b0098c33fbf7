"""A periodic double shear layer (two opposed jets) with a seeded perturbation.

``u = U [tanh((y - Ly/4)/d) - tanh((y - 3Ly/4)/d) - 1]``, in geostrophic balance with
``h = H - (f0/c0) U [d log cosh((y-Ly/4)/d) - d log cosh((y-3Ly/4)/d) - y]`` (flat when
``f0 = 0``). The perturbation is a seeded sum of the first few x-modes in ``v``, confined to
the shear layers; it seeds the shear instability whose roll-up separates ``u`` from ``U``.
"""

import math

import numpy as np
from pydantic import Field

from ..section import Section

NAME = "shear_layer"
SUMMARY = "double shear layer / jet, geostrophically balanced, seeded perturbation"
DEFAULTS = {"time": {"steps": 400}}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Mean depth.")
    U: float = Field(0.1, description="Jet speed.")
    thickness: float = Field(0.05, gt=0, description="Shear-layer thickness d, as a "
                             "fraction of Ly.")
    perturbation: float = Field(0.01, ge=0, description="Amplitude of the v perturbation, "
                                "as a fraction of U.")
    modes: int = Field(4, gt=0, description="Number of x-modes in the perturbation.")


def _logcosh(z):
    return np.logaddexp(z, -z) - math.log(2.0)


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    c0, f0 = sc.physics.c0, sc.physics.f0
    d = p.thickness * Ly
    a, b = 0.25 * Ly, 0.75 * Ly
    rng = np.random.default_rng(sc.seed)
    amps = rng.uniform(0.5, 1.0, p.modes)
    phases = rng.uniform(0, 2 * math.pi, p.modes)

    def depth(x, y):
        # the integral of u/U; its mean over the box is its value at Ly/2, -Ly/2
        integral = d * _logcosh((y - a) / d) - d * _logcosh((y - b) / d) - y
        return np.broadcast_to(p.H - f0 / c0 * p.U * (integral + 0.5 * Ly), np.shape(x))

    def velocity(x, y):
        u = np.broadcast_to(p.U * (np.tanh((y - a) / d) - np.tanh((y - b) / d) - 1.0),
                            np.shape(x))
        envelope = np.exp(-(((y - a) / (2 * d)) ** 2)) + np.exp(-(((y - b) / (2 * d)) ** 2))
        wave = sum(A * np.sin(2 * math.pi * (m + 1) * x / Lx + ph)
                   for m, (A, ph) in enumerate(zip(amps, phases)))
        return u, p.perturbation * p.U * envelope * wave / p.modes

    return depth, velocity

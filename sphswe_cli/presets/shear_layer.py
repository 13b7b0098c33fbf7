"""A periodic double shear layer (two opposed jets) with a seeded perturbation.

``u = U [sum_n (tanh((y - Ly/4 - n Ly)/d) - tanh((y - 3Ly/4 - n Ly)/d)) - 1]``, the sum over
periodic images making the profile (and everything below) exactly periodic in y for every
thickness, in geostrophic balance with ``h = H - (f0/c0) U (I(y) + Ly/2)``, ``I`` the
integral of ``u/U`` (built from ``d log cosh``; flat when ``f0 = 0``). The perturbation is a
seeded sum of the first few x-modes in ``v``, confined to the shear layers by a periodic
Gaussian envelope; it seeds the shear instability whose roll-up separates ``u`` from ``U``.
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
    thickness: float = Field(
        0.05,
        gt=0,
        le=1,
        description="Shear-layer thickness d, as a "
        "fraction of Ly (at most 1: beyond it the two layers are one "
        "sinusoid-like profile of vanishing amplitude).",
    )
    perturbation: float = Field(
        0.01, ge=0, description="Amplitude of the v perturbation, as a fraction of U."
    )
    modes: int = Field(4, gt=0, description="Number of x-modes in the perturbation.")


def _logcosh(z):
    return np.logaddexp(z, -z) - math.log(2.0)


def _images(d, Ly):
    """Image offsets n Ly that make a profile of width ``d`` periodic to round-off: the
    terms beyond them are below exp(-40)."""
    k = int(math.ceil(20.0 * d / Ly)) + 1
    return np.arange(-k, k + 1) * Ly


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    c0, f0 = sc.physics.c0, sc.physics.f0
    d = p.thickness * Ly
    a, b = 0.25 * Ly, 0.75 * Ly
    shifts = _images(d, Ly)
    rng = np.random.default_rng(sc.seed)
    amps = rng.uniform(0.5, 1.0, p.modes)
    phases = rng.uniform(0, 2 * math.pi, p.modes)

    def image_sum(f, y):
        y = np.asarray(y, float)
        return sum(f(y - s) for s in shifts)

    def depth(x, y):
        # the integral of u/U, odd about Ly/2 (where it is -Ly/2), so its box mean is -Ly/2
        integral = image_sum(lambda z: d * _logcosh((z - a) / d) - d * _logcosh((z - b) / d), y) - y
        return np.broadcast_to(p.H - f0 / c0 * p.U * (integral + 0.5 * Ly), np.shape(x))

    def velocity(x, y):
        jets = image_sum(lambda z: np.tanh((z - a) / d) - np.tanh((z - b) / d), y)
        u = np.broadcast_to(p.U * (jets - 1.0), np.shape(x))
        envelope = image_sum(
            lambda z: np.exp(-(((z - a) / (2 * d)) ** 2)) + np.exp(-(((z - b) / (2 * d)) ** 2)), y
        )
        wave = sum(
            A * np.sin(2 * math.pi * (m + 1) * x / Lx + ph)
            for m, (A, ph) in enumerate(zip(amps, phases))
        )
        return u, p.perturbation * p.U * envelope * wave / p.modes

    return depth, velocity

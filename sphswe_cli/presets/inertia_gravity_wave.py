"""A linear inertia-gravity wave with its polarisation velocity.

``h = H + A cos(k.x)``, ``u_par = (omega A / (H |k|)) cos(k.x)``,
``u_perp = (f0 A / (H |k|)) sin(k.x)`` (along and across ``k``), with the continuum
frequency ``omega^2 = f0^2 + c0 H |k|^2``: a wave travelling along ``k``. (The SPH frequency
carries the kernel's transform, docs/model.md §8; the mismatch is what a run measures.)
"""

import math

import numpy as np
from pydantic import Field

from ..section import Section

NAME = "inertia_gravity_wave"
SUMMARY = "linear inertia-gravity wave travelling along (mode_x, mode_y), with polarisation"
DEFAULTS = {"physics": {"f0": 1.0}, "time": {"steps": 400}}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Rest depth.")
    amplitude: float = Field(0.01, description="Depth amplitude A (small: linear).")
    mode_x: int = Field(1, description="Wave number along x, in periods per Lx.")
    mode_y: int = Field(0, description="Wave number along y, in periods per Ly.")


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    c0, f0 = sc.physics.c0, sc.physics.f0
    kx, ky = 2 * math.pi * p.mode_x / Lx, 2 * math.pi * p.mode_y / Ly
    k = math.hypot(kx, ky)
    if k == 0:
        raise ValueError("initial.params: mode_x and mode_y cannot both be 0")
    omega = math.sqrt(f0 * f0 + c0 * p.H * k * k)
    ex, ey = kx / k, ky / k

    def depth(x, y):
        return p.H + p.amplitude * np.cos(kx * x + ky * y)

    def velocity(x, y):
        ph = kx * x + ky * y
        along = omega * p.amplitude / (p.H * k) * np.cos(ph)
        across = f0 * p.amplitude / (p.H * k) * np.sin(ph)
        # across is along the left normal (-ey, ex)
        return along * ex - across * ey, along * ey + across * ex

    return depth, velocity


def solution(p, sc):
    """The linear solution at time ``t``: the initial wave with phase ``k.x - omega t``
    (exact in the small-amplitude limit of the continuous equations)."""
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    kx, ky = 2 * math.pi * p.mode_x / Lx, 2 * math.pi * p.mode_y / Ly
    omega = math.sqrt(sc.physics.f0**2 + sc.physics.c0 * p.H * (kx * kx + ky * ky))
    depth0, velocity0 = fields(p, sc)

    def at(t):
        # the wave travels along k: shift the initial fields by omega t / |k| along it
        k2 = kx * kx + ky * ky
        sx, sy = omega * t * kx / k2, omega * t * ky / k2
        return (lambda x, y: depth0(x - sx, y - sy), lambda x, y: velocity0(x - sx, y - sy))

    return at

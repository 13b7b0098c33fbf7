"""A random smooth flow in geostrophic balance (seeded).

A streamfunction ``psi`` of random Fourier modes with wave numbers in ``[k_min, k_max]``
(in periods per box) and amplitudes falling as ``|k|^-slope``, scaled to the requested rms
speed: ``u = -psi_y, v = psi_x`` and ``h = H + (f0/c0) psi`` (flat when ``f0 = 0``).
"""

import math

import numpy as np
from pydantic import Field

from ..section import Section

NAME = "random_balanced"
SUMMARY = "random smooth balanced flow (seeded Fourier modes)"
DEFAULTS = {"physics": {"f0": 1.0}, "time": {"steps": 400}}


class Params(Section):
    H: float = Field(1.0, gt=0, description="Mean depth.")
    rms_speed: float = Field(0.05, ge=0, description="Root-mean-square speed of the flow.")
    # at most 256 periods a box: the plan samples the fields on a 512 x 512 grid, which
    # resolves no more (and a huge k_max would enumerate its modes without end)
    k_min: int = Field(
        1, gt=0, le=256, description="Smallest wave number (periods per box, at most 256)."
    )
    k_max: int = Field(
        4,
        gt=0,
        le=256,
        description="Largest wave number (periods per box, "
        "at most 256: the finest the plan's sampling grid resolves).",
    )
    slope: float = Field(1.5, description="Amplitudes fall as |k|^-slope.")


def fields(p, sc):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    c0, f0 = sc.physics.c0, sc.physics.f0
    if p.k_max < p.k_min:
        raise ValueError("initial.params.k_max must be at least k_min")
    rng = np.random.default_rng(sc.seed)
    modes = [
        (m, n)
        for m in range(-p.k_max, p.k_max + 1)
        for n in range(0, p.k_max + 1)
        if p.k_min <= math.hypot(m, n) <= p.k_max and (n > 0 or m > 0)
    ]
    kx = np.array([2 * math.pi * m / Lx for m, _ in modes])
    ky = np.array([2 * math.pi * n / Ly for _, n in modes])
    kk = np.hypot(kx, ky)
    amp = rng.standard_normal(len(modes)) * kk ** (-p.slope)
    phase = rng.uniform(0, 2 * math.pi, len(modes))
    # rms of u over the box: sqrt(sum amp^2 k^2 / 2)
    norm = math.sqrt(0.5 * float(np.sum(amp**2 * kk**2)))
    amp = amp * (p.rms_speed / norm if norm > 0 else 0.0)

    def _sum(x, y, weights, trig):
        x = np.asarray(x)[..., None]
        y = np.asarray(y)[..., None]
        return np.sum(weights * trig(kx * x + ky * y + phase), axis=-1)

    def depth(x, y):
        return p.H + f0 / c0 * _sum(x, y, amp, np.cos)

    def velocity(x, y):
        # psi = sum a cos(th): psi_x = -sum a kx sin(th), psi_y = -sum a ky sin(th)
        return _sum(x, y, amp * ky, np.sin), -_sum(x, y, amp * kx, np.sin)

    return depth, velocity

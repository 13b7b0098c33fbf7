"""Named initial states, one small module each.

A preset module defines ``NAME``, ``SUMMARY`` (one line), ``Params`` (a schema section of
its parameters, each documented), ``DEFAULTS`` (scenario values the preset suggests, layered
between the built-in defaults and the file) and ``fields(params, scenario)``, which returns
the initial depth ``h0(x, y)`` and velocity ``(u0, v0)(x, y)`` as functions of arrays.
"""

from . import (
    balanced_vortex,
    gaussian_bump,
    inertia_gravity_wave,
    random_balanced,
    rest,
    shear_layer,
)

PRESETS = {
    m.NAME: m
    for m in (
        rest,
        gaussian_bump,
        inertia_gravity_wave,
        balanced_vortex,
        shear_layer,
        random_balanced,
    )
}

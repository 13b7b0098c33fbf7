"""Helpers shared by the presets."""

import numpy as np


def offset(x, y, cx, cy, Lx, Ly):
    """Minimum-image offsets of (x, y) from the centre (cx, cy) in the periodic box."""
    dx = x - cx
    dy = y - cy
    return dx - Lx * np.round(dx / Lx), dy - Ly * np.round(dy / Ly)


def curl(velocity, x, y, step):
    """``dv/dx - du/dy`` of a velocity function ``(u, v) = velocity(x, y)`` by central
    differences of half-width ``step`` (relative error about 1e-10 at 1e-5 of the box)."""
    _, v_right = velocity(x + step, y)
    _, v_left = velocity(x - step, y)
    u_up, _ = velocity(x, y + step)
    u_down, _ = velocity(x, y - step)
    return (v_right - v_left - u_up + u_down) / (2.0 * step)

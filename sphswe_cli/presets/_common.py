"""Helpers shared by the presets."""

import numpy as np


def offset(x, y, cx, cy, Lx, Ly):
    """Minimum-image offsets of (x, y) from the centre (cx, cy) in the periodic box."""
    dx = x - cx
    dy = y - cy
    return dx - Lx * np.round(dx / Lx), dy - Ly * np.round(dy / Ly)

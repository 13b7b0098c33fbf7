"""Regular particle lattices on the periodic box.

Both lattices tile the box exactly, so the periodic images continue the lattice. The
hexagonal lattice has rows spaced ``dy = Ly/ny`` with odd rows shifted by ``dx/2``; it is
regular (equilateral) when ``Ly/ny = (sqrt(3)/2) Lx/nx`` (see :func:`hex_box`), and needs an
even ``ny`` to be periodic.
"""

import math

import numpy as np


def square_lattice(nx, ny, Lx, Ly):
    """``nx * ny`` points at cell centres, shape (N, 2)."""
    dx, dy = Lx / nx, Ly / ny
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dy)
    return np.column_stack([gx.ravel(), gy.ravel()])


def hex_lattice(nx, ny, Lx, Ly):
    """``nx * ny`` points of a (possibly stretched) hexagonal lattice, shape (N, 2)."""
    if ny % 2:
        raise ValueError(f"a periodic hexagonal lattice needs an even number of rows, got {ny}")
    dx, dy = Lx / nx, Ly / ny
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    x = (i + 0.25 + 0.5 * (j % 2)) * dx
    y = (j + 0.5) * dy
    return np.column_stack([x.ravel(), y.ravel()])


def hex_box(nx, ny, spacing):
    """Box ``(Lx, Ly)`` for a regular hexagonal lattice of ``nx x ny`` and nearest distance
    ``spacing``."""
    return nx * spacing, ny * spacing * math.sqrt(3.0) / 2.0


def lattice_vectors(kind, Lx, Ly, nx, ny):
    """Primitive vectors ``(a1, a2)`` of the lattice that :func:`square_lattice` or
    :func:`hex_lattice` builds."""
    dx, dy = Lx / nx, Ly / ny
    if kind == "square":
        return np.array([dx, 0.0]), np.array([0.0, dy])
    if kind == "hex":
        return np.array([dx, 0.0]), np.array([0.5 * dx, dy])
    raise ValueError(f"unknown lattice {kind!r}; choose 'square' or 'hex'")


def mean_spacing(n, Lx, Ly):
    """``sqrt(area / n)``, the mean interparticle spacing."""
    return math.sqrt(Lx * Ly / n)

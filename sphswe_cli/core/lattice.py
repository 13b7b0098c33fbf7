"""Regular particle lattices on the periodic box.

Both lattices tile the box exactly, so the periodic images continue the lattice. The
hexagonal lattice has rows spaced ``dy = Ly/ny`` with odd rows shifted by ``dx/2``; it is
regular (equilateral) when ``Ly/ny = (sqrt(3)/2) Lx/nx`` (see :func:`hex_box`), and needs an
even ``ny`` to be periodic.
"""

import math

import numpy as np


def square_lattice(nx, ny, Lx, Ly):
    """``nx * ny`` points at cell centres, shape (N, 2).

    Parameters
    ----------
    nx, ny : int
        Points along x and y.
    Lx, Ly : float
        Sides of the periodic box.

    Returns
    -------
    ndarray
        (nx * ny, 2) float64 positions, x varying fastest.
    """
    dx, dy = Lx / nx, Ly / ny
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dy)
    return np.column_stack([gx.ravel(), gy.ravel()])


def hex_lattice(nx, ny, Lx, Ly):
    """``nx * ny`` points of a (possibly stretched) hexagonal lattice, shape (N, 2).

    Parameters
    ----------
    nx, ny : int
        Points per row and rows (``ny`` even).
    Lx, Ly : float
        Sides of the periodic box.

    Returns
    -------
    ndarray
        (nx * ny, 2) float64 positions, row by row.

    Raises
    ------
    ValueError
        For an odd ``ny``.
    """
    if ny % 2:
        raise ValueError(f"a periodic hexagonal lattice needs an even number of rows, got {ny}")
    dx, dy = Lx / nx, Ly / ny
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    x = (i + 0.25 + 0.5 * (j % 2)) * dx
    y = (j + 0.5) * dy
    return np.column_stack([x.ravel(), y.ravel()])


def hex_box(nx, ny, spacing):
    """Box ``(Lx, Ly)`` for a regular hexagonal lattice of ``nx x ny`` and nearest distance
    ``spacing``.

    Parameters
    ----------
    nx, ny : int
        Points per row and rows.
    spacing : float
        The nearest-neighbour distance.

    Returns
    -------
    Lx, Ly : float
        ``nx * spacing`` and ``ny * spacing * sqrt(3) / 2``.
    """
    return nx * spacing, ny * spacing * math.sqrt(3.0) / 2.0


def lattice_vectors(kind, Lx, Ly, nx, ny):
    """Primitive vectors ``(a1, a2)`` of the lattice that :func:`square_lattice` or
    :func:`hex_lattice` builds.

    Parameters
    ----------
    kind : {"square", "hex"}
        The lattice.
    Lx, Ly : float
        Sides of the periodic box.
    nx, ny : int
        Points along x and y (per row and rows).

    Returns
    -------
    a1, a2 : ndarray
        (2,) float64 each.

    Raises
    ------
    ValueError
        For an unknown ``kind``.
    """
    dx, dy = Lx / nx, Ly / ny
    if kind == "square":
        return np.array([dx, 0.0]), np.array([0.0, dy])
    if kind == "hex":
        return np.array([dx, 0.0]), np.array([0.5 * dx, dy])
    raise ValueError(f"unknown lattice {kind!r}; choose 'square' or 'hex'")


def mean_spacing(n, Lx, Ly):
    """``sqrt(area / n)``, the mean interparticle spacing.

    Parameters
    ----------
    n : int
        The number of particles.
    Lx, Ly : float
        Sides of the periodic box.

    Returns
    -------
    float
        The spacing, in box units.
    """
    return math.sqrt(Lx * Ly / n)


def equal_masses(mass):
    """Whether every particle has the same mass (then (3.7) is (3.6), and the number
    density is the depth over the mass).

    Parameters
    ----------
    mass : ndarray
        The particles' masses.

    Returns
    -------
    bool
        True for a non-empty array of one value.
    """
    return bool(mass.size) and bool(mass.min() == mass.max())

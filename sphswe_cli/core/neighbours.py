"""Cell-list neighbour search on the doubly periodic rectangle ``[0,Lx) x [0,Ly)``.

Every force evaluation rebuilds the list by a stable counting sort of the particles into
square-ish cells no smaller than the support ``s``, then copies positions and masses into
cell order (``xs, ys, ms``), so that the gather loops of :mod:`.forces` read neighbours from
contiguous memory. Pairs are found through the 3x3 block of cells around a particle's own
cell; with fewer than three cells along a side the block is cut to the distinct cells, so no
pair is visited twice. Distances use the minimum image, which is unique because the support
is below half the shorter side (checked by :func:`check_support`).

The particle arrays themselves are permuted into cell order every few steps by
:func:`reorder` (the caller keeps an identity array), which keeps the gathers cache-friendly
without paying a full permutation every step.
"""

import math

import numba as nb
import numpy as np


def check_support(support, Lx, Ly):
    """Raise ``ValueError`` unless ``0 < support < min(Lx, Ly)/2``."""
    if not (support > 0.0):
        raise ValueError(f"kernel support must be positive, got {support!r}")
    half = 0.5 * min(Lx, Ly)
    if not support < half:
        raise ValueError(
            f"kernel support {support:g} must be below half the shorter box side ({half:g}): "
            "the minimum image would no longer be unique"
        )


def grid_shape(support, Lx, Ly):
    """Number of cells along x and y: as many as fit with cell sides >= ``support``."""
    check_support(support, Lx, Ly)
    return max(1, int(math.floor(Lx / support))), max(1, int(math.floor(Ly / support)))


@nb.njit(cache=True, parallel=True)
def _cell_ids(x, y, Lx, Ly, ncx, ncy, cell_of):
    fx = ncx / Lx
    fy = ncy / Ly
    for i in nb.prange(x.size):
        cx = int(x[i] * fx)
        cy = int(y[i] * fy)
        # positions are wrapped into [0, L); rounding may still land on the upper edge
        if cx >= ncx:
            cx = ncx - 1
        elif cx < 0:
            cx = 0
        if cy >= ncy:
            cy = ncy - 1
        elif cy < 0:
            cy = 0
        cell_of[i] = cy * ncx + cx


@nb.njit(cache=True)
def _counting_sort(cell_of, cell_start, order):
    ncell = cell_start.size - 1
    for c in range(ncell + 1):
        cell_start[c] = 0
    for i in range(cell_of.size):
        cell_start[cell_of[i] + 1] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    # stable fill: within a cell, particles keep their storage order (deterministic sums)
    fill = cell_start[:-1].copy()
    for i in range(cell_of.size):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1


@nb.njit(cache=True, parallel=True)
def _gather_sorted(order, x, y, m, xs, ys, ms):
    for k in nb.prange(order.size):
        i = order[k]
        xs[k] = x[i]
        ys[k] = y[i]
        ms[k] = m[i]


class CellList:
    """Preallocated cell list for ``n`` particles with support ``support``.

    After :meth:`build`, ``cell_start[c]:cell_start[c+1]`` indexes the particles of cell
    ``c`` in the sorted copies ``xs, ys, ms``; ``order[k]`` is the storage index of sorted
    slot ``k``; ``cell_of[i]`` is the cell of storage index ``i``.
    """

    def __init__(self, n, support, Lx, Ly):
        self.support = float(support)
        self.Lx = float(Lx)
        self.Ly = float(Ly)
        self.ncx, self.ncy = grid_shape(support, Lx, Ly)
        self.cell_of = np.empty(n, dtype=np.int64)
        self.order = np.empty(n, dtype=np.int64)
        self.cell_start = np.empty(self.ncx * self.ncy + 1, dtype=np.int64)
        self.xs = np.empty(n)
        self.ys = np.empty(n)
        self.ms = np.empty(n)

    def build(self, x, y, mass):
        """Sort the particles into cells and fill the sorted copies."""
        _cell_ids(x, y, self.Lx, self.Ly, self.ncx, self.ncy, self.cell_of)
        _counting_sort(self.cell_of, self.cell_start, self.order)
        _gather_sorted(self.order, x, y, mass, self.xs, self.ys, self.ms)

    def args(self):
        """The arrays and sizes the gather loops take, in their order."""
        return (self.xs, self.ys, self.ms, self.cell_of, self.cell_start,
                self.ncx, self.ncy, self.Lx, self.Ly)


@nb.njit(cache=True, parallel=True)
def _permute_into(order, src, dst):
    for k in nb.prange(order.size):
        dst[k] = src[order[k]]


def reorder(order, arrays):
    """Return copies of ``arrays`` permuted into cell order (``new[k] = old[order[k]]``)."""
    out = []
    for a in arrays:
        b = np.empty_like(a)
        _permute_into(order, a, b)
        out.append(b)
    return out


@nb.njit(cache=True, inline="always")
def stencil(nc):
    """First offset and number of distinct neighbour cells along a side of ``nc`` cells."""
    if nc >= 3:
        return -1, 3
    return 0, nc


@nb.njit(cache=True, inline="always")
def min_image(d, L, half):
    """Minimum-image separation for ``|d| < L``."""
    if d > half:
        return d - L
    if d < -half:
        return d + L
    return d

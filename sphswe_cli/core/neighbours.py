"""Cell-list neighbour search on the doubly periodic rectangle ``[0,Lx) x [0,Ly)``.

Every force evaluation rebuilds the list by a stable counting sort of the particles into
cells, then copies positions and masses into cell order (``xs, ys, ms``), so that the gather
loops of :mod:`.forces` read neighbours from contiguous memory.

Along each side the cells are at least ``s/reach`` wide and a particle's neighbours lie in the
``2 reach + 1`` cells around its own: ``reach = 2``, cells of about ``s/2`` and a 5x5 block
that covers 6.25 s^2 instead of the 9 s^2 of a 3x3 block of s-cells. In a row the block's
cells are adjacent in memory, so a row is one contiguous range (two where it wraps round the
box). A periodic image is then a fixed shift of the whole range, added once per range, not
tested per pair. A side too short for
five cells of width ``s/2`` gets a single cell and the minimum image per pair, which is unique
because the support is below half the shorter side (checked by :func:`check_support`).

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


def axis_cells(support, L):
    """``(cells, reach)`` along a side of length ``L``; ``reach = 0``: one cell, minimum image.

    Since ``support < L/2`` there are always at least four half-support cells; five are needed
    for the block of a particle to hold distinct cells.
    """
    n = int(math.floor(2.0 * L / support))
    return (n, 2) if n >= 5 else (1, 0)


def grid_shape(support, Lx, Ly):
    """``(ncx, ncy, reach_x, reach_y)`` of the cell grid for this support and box."""
    check_support(support, Lx, Ly)
    (ncx, rx), (ncy, ry) = axis_cells(support, Lx), axis_cells(support, Ly)
    return ncx, ncy, rx, ry


@nb.njit(cache=True, parallel=True)
def _cell_ids(x, y, Lx, Ly, ncx, ncy, cell_x, cell_y, cell_of):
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
        cell_x[i] = cx
        cell_y[i] = cy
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
    # stable fill: within a cell, particles keep their storage order (deterministic sums).
    # Filling advances cell_start[c] to the start of cell c+1; shifting back restores it
    # without a scratch copy.
    for i in range(cell_of.size):
        c = cell_of[i]
        order[cell_start[c]] = i
        cell_start[c] += 1
    for c in range(ncell, 0, -1):
        cell_start[c] = cell_start[c - 1]
    cell_start[0] = 0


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
    slot ``k``; ``cell_of[i]`` is the cell of storage index ``i`` and ``cell_x[i], cell_y[i]``
    its coordinates (kept as well: dividing the index back into them in every gather cost
    4.5% of the force evaluation).
    """

    def __init__(self, n, support, Lx, Ly):
        self.support = float(support)
        self.Lx = float(Lx)
        self.Ly = float(Ly)
        self.ncx, self.ncy, self.rx, self.ry = grid_shape(support, Lx, Ly)
        self.cell_x = np.empty(n, dtype=np.int32)
        self.cell_y = np.empty(n, dtype=np.int32)
        self.cell_of = np.empty(n, dtype=np.int64)
        self.order = np.empty(n, dtype=np.int64)
        self.cell_start = np.empty(self.ncx * self.ncy + 1, dtype=np.int64)
        self.xs = np.empty(n)
        self.ys = np.empty(n)
        self.ms = np.empty(n)

    def build(self, x, y, mass):
        """Sort the particles into cells and fill the sorted copies."""
        _cell_ids(x, y, self.Lx, self.Ly, self.ncx, self.ncy, self.cell_x, self.cell_y,
                  self.cell_of)
        _counting_sort(self.cell_of, self.cell_start, self.order)
        _gather_sorted(self.order, x, y, mass, self.xs, self.ys, self.ms)

    def args(self):
        """The arrays and sizes the gather loops take, in their order."""
        return (self.xs, self.ys, self.ms, self.cell_x, self.cell_y, self.cell_start,
                self.ncx, self.ncy, self.rx, self.ry, self.Lx, self.Ly)


@nb.njit(cache=True, parallel=True)
def _permute_into(order, src, dst):
    for k in nb.prange(order.size):
        dst[k] = src[order[k]]


def reorder(order, arrays):
    """Permute each of ``arrays`` in place into cell order (``new[k] = old[order[k]]``).

    One scratch buffer serves all arrays (8-byte items), so reordering costs 8 bytes per
    particle of extra memory, not a copy of the whole state.
    """
    scratch = np.empty(order.size)
    for a in arrays:
        if a.dtype.itemsize != 8:
            raise TypeError("reorder expects arrays of 8-byte items")
        buf = scratch.view(a.dtype)
        _permute_into(order, a, buf)
        a[:] = buf


@nb.njit(cache=True, inline="always")
def stencil_row(cy, a, ry, ncy, Ly):
    """Row ``a`` of the block around cell row ``cy``: its index and the y-shift of its image."""
    jy = cy - ry + a
    if jy < 0:
        return jy + ncy, Ly
    if jy >= ncy:
        return jy - ncy, -Ly
    return jy, 0.0


@nb.njit(cache=True, inline="always")
def row_pieces(cx, rx, ncx):
    """Number of contiguous pieces (1, or 2 where the block wraps) of a row of the block."""
    if cx - rx < 0 or cx + rx >= ncx:
        return 2
    return 1


@nb.njit(cache=True, inline="always")
def row_piece(cell_start, row0, cx, rx, ncx, Lx, p):
    """Piece ``p`` of the block's row starting at cell ``row0``: ``(lo, hi, x-shift)``."""
    lo = cx - rx
    hi = cx + rx
    if lo < 0:
        if p == 0:
            return cell_start[row0 + lo + ncx], cell_start[row0 + ncx], Lx
        return cell_start[row0], cell_start[row0 + hi + 1], 0.0
    if hi >= ncx:
        if p == 0:
            return cell_start[row0 + lo], cell_start[row0 + ncx], 0.0
        return cell_start[row0], cell_start[row0 + hi - ncx + 1], -Lx
    return cell_start[row0 + lo], cell_start[row0 + hi + 1], 0.0


@nb.njit(cache=True, inline="always")
def min_image(d, L, half):
    """Minimum-image separation for ``|d| < L``."""
    if d > half:
        return d - L
    if d < -half:
        return d + L
    return d

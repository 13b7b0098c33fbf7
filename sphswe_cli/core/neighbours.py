"""Cell-list neighbour search on the doubly periodic rectangle ``[0,Lx) x [0,Ly)``.

Every force evaluation rebuilds the list by a stable counting sort of the particles into
cells (parallel over chunks of particles, and still stable), then copies positions and
masses into cell order (``xs, ys, ms``).

The cells are at least the kernel's support ``s`` wide, so a particle's neighbours lie in
the 3x3 block of cells around its own. The gathers of :mod:`.forces` copy a cell's block
once into a contiguous buffer, each candidate with the periodic shift of its image, and run
every particle of the cell over that buffer in one branch-free loop (about 2.9 candidates per
neighbour, but the loop vectorises). A side of fewer than three cells lists a cell twice or
three times in a block, with different shifts: at most one image of a particle lies within
the support, because the support is below half the shorter side (:func:`check_support`),
so no minimum image is ever taken.

The particle arrays themselves are permuted into cell order every few steps by
:func:`reorder` (the caller keeps an identity array), which keeps the gathers cache-friendly
without paying a full permutation every step.
"""

import math

import numba as nb
import numpy as np


def check_support(support, Lx, Ly):
    """Raise ``ValueError`` unless ``0 < support < min(Lx, Ly)/2``.

    Parameters
    ----------
    support : float
        The kernel's support (cut-off) radius, in box units.
    Lx, Ly : float
        Sides of the periodic box.

    Raises
    ------
    ValueError
        When the support is not positive or not below half the shorter side.
    """
    if not (support > 0.0):
        raise ValueError(f"kernel support must be positive, got {support!r}")
    half = 0.5 * min(Lx, Ly)
    if not support < half:
        raise ValueError(
            f"kernel support {support:g} must be below half the shorter box side ({half:g}): "
            "the minimum image would no longer be unique"
        )


def axis_cells(support, L):
    """Cells along a side of length ``L``: as many as fit with a width of at least
    ``support`` (at least 2, since ``support < L/2``).

    Parameters
    ----------
    support : float
        The kernel's support radius, the least width of a cell.
    L : float
        The side's length, in the support's units.

    Returns
    -------
    int
        ``floor(L / support)``, at least 1.
    """
    return max(1, int(math.floor(L / support)))


def grid_shape(support, Lx, Ly):
    """``(ncx, ncy)`` of the cell grid for this support and box.

    Parameters
    ----------
    support : float
        The kernel's support radius.
    Lx, Ly : float
        Sides of the periodic box.

    Returns
    -------
    ncx, ncy : int
        Cells along x and y (:func:`axis_cells`).

    Raises
    ------
    ValueError
        From :func:`check_support`, when the support is out of range.
    """
    check_support(support, Lx, Ly)
    return axis_cells(support, Lx), axis_cells(support, Ly)


@nb.njit(cache=True, inline="always")
def _index(v, n):
    """``int(v)`` clamped to ``[0, n)``: positions are wrapped into ``[0, L)``, but rounding
    may land on the upper edge; a non-finite one (a run about to stop) goes to an edge cell,
    never to the undefined integer of a converted NaN or infinity."""
    if v >= 0.0 and v < n:
        return int(v)
    return n - 1 if v >= n else 0


@nb.njit(cache=True, inline="always")
def cell_index(x, y, fx, fy, ncx, ncy):
    """The cell of a position folded into the box, ``fx = ncx / Lx``, ``fy = ncy / Ly``.

    Parameters
    ----------
    x, y : float
        A position in ``[0, Lx) x [0, Ly)`` (out of range or non-finite: an edge cell).
    fx, fy : float
        ``ncx / Lx`` and ``ncy / Ly``, cells per unit length.
    ncx, ncy : int
        Cells along x and y.

    Returns
    -------
    int
        The row-major cell index ``cy * ncx + cx``, in ``[0, ncx * ncy)``.
    """
    return _index(y * fy, ncy) * ncx + _index(x * fx, ncx)


@nb.njit(cache=True, parallel=True)
def _cell_ids(x, y, Lx, Ly, ncx, ncy, cell_of):
    fx = ncx / Lx
    fy = ncy / Ly
    for i in nb.prange(x.size):
        cell_of[i] = cell_index(x[i], y[i], fx, fy, ncx, ncy)


@nb.njit(cache=True, parallel=True)
def _counting_sort(cell_of, cell_start, order, hist, x, y, m, xs, ys, ms):
    """Stable counting sort by cell, parallel over ``hist.shape[0]`` chunks of particles:
    each chunk counts its cells, the prefix sums give every (cell, chunk) its slots in chunk
    order, and each chunk fills its own, copying positions and masses into cell order as it
    goes (``xs, ys, ms``). Within a cell, particles keep their storage order (deterministic
    sums) whatever the number of chunks."""
    n = cell_of.size
    ncell = cell_start.size - 1
    nchunk = hist.shape[0]
    per = (n + nchunk - 1) // nchunk
    for t in nb.prange(nchunk):
        for c in range(ncell):
            hist[t, c] = 0
        for i in range(t * per, min(n, (t + 1) * per)):
            hist[t, cell_of[i]] += 1
    run = 0
    for c in range(ncell):
        cell_start[c] = run
        for t in range(nchunk):
            count = hist[t, c]
            hist[t, c] = run
            run += count
    cell_start[ncell] = run
    for t in nb.prange(nchunk):
        for i in range(t * per, min(n, (t + 1) * per)):
            c = cell_of[i]
            k = hist[t, c]
            order[k] = i
            xs[k] = x[i]
            ys[k] = y[i]
            ms[k] = m[i]
            hist[t, c] = k + 1


class CellList:
    """Preallocated cell list for ``n`` particles with support ``support``; the sorted
    copies are of the particles' ``precision`` ("float64" or "float32").

    After :meth:`build`, ``cell_start[c]:cell_start[c+1]`` indexes the particles of cell
    ``c`` (row-major, ``c = cy * ncx + cx``) in the sorted copies ``xs, ys, ms``;
    ``order[k]`` is the storage index of sorted slot ``k``; ``cell_of[i]`` is the cell of
    storage index ``i``.

    Parameters
    ----------
    n : int
        The number of particles.
    support : float
        The kernel's support radius (cells are at least this wide; :func:`check_support`).
    Lx, Ly : float
        Sides of the periodic box.
    precision : {"float64", "float32"}
        The float type of the sorted copies ``xs, ys, ms``.
    """

    #: chunks of the parallel counting sort: enough for the threads of this machine, and
    #: few enough that each chunk's histogram of the cells stays small beside the particles
    CHUNKS = 8

    def __init__(self, n, support, Lx, Ly, precision="float64"):
        self.precision = precision
        self.support = float(support)
        self.Lx = float(Lx)
        self.Ly = float(Ly)
        self.ncx, self.ncy = grid_shape(support, Lx, Ly)
        chunks = max(1, min(self.CHUNKS, n // max(1, self.ncx * self.ncy)))
        self.hist = np.empty((chunks, self.ncx * self.ncy), dtype=np.int64)
        self.cell_of = np.empty(n, dtype=np.int64)
        self.order = np.empty(n, dtype=np.int64)
        self.cell_start = np.empty(self.ncx * self.ncy + 1, dtype=np.int64)
        self.xs = np.empty(n, precision)
        self.ys = np.empty(n, precision)
        self.ms = np.empty(n, precision)

    def build(self, x, y, mass, ids_ready=False):
        """Sort the particles into cells and fill the sorted copies; ``ids_ready``: the
        drift has already written :attr:`cell_of` (:func:`.flows.drift`).

        Parameters
        ----------
        x, y : ndarray
            Positions folded into the box, (n,), in storage order.
        mass : ndarray
            Masses, (n,), in storage order, of the list's precision.
        ids_ready : bool
            Whether :attr:`cell_of` already holds the cells of ``x, y``.
        """
        if not ids_ready:
            _cell_ids(x, y, self.Lx, self.Ly, self.ncx, self.ncy, self.cell_of)
        _counting_sort(
            self.cell_of,
            self.cell_start,
            self.order,
            self.hist,
            x,
            y,
            mass,
            self.xs,
            self.ys,
            self.ms,
        )

    def args(self):
        """The arrays and sizes the gather loops take, in their order.

        Returns
        -------
        tuple
            ``(xs, ys, ms, order, cell_start, ncx, ncy, Lx, Ly)``: the sorted copies (n,) of the
            list's precision, ``order`` (n,) int64, ``cell_start`` (ncx * ncy + 1,) int64, the
            grid's shape and the box's sides.
        """
        return (
            self.xs,
            self.ys,
            self.ms,
            self.order,
            self.cell_start,
            self.ncx,
            self.ncy,
            self.Lx,
            self.Ly,
        )


@nb.njit(cache=True, parallel=True)
def _permute_into(order, src, dst):
    for k in nb.prange(order.size):
        dst[k] = src[order[k]]


def reorder(order, arrays):
    """Permute each of ``arrays`` in place into cell order (``new[k] = old[order[k]]``).

    One scratch buffer serves all arrays (items of at most 8 bytes), so reordering costs 8
    bytes per particle of extra memory, not a copy of the whole state.

    Parameters
    ----------
    order : ndarray
        (N,) int64, a permutation of ``range(N)`` (:attr:`CellList.order`).
    arrays : iterable of ndarray
        Arrays of shape (N,) and items of at most 8 bytes, each permuted in place.

    Raises
    ------
    TypeError
        For an array of another size or of wider items.
    """
    scratch = np.empty(8 * order.size, np.uint8)
    for a in arrays:
        if a.dtype.itemsize > 8 or a.size != order.size:
            raise TypeError("reorder expects arrays of the order's size, items of <= 8 bytes")
        buf = scratch[: a.dtype.itemsize * a.size].view(a.dtype)
        _permute_into(order, a, buf)
        a[:] = buf


@nb.njit(cache=True, inline="always")
def block_cell(j, n, L):
    """Cell ``j`` of a block along a side of ``n`` cells (``-1 <= j <= n``): its index, and
    the shift that brings its particles' image next to the block's centre cell.

    Parameters
    ----------
    j : int
        The cell's index along the side, ``-1 <= j <= n`` (-1 and ``n`` the periodic
        neighbours across the edges).
    n : int
        Cells along the side.
    L : float
        The side's length (0.0 where only the index is wanted).

    Returns
    -------
    index : int
        The cell's index in ``[0, n)``.
    shift : float
        ``-L``, 0 or ``L``, to add to its particles' coordinate.
    """
    if j < 0:
        return j + n, -L
    if j >= n:
        return j - n, L
    return j, 0.0


@nb.njit(cache=True, inline="always")
def point_cell(x, L, n):
    """Cell index along a side for a coordinate ``x`` of any size (folded into the box;
    0 also for a non-finite one) and the coordinate folded.

    Parameters
    ----------
    x : float
        The coordinate, anywhere.
    L : float
        The side's length.
    n : int
        Cells along the side.

    Returns
    -------
    index : int
        The cell's index in ``[0, n)``.
    xf : float
        ``x`` folded into ``[0, L)`` (up to rounding at the edge).
    """
    xf = x - L * math.floor(x / L)
    return _index(xf * (n / L), n), xf


@nb.njit(cache=True, inline="always")
def min_image(d, L, half):
    """Minimum-image separation for ``|d| < L`` (the all-pairs references).

    Parameters
    ----------
    d : float
        A coordinate difference, ``|d| < L``.
    L : float
        The side's length.
    half : float
        ``L / 2``.

    Returns
    -------
    float
        ``d`` shifted by ``-L``, 0 or ``L`` into ``[-L/2, L/2]``.
    """
    if d > half:
        return d - L
    if d < -half:
        return d + L
    return d

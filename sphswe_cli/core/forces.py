"""SPH sums over neighbours: depth (3.2) and the two momentum equations (3.6), (3.7).

With ``W_kj = W(|X_k - X_j|)`` and ``grad_k W_kj = f(q) (X_k - X_j) / s**4``
(:mod:`.kernels`):

* depth (3.2):  ``h(X_k) = sum_j m_j W_kj`` (self term included);
* (3.6):        ``dU_k/dt = -c0 sum_j m_j grad_k W_kj = -c0 grad h(X_k)``;
* (3.7):        ``dU_k/dt = -(c0/2) sum_j (m_k + m_j) grad_k W_kj``.

One loop computes them all (:func:`particle_gather`): parallel over blocks of cells; for each
cell the candidates of its 3x3 block are copied once, with the periodic shift of their image,
into a contiguous buffer, and every particle of the cell runs one branch-free loop over it
(far candidates add an exact zero), which LLVM vectorises under the fastmath flags of
:data:`.kernels.FAST` (no ``nnan``/``ninf``: a NaN still propagates to the run's checks).

The loop is specialised at compile time on the kernel, on what it sums (depth, (3.6),
(3.7)) and on the precision (float64 or float32): :func:`particle_gather` makes one numba
function per choice from a single source, the choices frozen in as closure constants, so the
kernel's formula is inlined without a switch and each specialisation has its own entry in
numba's cache (the cache key hashes the closure's values). The gathers at points
(:mod:`.interpolate`) copy their blocks with the same :func:`copy_block`.

Each particle's sum runs over its cell's buffer in a fixed order, whatever the number of
threads, and each thread writes only the particles of its own cells, so the result does not
depend on the number of threads. Coriolis is not here: it lives in the exact drift of
:mod:`.flows`.

``*_direct`` functions are the O(N^2) all-pairs references used by the tests.
"""

import functools

import numba as nb
import numpy as np

from .kernels import FAST, FLOAT_TYPES, SOURCE_STAMP, kernel_f, kernel_w
from .neighbours import block_cell, min_image

#: what a particle gather sums
DEPTH = 0  # the depth (3.2) only (or any weights in place of the masses)
FORCE_36 = 1  # the (3.6) acceleration, and optionally the depth and number density
FORCE_37 = 2  # the (3.7) acceleration, likewise

#: a cell's buffer is padded to a multiple of this many candidates, so that no particle's
#: loop ends in a long scalar remainder: float32 loops run 32 lanes an iteration (8-wide
#: vectors, unrolled 4 times; measured at 1e5 particles, one thread: the float32 gather
#: 5.3 ms unpadded, 4.5 ms padded to 32); float64 ones 8 (4-wide, unrolled twice where the
#: kernel is costly: the cubic spline's (3.6) gather 10.6-10.9 ms unpadded, 9.7-10.0 ms
#: padded to 8, Wendland C2's unchanged at 7.2-7.5 ms)
PAD = {"float64": 8, "float32": 32}

#: parallel tasks of a gather (each a run of consecutive cells): enough to balance the
#: threads of a large machine, few enough that a task's buffers are reused many times
BLOCKS = 512


@nb.njit(cache=True)
def _largest_cell(cell_start):
    big = 0
    for c in range(cell_start.size - 1):
        big = max(big, cell_start[c + 1] - cell_start[c])
    return big


@nb.njit(cache=True, inline="always")
def block_coordinate(x, offset, sigma):
    """``(x + offset) sigma``: a coordinate as the pair loops take it, from :func:`copy_block`'s
    ``offset`` (in the buffers' float type, like ``x`` and ``sigma``). The sum is of nearly
    opposite numbers (exact by Sterbenz's lemma but near the origin, where the numbers are
    small), and a particle's own image in the buffer gets exactly the coordinate this gives
    the particle.

    Parameters
    ----------
    x : float
        A coordinate of the cell list's sorted copies (``xs`` or ``ys``).
    offset : float
        The offset ``ox`` or ``oy`` that :func:`copy_block` returned for the cell.
    sigma : float
        The inverse support, 1/length.

    Returns
    -------
    float
        The coordinate relative to the cell's lower left corner, in units of the support.
    """
    return (x + offset) * sigma


@nb.njit(cache=True, inline="always")
def copy_block(c, ncx, ncy, Lx, Ly, cell_start, xs, ys, ms, bx, by, bm, sigma, F):
    """Copy the particles of the 3x3 block of cells around cell ``c`` into the buffers
    ``bx, by, bm`` (float type ``F``), each position shifted to the image next to ``c``,
    taken from the cell's lower left corner and multiplied by ``sigma``, the inverse
    support: the pair loops work in units of the support (a multiplication a candidate
    fewer) on small coordinates (a float32 difference loses nothing to the box's size).
    Returns how many were copied and the offsets ``ox, oy`` that bring the cell's own points
    to that frame (:func:`block_coordinate`). Block order, then cell-list order: the same
    every time. (In the type ``F`` throughout: a float32 copy done in float64 made float32
    runs 15 % slower.)

    Parameters
    ----------
    c : int
        The centre cell (row-major, ``cy * ncx + cx``).
    ncx, ncy : int
        Cells along x and y.
    Lx, Ly : float
        Sides of the periodic box.
    cell_start : ndarray
        (ncx * ncy + 1,) int64, the cell list's offsets.
    xs, ys, ms : ndarray
        (N,) the cell list's positions and masses in cell order.
    bx, by, bm : ndarray
        Buffers of the type ``F``, at least as long as the block's particles, written.
    sigma : float
        The inverse support, 1/length.
    F : type
        ``np.float64`` or ``np.float32``.

    Returns
    -------
    n : int
        The particles copied into ``bx[:n], by[:n], bm[:n]``.
    ox, oy : float
        Of the type ``F``: the offsets for :func:`block_coordinate` of the cell's own points.
    """
    cy = c // ncx
    cx = c - cy * ncx
    x0 = cx * (Lx / ncx)
    y0 = cy * (Ly / ncy)
    sig = F(sigma)
    n = 0
    for oy in range(-1, 2):
        jy, sy = block_cell(cy + oy, ncy, Ly)
        ty = F(sy - y0)
        for ox in range(-1, 2):
            jx, sx = block_cell(cx + ox, ncx, Lx)
            tx = F(sx - x0)
            cc = jy * ncx + jx
            for q in range(cell_start[cc], cell_start[cc + 1]):
                bx[n] = block_coordinate(F(xs[q]), tx, sig)
                by[n] = block_coordinate(F(ys[q]), ty, sig)
                bm[n] = ms[q]
                n += 1
    return n, F(0.0 - x0), F(0.0 - y0)


@nb.njit(cache=True, inline="always")
def copy_block_values(c, ncx, ncy, cell_start, u, v, w, z, bu, bv, bw, bz):
    """Copy four more arrays (cell-list order) of the block of cell ``c`` into buffers, in
    the order of :func:`copy_block`.

    Parameters
    ----------
    c : int
        The centre cell (row-major).
    ncx, ncy : int
        Cells along x and y.
    cell_start : ndarray
        (ncx * ncy + 1,) int64, the cell list's offsets.
    u, v, w, z : ndarray
        (N,) per-particle values in cell-list order.
    bu, bv, bw, bz : ndarray
        Buffers at least as long as the block's particles, written.
    """
    cy = c // ncx
    cx = c - cy * ncx
    n = 0
    for oy in range(-1, 2):
        jy = block_cell(cy + oy, ncy, 0.0)[0]
        for ox in range(-1, 2):
            cc = jy * ncx + block_cell(cx + ox, ncx, 0.0)[0]
            for q in range(cell_start[cc], cell_start[cc + 1]):
                bu[n] = u[q]
                bv[n] = v[q]
                bw[n] = w[q]
                bz[n] = z[q]
                n += 1


# One loop per sum: a force comes out the same bits with or without the depth beside it, so
# resumes are bitwise (tests/unit/test_force_paths.py)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def _force_sum(bx, by, bm, n, xi, yi, mi, kind, kp, F):
    """``sum_k (bm_k + mi) f(q_k) (xi - bx_k, yi - by_k)`` over the buffer, in the float
    type ``F``; positions in units of the support (:func:`copy_block`)."""
    fx = F(0.0)
    fy = F(0.0)
    one = F(1.0)
    for k in range(n):
        dx = xi - bx[k]
        dy = yi - by[k]
        f = (bm[k] + mi) * kernel_f(kind, min(dx * dx + dy * dy, one), kp, F)
        fx += f * dx
        fy += f * dy
    return fx, fy


@nb.njit(cache=True, inline="always", fastmath=FAST)
def _weight_sum(bx, by, bm, n, xi, yi, kind, kp, F):
    """``sum_k bm_k w(q_k)`` over the buffer, in the float type ``F``; positions in units of
    the support."""
    h = F(0.0)
    one = F(1.0)
    for k in range(n):
        dx = xi - bx[k]
        dy = yi - by[k]
        h += bm[k] * kernel_w(kind, min(dx * dx + dy * dy, one), kp, F)
    return h


@functools.cache
def particle_gather(kind, form, precision="float64"):
    """The gather over particles for kernel ``kind``, sum ``form`` (:data:`DEPTH`,
    :data:`FORCE_36`, :data:`FORCE_37`) and arithmetic ``precision`` ("float64" or
    "float32": the particle arrays, the buffers, the kernel's constants and every sum are of
    that type), compiled on first use and cached.

    The function's arguments: the cell list's ``xs, ys, ms, order, cell_start, ncx, ncy,
    Lx, Ly``, then ``support, kp, c0, mass, ax, ay, depth, ndens``. Results go to storage
    order: ``ax, ay`` the acceleration (ignored for :data:`DEPTH`), ``depth`` the depth
    (``None``: not wanted, except for :data:`DEPTH`), ``ndens`` the number density
    ``sum_j W_kj`` (``None``: not wanted). ``mass`` is the storage-order mass of (3.7).

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`~.kernels.Kernel.kind`).
    form : int
        :data:`DEPTH`, :data:`FORCE_36` or :data:`FORCE_37`.
    precision : {"float64", "float32"}
        The arithmetic precision.

    Returns
    -------
    callable
        The numba function described above; it returns nothing and writes its outputs.
    """
    force = form != DEPTH
    symmetric = form == FORCE_37
    F = FLOAT_TYPES[precision]
    lanes = PAD[precision]

    stamp = SOURCE_STAMP

    @nb.njit(cache=True, parallel=True, fastmath=FAST)
    def gather(
        xs, ys, ms, order, cell_start, ncx, ncy, Lx, Ly, support, kp, c0, mass, ax, ay, depth, ndens
    ):
        if stamp < 0:  # never: the stamp is in the closure for numba's cache key
            return
        s2 = support * support
        inv_s2 = F(1.0 / s2)
        sigma = 1.0 / support
        # the sums run over positions in units of the support: one power of it back here
        scale = F((-0.5 if symmetric else -1.0) * c0 / (s2 * support))
        ncell = ncx * ncy
        cap = 9 * _largest_cell(cell_start) + lanes
        far = F(4.0 * (Lx + Ly) * sigma)
        nblk = min(ncell, BLOCKS)
        per = (ncell + nblk - 1) // nblk
        for blk in nb.prange(nblk):
            bx = np.empty(cap, F)
            by = np.empty(cap, F)
            bm = np.empty(cap, F)
            ones = np.empty(cap if ndens is not None else 0, F)
            for c in range(blk * per, min(ncell, (blk + 1) * per)):
                first = cell_start[c]
                last = cell_start[c + 1]
                if first == last:
                    continue
                n, ox, oy = copy_block(
                    c, ncx, ncy, Lx, Ly, cell_start, xs, ys, ms, bx, by, bm, sigma, F
                )
                # pad to whole vectors with far, massless candidates (each adds an exact
                # zero), so that no loop ends in a long scalar remainder (:data:`PAD`)
                while n % lanes:
                    bx[n] = far
                    by[n] = far
                    bm[n] = F(0.0)
                    n += 1
                if ndens is not None:
                    for k in range(n):
                        ones[k] = F(1.0)
                for p in range(first, last):
                    xi = block_coordinate(F(xs[p]), ox, F(sigma))
                    yi = block_coordinate(F(ys[p]), oy, F(sigma))
                    i = order[p]
                    if force:
                        mi = mass[i] if symmetric else F(0.0)
                        fx, fy = _force_sum(bx, by, bm, n, xi, yi, mi, kind, kp, F)
                        ax[i] = scale * fx
                        ay[i] = scale * fy
                    if depth is not None:
                        depth[i] = _weight_sum(bx, by, bm, n, xi, yi, kind, kp, F) * inv_s2
                        if ndens is not None:  # the same loop, unit weights
                            ndens[i] = _weight_sum(bx, by, ones, n, xi, yi, kind, kp, F) * inv_s2

    return gather


def accelerations(cells, kernel, c0, momentum, mass, ax, ay, depth=None, ndens=None):
    """The acceleration of momentum form ``momentum`` ("3.6" or "3.7") at the particles of
    the built cell list ``cells`` into ``ax, ay`` (storage order); with ``depth`` also the
    depth, and with ``ndens`` as well the number density, in the same pass.

    Parameters
    ----------
    cells : CellList
        Built on the current positions (:meth:`~.neighbours.CellList.build`).
    kernel : Kernel
        The smoothing kernel (not a periodic one).
    c0 : float
        Gravity-like constant.
    momentum : {"3.6", "3.7"}
        The momentum equation.
    mass : ndarray
        (N,) masses in storage order, of the cell list's precision (read by (3.7)).
    ax, ay : ndarray
        (N,) of the cell list's precision: the acceleration, written.
    depth : ndarray, optional
        (N,) of the cell list's precision: the depth (3.2), written when given.
    ndens : ndarray, optional
        (N,) of the cell list's precision: the number density ``sum_j W_kj`` (1/length**2),
        written when given with ``depth``.
    """
    form = FORCE_36 if momentum == "3.6" else FORCE_37
    precision = cells.precision
    particle_gather(kernel.kind, form, precision)(
        *cells.args(), kernel.support, kernel.params_in(precision), c0, mass, ax, ay, depth, ndens
    )


def depth_at_particles(cells, kernel, mass, out):
    """The depth (3.2) at the particles of the built cell list ``cells`` into ``out``
    (storage order), with ``cells.ms`` as the masses.

    Parameters
    ----------
    cells : CellList
        Built on the current positions, its ``ms`` the masses (or weights) summed.
    kernel : Kernel
        The smoothing kernel (not a periodic one).
    mass : ndarray
        (N,) storage-order masses, passed on to the gather (which does not read them here).
    out : ndarray
        (N,) of the cell list's precision: the depth, written.
    """
    precision = cells.precision
    particle_gather(kernel.kind, DEPTH, precision)(
        *cells.args(), kernel.support, kernel.params_in(precision), 0.0, mass, out, out, out, None
    )


# the all-pairs references are compiled afresh in each process (no cache): they inline the
# kernels from kernels.py, whose edits numba's cache of this file would not notice
@nb.njit(parallel=True)
def accel_direct(x, y, mass, Lx, Ly, support, kind, kp, c0, symmetric, ax, ay):
    """All-pairs O(N^2) reference: (3.6) if ``symmetric`` is False, else (3.7).

    Parameters
    ----------
    x, y, mass : ndarray
        (N,) float64 positions in the box and masses.
    Lx, Ly : float
        Sides of the periodic box.
    support : float
        The kernel's support radius (below ``min(Lx, Ly) / 2``).
    kind : int
        The kernel's formula (:attr:`~.kernels.Kernel.kind`).
    kp : tuple of float
        The kernel's constants (:attr:`~.kernels.Kernel.params`).
    c0 : float
        Gravity-like constant.
    symmetric : bool
        (3.7) if true, else (3.6).
    ax, ay : ndarray
        (N,) float64: the acceleration, written.
    """
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    for i in nb.prange(x.size):
        sx = 0.0
        sy = 0.0
        for j in range(x.size):
            dx = min_image(x[i] - x[j], Lx, hx)
            dy = min_image(y[i] - y[j], Ly, hy)
            r2 = dx * dx + dy * dy
            if r2 < s2:
                mj = 0.5 * (mass[i] + mass[j]) if symmetric else mass[j]
                w = mj * kernel_f(kind, r2 * inv_s2, kp, np.float64)
                sx += w * dx
                sy += w * dy
        ax[i] = -c0 * sx * inv_s2 * inv_s2
        ay[i] = -c0 * sy * inv_s2 * inv_s2


@nb.njit(parallel=True)
def depth_direct(x, y, mass, Lx, Ly, support, kind, kp, out):
    """All-pairs O(N^2) reference for the depth at the particles.

    Parameters
    ----------
    x, y, mass : ndarray
        (N,) float64 positions in the box and masses.
    Lx, Ly : float
        Sides of the periodic box.
    support : float
        The kernel's support radius (below ``min(Lx, Ly) / 2``).
    kind : int
        The kernel's formula (:attr:`~.kernels.Kernel.kind`).
    kp : tuple of float
        The kernel's constants (:attr:`~.kernels.Kernel.params`).
    out : ndarray
        (N,) float64: the depth (3.2), written.
    """
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    for i in nb.prange(x.size):
        acc = 0.0
        for j in range(x.size):
            dx = min_image(x[i] - x[j], Lx, hx)
            dy = min_image(y[i] - y[j], Ly, hy)
            r2 = dx * dx + dy * dy
            if r2 < s2:
                acc += mass[j] * kernel_w(kind, r2 * inv_s2, kp, np.float64)
        out[i] = acc * inv_s2

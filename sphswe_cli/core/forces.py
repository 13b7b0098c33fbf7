"""SPH sums over neighbours: depth (3.2) and the two momentum equations (3.6), (3.7).

With ``W_kj = W(|X_k - X_j|)`` and ``grad_k W_kj = f(q) (X_k - X_j) / s**4``
(:mod:`.kernels`):

* depth (3.2):  ``h(X_k) = sum_j m_j W_kj`` (self term included);
* (3.6):        ``dU_k/dt = -c0 sum_j m_j grad_k W_kj = -c0 grad h(X_k)``;
* (3.7):        ``dU_k/dt = -(c0/2) sum_j (m_k + m_j) grad_k W_kj``.

The neighbour loop is the same in each: the rows of a particle's block of cells, each
row one or two contiguous ranges of the cell-ordered copies with a fixed periodic shift
(:mod:`.neighbours`); the minimum image only where a side holds a single cell. It is written
out in every gather here and in :mod:`.interpolate` and :mod:`.loops` rather than shared: a
numba function that takes the pair's body as a function argument is recompiled in every
process (no cache, see :mod:`.kernels`), and a shared generator costs speed in this loop.

Each loop is parallel over the particles ``k`` and each thread writes only its own
particle's entry, so there are no races and the result does not depend on the number of
threads: a particle's sum always runs over its neighbours in the same (cell, then storage)
order. Coriolis is not here: it lives in the exact drift of :mod:`.flows`.

``*_direct`` functions are the O(N^2) all-pairs references used by the tests.
"""

import math

import numba as nb

from .kernels import kernel_f, kernel_w
from .neighbours import min_image, row_piece, row_pieces, stencil_row


@nb.njit(cache=True, parallel=True)
def accel_36(x, y, xs, ys, ms, cell_x, cell_y, cell_start, ncx, ncy, rx, ry, Lx, Ly,
               support, kind, kp, c0, ax, ay, depth=None, ndens=None):
    """(3.6) acceleration ``-c0 grad h(X_k)`` into ``ax, ay`` (and the depth (3.2) into
    ``depth`` if given, for the price of one more kernel value per pair; with ``depth``,
    also the number density ``sum_j W_kj`` into ``ndens`` if given)."""
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    scale = -c0 / (s2 * s2)
    for i in nb.prange(x.size):
        xi = x[i]
        yi = y[i]
        sx = 0.0
        sy = 0.0
        acc = 0.0
        accn = 0.0
        cx = cell_x[i]
        cy = cell_y[i]
        for a in range(2 * ry + 1):
            jy, shy = stencil_row(cy, a, ry, ncy, Ly)
            row0 = jy * ncx
            for p in range(row_pieces(cx, rx, ncx)):
                lo, hi, shx = row_piece(cell_start, row0, cx, rx, ncx, Lx, p)
                for k in range(lo, hi):
                    dx = (xi - xs[k]) + shx
                    dy = (yi - ys[k]) + shy
                    if rx == 0:
                        dx = min_image(dx, Lx, hx)
                    if ry == 0:
                        dy = min_image(dy, Ly, hy)
                    q = math.sqrt(min((dx * dx + dy * dy) * inv_s2, 1.0))
                    w = ms[k] * kernel_f(kind, q, kp)
                    sx += w * dx
                    sy += w * dy
                    if depth is not None:
                        wv = kernel_w(kind, q, kp)
                        acc += ms[k] * wv
                        if ndens is not None:
                            accn += wv
        ax[i] = scale * sx
        ay[i] = scale * sy
        if depth is not None:
            depth[i] = acc * inv_s2
            if ndens is not None:
                ndens[i] = accn * inv_s2


@nb.njit(cache=True, parallel=True)
def accel_37(x, y, mass, xs, ys, ms, cell_x, cell_y, cell_start, ncx, ncy, rx, ry, Lx, Ly,
               support, kind, kp, c0, ax, ay, depth=None, ndens=None):
    """(3.7) acceleration ``-(c0/2) sum_j (m_k + m_j) grad_k W_kj`` into ``ax, ay`` (and
    the depth into ``depth``, the number density into ``ndens``, as for (3.6))."""
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    scale = -0.5 * c0 / (s2 * s2)
    for i in nb.prange(x.size):
        xi = x[i]
        yi = y[i]
        mi = mass[i]
        sx = 0.0
        sy = 0.0
        acc = 0.0
        accn = 0.0
        cx = cell_x[i]
        cy = cell_y[i]
        for a in range(2 * ry + 1):
            jy, shy = stencil_row(cy, a, ry, ncy, Ly)
            row0 = jy * ncx
            for p in range(row_pieces(cx, rx, ncx)):
                lo, hi, shx = row_piece(cell_start, row0, cx, rx, ncx, Lx, p)
                for k in range(lo, hi):
                    dx = (xi - xs[k]) + shx
                    dy = (yi - ys[k]) + shy
                    if rx == 0:
                        dx = min_image(dx, Lx, hx)
                    if ry == 0:
                        dy = min_image(dy, Ly, hy)
                    q = math.sqrt(min((dx * dx + dy * dy) * inv_s2, 1.0))
                    w = (mi + ms[k]) * kernel_f(kind, q, kp)
                    sx += w * dx
                    sy += w * dy
                    if depth is not None:
                        wv = kernel_w(kind, q, kp)
                        acc += ms[k] * wv
                        if ndens is not None:
                            accn += wv
        ax[i] = scale * sx
        ay[i] = scale * sy
        if depth is not None:
            depth[i] = acc * inv_s2
            if ndens is not None:
                ndens[i] = accn * inv_s2


@nb.njit(cache=True, parallel=True)
def depth_at_particles(x, y, xs, ys, ms, cell_x, cell_y, cell_start, ncx, ncy, rx, ry, Lx, Ly,
               support, kind, kp, out):
    """(3.2) depth ``h(X_k) = sum_j m_j W_kj`` into ``out``."""
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    for i in nb.prange(x.size):
        xi = x[i]
        yi = y[i]
        acc = 0.0
        cx = cell_x[i]
        cy = cell_y[i]
        for a in range(2 * ry + 1):
            jy, shy = stencil_row(cy, a, ry, ncy, Ly)
            row0 = jy * ncx
            for p in range(row_pieces(cx, rx, ncx)):
                lo, hi, shx = row_piece(cell_start, row0, cx, rx, ncx, Lx, p)
                for k in range(lo, hi):
                    dx = (xi - xs[k]) + shx
                    dy = (yi - ys[k]) + shy
                    if rx == 0:
                        dx = min_image(dx, Lx, hx)
                    if ry == 0:
                        dy = min_image(dy, Ly, hy)
                    q = math.sqrt(min((dx * dx + dy * dy) * inv_s2, 1.0))
                    acc += ms[k] * kernel_w(kind, q, kp)
        out[i] = acc * inv_s2


@nb.njit(cache=True, parallel=True)
def accel_direct(x, y, mass, Lx, Ly, support, kind, kp, c0, symmetric, ax, ay):
    """All-pairs O(N^2) reference: (3.6) if ``symmetric`` is False, else (3.7)."""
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
                w = mj * kernel_f(kind, math.sqrt(r2 * inv_s2), kp)
                sx += w * dx
                sy += w * dy
        ax[i] = -c0 * sx * inv_s2 * inv_s2
        ay[i] = -c0 * sy * inv_s2 * inv_s2


@nb.njit(cache=True, parallel=True)
def depth_direct(x, y, mass, Lx, Ly, support, kind, kp, out):
    """All-pairs O(N^2) reference for the depth at the particles."""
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
                acc += mass[j] * kernel_w(kind, math.sqrt(r2 * inv_s2), kp)
        out[i] = acc * inv_s2


"""SPH interpolation at arbitrary points (a regular grid, tracers): docs/model.md §5.

With ``W_j(x) = W(|x - X_j|)``:

* depth (3.2)        ``h(x) = sum_j m_j W_j(x)``;
* velocity (3.4)     ``u(x) = sum_j m_j U_j W_j(x) / h(x)``;
* vorticity          ``curl u = (d_x(h v) - v d_x h - d_y(h u) + u d_y h) / h``, the exact
  curl of the interpolant (3.4), from the analytic gradients of the sums;
* ``hq(x) = sum_j q_j m_j W_j(x)``, which equals ``curl u + f0`` at t = 0 only;
* the Shepard-normalised depth ``h_S(x) = h(x) / sum_j V_j W_j(x)`` with the particle
  volumes ``V_j = 1 / n_j``, ``n_j = sum_i W(|X_j - X_i|)`` the number density at the
  particles: the same sum divided by the SPH estimate of one. The denominator carries the
  kernel's lattice ripple as the numerator does, so the ripple cancels (a uniform depth on
  a perfect lattice gives a uniform ``h_S``), and since it is one to the kernel's accuracy
  whatever the depth, it smooths nothing that ``h`` does not. (Volumes ``m_j / h_j`` would
  carry the depth's curvature into the denominator: measured on the balanced vortex with
  interpolated masses, 0.9% error on the grid against 9.5e-6 with ``1 / n_j``.) It is what
  a grid should show; ``h`` is the model's own field.
"""

import functools

import numba as nb
import numpy as np

from .forces import (
    BLOCKS,
    _force_sum,
    _largest_cell,
    block_coordinate,
    copy_block,
    copy_block_values,
)
from .kernels import FAST, SOURCE_STAMP, kernel_f, kernel_w
from .neighbours import _counting_sort, point_cell

#: what a point gather sums
GRAD = 0  # grad h, the tracers' force
FIELDS = 1  # the nine sums of :func:`fields_at_points`
_FIELDS = 9


class PointBins:
    """Points folded into the box and sorted into the cells of an ``ncx`` x ``ncy`` grid,
    in buffers kept from one call to the next (fresh pages cost more than the sort: a point
    set of 1e5 binned into new arrays took 1.75 ms, into these 0.7 ms). After :meth:`bin`,
    ``xs, ys, order, cell_start`` are as a :class:`~.neighbours.CellList` has them
    (``order[k]`` the input index of sorted point ``k``).

    Parameters
    ----------
    ncx, ncy : int
        Cells along x and y (those of the particles' cell list).
    Lx, Ly : float
        Sides of the periodic box.
    """

    def __init__(self, ncx, ncy, Lx, Ly):
        self.ncx, self.ncy, self.Lx, self.Ly = ncx, ncy, Lx, Ly
        self.cell_start = np.empty(ncx * ncy + 1, np.int64)
        self._size = -1

    def bin(self, px, py):
        """Fold the points into the box and sort them into the grid's cells (stable).

        Parameters
        ----------
        px, py : ndarray
            (P,) float64 points, anywhere.

        Returns
        -------
        PointBins
            Itself: ``xs, ys`` (P,) float64 the folded points in cell order, ``order``
            (P,) int64 the input index of each, ``cell_start`` (ncx * ncy + 1,) int64;
            views of its buffers, valid until the next call.
        """
        n = px.size
        if n > self._size or n < self._size // 4:
            self._size = n
            self._xf, self._yf, self._xs, self._ys, self._spare = (np.empty(n) for _ in range(5))
            self._cell_of, self._order = np.empty(n, np.int64), np.empty(n, np.int64)
            ncell = self.ncx * self.ncy
            self._hist = np.empty((max(1, min(8, n // max(1, ncell))), ncell), np.int64)
        xf, yf, cell_of = self._xf[:n], self._yf[:n], self._cell_of[:n]
        self.xs, self.ys, self.order = self._xs[:n], self._ys[:n], self._order[:n]
        _point_cells(px, py, self.Lx, self.Ly, self.ncx, self.ncy, xf, yf, cell_of)
        # the sort copies three arrays; the third (y again, into a spare) is not read
        _counting_sort(
            cell_of,
            self.cell_start,
            self.order,
            self._hist,
            xf,
            yf,
            yf,
            self.xs,
            self.ys,
            self._spare[:n],
        )
        return self


@nb.njit(cache=True, parallel=True)
def _point_cells(px, py, Lx, Ly, ncx, ncy, xf, yf, cell_of):
    """Fold the points into the box (``xf, yf``) and find their cells (``cell_of``)."""
    for i in nb.prange(px.size):
        cx, xf[i] = point_cell(px[i], Lx, ncx)
        cy, yf[i] = point_cell(py[i], Ly, ncy)
        cell_of[i] = cy * ncx + cx


@nb.njit(cache=True, inline="always", fastmath=FAST)
def _field_sums(bx, by, bm, bu, bv, bq, bw, n, xi, yi, kind, kp):
    """The nine sums of :func:`fields_at_points` over a buffer (float64, positions in units
    of the support: :func:`.forces.copy_block`), without the powers of the support."""
    h = 0.0
    hu = 0.0
    hv = 0.0
    gx = 0.0
    gy = 0.0
    huy = 0.0
    hvx = 0.0
    hq = 0.0
    one = 0.0
    for k in range(n):
        dx = xi - bx[k]
        dy = yi - by[k]
        q2 = min(dx * dx + dy * dy, 1.0)
        w0 = kernel_w(kind, q2, kp, np.float64)
        w = bm[k] * w0
        g = bm[k] * kernel_f(kind, q2, kp, np.float64)
        one += bw[k] * w0
        h += w
        hu += w * bu[k]
        hv += w * bv[k]
        hq += w * bq[k]
        gx += g * dx
        gy += g * dy
        huy += g * dy * bu[k]
        hvx += g * dx * bv[k]
    return h, hu, hv, gx, gy, huy, hvx, hq, one


@functools.cache
def point_gather(kind, form):
    """The gather at points for kernel ``kind`` and sum ``form`` (:data:`GRAD` or
    :data:`FIELDS`), built like :func:`.forces.particle_gather`: parallel over blocks of
    cells, each cell's 3x3 block of particles copied once into float64 buffers, and every
    point of the cell (points binned by :meth:`PointBins.bin`) run over them in one branch-free
    loop. Arguments: the binned points ``pxs, pys, porder, pstart``, the particles' cell
    list ``xs, ys, ms, cell_start, ncx, ncy, Lx, Ly`` with ``us, vs, qs, vols`` in cell
    order (unused for :data:`GRAD`), ``support, kp`` (float64), and ``out`` of shape
    (2 or 9, points) in input order.

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`~.kernels.Kernel.kind`).
    form : int
        :data:`GRAD` or :data:`FIELDS`.

    Returns
    -------
    callable
        The numba function described above; it returns nothing and writes ``out``.
    """
    stamp = SOURCE_STAMP
    fields = form == FIELDS

    @nb.njit(cache=True, parallel=True, fastmath=FAST)
    def gather(
        pxs,
        pys,
        porder,
        pstart,
        xs,
        ys,
        ms,
        us,
        vs,
        qs,
        vols,
        cell_start,
        ncx,
        ncy,
        Lx,
        Ly,
        support,
        kp,
        out,
    ):
        if stamp < 0:  # never: the stamp is in the closure for numba's cache key
            return
        sigma = 1.0 / support
        inv_s2 = sigma * sigma
        inv_s3 = inv_s2 * sigma  # gradients: the sums' distances are in units of the support
        ncell = ncx * ncy
        cap = 9 * _largest_cell(cell_start)
        extra = cap if fields else 0
        nblk = min(ncell, BLOCKS)
        per = (ncell + nblk - 1) // nblk
        for blk in nb.prange(nblk):
            bx = np.empty(cap)
            by = np.empty(cap)
            bm = np.empty(cap)
            bu = np.empty(extra)
            bv = np.empty(extra)
            bq = np.empty(extra)
            bw = np.empty(extra)
            for c in range(blk * per, min(ncell, (blk + 1) * per)):
                first = pstart[c]
                last = pstart[c + 1]
                if first == last:
                    continue
                n, ox, oy = copy_block(
                    c, ncx, ncy, Lx, Ly, cell_start, xs, ys, ms, bx, by, bm, sigma, np.float64
                )
                if fields:
                    copy_block_values(c, ncx, ncy, cell_start, us, vs, qs, vols, bu, bv, bq, bw)
                for p in range(first, last):
                    i = porder[p]
                    xi = block_coordinate(pxs[p], ox, sigma)
                    yi = block_coordinate(pys[p], oy, sigma)
                    if fields:
                        r = _field_sums(bx, by, bm, bu, bv, bq, bw, n, xi, yi, kind, kp)
                        out[0, i] = r[0] * inv_s2
                        out[1, i] = r[1] * inv_s2
                        out[2, i] = r[2] * inv_s2
                        out[3, i] = r[3] * inv_s3
                        out[4, i] = r[4] * inv_s3
                        out[5, i] = r[5] * inv_s3
                        out[6, i] = r[6] * inv_s3
                        out[7, i] = r[7] * inv_s2
                        out[8, i] = r[8] * inv_s2
                    else:
                        gx, gy = _force_sum(bx, by, bm, n, xi, yi, 0.0, kind, kp, np.float64)
                        out[0, i] = gx * inv_s3
                        out[1, i] = gy * inv_s3

    return gather


def _gather_at_points(form, cells, bins, kernel, px, py, us, vs, qs, vols, rows):
    out = np.empty((rows, px.size))
    if px.size == 0:
        return out
    b = bins.bin(px, py)
    point_gather(kernel.kind, form)(
        b.xs,
        b.ys,
        b.order,
        b.cell_start,
        cells.xs,
        cells.ys,
        cells.ms,
        us,
        vs,
        qs,
        vols,
        cells.cell_start,
        cells.ncx,
        cells.ncy,
        cells.Lx,
        cells.Ly,
        kernel.support,
        kernel.params,
        out,
    )
    return out


def pair_into(out, a, b):
    """``(a, b)``, or copied into the pair of arrays ``out`` when given (and ``out``
    returned): the ``out=`` convention of the sums' methods (direct and spectral).

    Parameters
    ----------
    out : pair of ndarray or None
        Where to copy ``a`` and ``b``.
    a, b : ndarray
        The two results.

    Returns
    -------
    tuple of ndarray
        ``(a, b)``, or ``out`` holding their values.
    """
    if out is None:
        return a, b
    out[0][:] = a
    out[1][:] = b
    return out


def grad_depth_at_points(cells, bins, kernel, px, py):
    """``(d_x h, d_y h)`` of the SPH depth (3.2) at points ``px, py`` (float64, anywhere:
    folded into the box here), from the built cell list ``cells``; ``bins`` a
    :class:`PointBins` of its grid.

    Parameters
    ----------
    cells : CellList
        Built on the current positions; its ``ms`` the masses.
    bins : PointBins
        Bins of the cell list's grid, reused from call to call.
    kernel : Kernel
        The smoothing kernel (not a periodic one).
    px, py : array_like
        The points, of one size ``P``.

    Returns
    -------
    dx_h, dy_h : ndarray
        (P,) float64, the depth's gradient (depth per unit length), in the points' order.
    """
    px = np.ascontiguousarray(px, dtype=np.float64).ravel()
    py = np.ascontiguousarray(py, dtype=np.float64).ravel()
    g = _gather_at_points(
        GRAD, cells, bins, kernel, px, py, cells.ms, cells.ms, cells.ms, cells.ms, 2
    )
    return g[0], g[1]


def fields_at_points(cells, bins, state, px, py, kernel, volumes=None):
    """Depth, u, v, relative vorticity and hq of the SPH interpolants at points; with
    ``volumes`` (the particle volumes ``V_j``, storage order) also the Shepard-normalised
    depth ``depth_shepard``.

    ``cells`` is a :class:`~.neighbours.CellList` built on the current ``state``, ``bins``
    a :class:`PointBins` of its grid.
    Returns a dict of flat arrays.

    Parameters
    ----------
    cells : CellList
        Built on the current positions of ``state``.
    bins : PointBins
        Bins of the cell list's grid, reused from call to call.
    state : State
        The particles' velocities and PV labels.
    px, py : array_like
        The points, anywhere (folded into the box here), of one size ``P``.
    kernel : Kernel
        The smoothing kernel (not a periodic one).
    volumes : ndarray, optional
        (N,) the particle volumes ``V_j``, storage order.

    Returns
    -------
    dict of str to ndarray
        (P,) float64 in the points' order: ``depth``, ``u``, ``v``, ``vorticity`` (1/time)
        and ``hq``, with ``volumes`` also ``depth_shepard``; NaN or infinite where the depth
        is 0.
    """
    px = np.ascontiguousarray(px, dtype=np.float64).ravel()
    py = np.ascontiguousarray(py, dtype=np.float64).ravel()
    order = cells.order
    us, vs, qs = state.u[order], state.v[order], state.pv[order]
    vols = volumes[order] if volumes is not None else cells.ms
    out = _gather_at_points(FIELDS, cells, bins, kernel, px, py, us, vs, qs, vols, _FIELDS)
    h, hu, hv, hx, hy, huy, hvx, hq, one = out
    with np.errstate(divide="ignore", invalid="ignore"):
        u = hu / h
        v = hv / h
        zeta = ((hvx - v * hx) - (huy - u * hy)) / h
        fields = {"depth": h, "u": u, "v": v, "vorticity": zeta, "hq": hq}
        if volumes is not None:
            fields["depth_shepard"] = h / one
    return fields

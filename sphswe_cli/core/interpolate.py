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

import math

import numba as nb
import numpy as np

from .kernels import kernel_f, kernel_w
from .neighbours import min_image, row_piece, row_pieces, stencil_row


@nb.njit(cache=True, parallel=True)
def _sums_at_points(px, py, xs, ys, ms, us, vs, qs, vols, cell_start, ncx, ncy, rx, ry, Lx,
                    Ly, support, kind, kp, out):
    """out[:, i] = (h, hu, hv, d_x h, d_y h, d_y(hu), d_x(hv), hq, sum vol W) at point i."""
    hx = 0.5 * Lx
    hy = 0.5 * Ly
    s2 = support * support
    inv_s2 = 1.0 / s2
    inv_s4 = inv_s2 * inv_s2
    fx = ncx / Lx
    fy = ncy / Ly
    for i in nb.prange(px.size):
        xi = px[i] - Lx * math.floor(px[i] / Lx)
        yi = py[i] - Ly * math.floor(py[i] / Ly)
        cx = min(max(int(xi * fx), 0), ncx - 1)  # 0 also for a non-finite point
        cy = min(max(int(yi * fy), 0), ncy - 1)
        h = 0.0
        hu = 0.0
        hv = 0.0
        gx = 0.0
        gy = 0.0
        huy = 0.0
        hvx = 0.0
        hq = 0.0
        one = 0.0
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
                    w0 = kernel_w(kind, q, kp) * inv_s2
                    w = ms[k] * w0
                    g = ms[k] * kernel_f(kind, q, kp) * inv_s4
                    one += vols[k] * w0
                    h += w
                    hu += w * us[k]
                    hv += w * vs[k]
                    hq += w * qs[k]
                    gx += g * dx
                    gy += g * dy
                    huy += g * dy * us[k]
                    hvx += g * dx * vs[k]
        out[0, i] = h
        out[1, i] = hu
        out[2, i] = hv
        out[3, i] = gx
        out[4, i] = gy
        out[5, i] = huy
        out[6, i] = hvx
        out[7, i] = hq
        out[8, i] = one


def fields_at_points(cells, state, px, py, kernel, volumes=None):
    """Depth, u, v, relative vorticity and hq of the SPH interpolants at points; with
    ``volumes`` (the particle volumes ``V_j``, storage order) also the Shepard-normalised
    depth ``depth_shepard``.

    ``cells`` is a :class:`~.neighbours.CellList` built on the current ``state``.
    Returns a dict of flat arrays.
    """
    px = np.ascontiguousarray(px, dtype=np.float64).ravel()
    py = np.ascontiguousarray(py, dtype=np.float64).ravel()
    order = cells.order
    us, vs, qs = state.u[order], state.v[order], state.pv[order]
    vols = volumes[order] if volumes is not None else cells.ms
    out = np.empty((9, px.size))
    _sums_at_points(px, py, cells.xs, cells.ys, cells.ms, us, vs, qs, vols, cells.cell_start,
                    cells.ncx, cells.ncy, cells.rx, cells.ry, cells.Lx, cells.Ly,
                    kernel.support, kernel.kind, kernel.params, out)
    h, hu, hv, hx, hy, huy, hvx, hq, one = out
    with np.errstate(divide="ignore", invalid="ignore"):
        u = hu / h
        v = hv / h
        zeta = ((hvx - v * hx) - (huy - u * hy)) / h
        fields = {"depth": h, "u": u, "v": v, "vorticity": zeta, "hq": hq}
        if volumes is not None:
            fields["depth_shepard"] = h / one
    return fields

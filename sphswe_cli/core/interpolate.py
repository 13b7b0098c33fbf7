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

from .kernels import FAST, SOURCE_STAMP, kernel_f, kernel_w
from .neighbours import block_cell, point_cell


@functools.cache
def _sums_at_points(kind):
    """The gather of the interpolated sums at points for kernel ``kind`` (specialised at
    compile time like :func:`.forces.particle_gather`)."""

    stamp = SOURCE_STAMP

    @nb.njit(cache=True, parallel=True, fastmath=FAST)
    def sums(px, py, xs, ys, ms, us, vs, qs, vols, cell_start, ncx, ncy, Lx, Ly, support,
             kp, out):
        """out[:, i] = (h, hu, hv, d_x h, d_y h, d_y(hu), d_x(hv), hq, sum vol W) at i."""
        if stamp < 0:  # never: the stamp is in the closure for numba's cache key
            return
        inv_s2 = 1.0 / (support * support)
        inv_s4 = inv_s2 * inv_s2
        for i in nb.prange(px.size):
            cx, xi = point_cell(px[i], Lx, ncx)
            cy, yi = point_cell(py[i], Ly, ncy)
            h = 0.0
            hu = 0.0
            hv = 0.0
            gx = 0.0
            gy = 0.0
            huy = 0.0
            hvx = 0.0
            hq = 0.0
            one = 0.0
            for oy in range(-1, 2):
                jy, sy = block_cell(cy + oy, ncy, Ly)
                for ox in range(-1, 2):
                    jx, sx = block_cell(cx + ox, ncx, Lx)
                    cc = jy * ncx + jx
                    for k in range(cell_start[cc], cell_start[cc + 1]):
                        dx = xi - (xs[k] + sx)
                        dy = yi - (ys[k] + sy)
                        q2 = min((dx * dx + dy * dy) * inv_s2, 1.0)
                        w0 = kernel_w(kind, q2, kp, np.float64) * inv_s2
                        w = ms[k] * w0
                        g = ms[k] * kernel_f(kind, q2, kp, np.float64) * inv_s4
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

    return sums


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
    _sums_at_points(kernel.kind)(px, py, cells.xs, cells.ys, cells.ms, us, vs, qs, vols,
                                 cells.cell_start, cells.ncx, cells.ncy, cells.Lx, cells.Ly,
                                 kernel.support, kernel.params, out)
    h, hu, hv, hx, hy, huy, hvx, hq, one = out
    with np.errstate(divide="ignore", invalid="ignore"):
        u = hu / h
        v = hv / h
        zeta = ((hvx - v * hx) - (huy - u * hy)) / h
        fields = {"depth": h, "u": u, "v": v, "vorticity": zeta, "hq": hq}
        if volumes is not None:
            fields["depth_shepard"] = h / one
    return fields

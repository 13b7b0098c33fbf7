"""A velocity balanced to a depth field, spectrally on the periodic box (``initial.balance``).

docs/model.md §6. The depth ``h(x, y)`` is sampled on a grid fine enough that its Fourier
series has converged (the coefficients beyond a third of the grid's band fall below
:data:`SPECTRAL_TAIL` of the largest), and the stream function ``psi`` of a non-divergent
velocity ``u = -psi_y, v = psi_x`` is solved from it:

* ``geostrophic``: ``f0 psi = c0 (h - mean h)``;
* ``gradient_wind``: the nonlinear balance equation
  ``f0 lap(psi) + 2 (psi_xx psi_yy - psi_xy^2) = c0 lap(h)``. For a round vortex it is the
  divergence of the gradient-wind balance ``v^2/r + f0 v = c0 h_r`` and has the same
  solution; for any other field it is the balance that keeps the divergence tendency at
  zero. It is solved by Newton's method, continued from a weak anomaly to the given one
  along the regular (geostrophic) branch, and refused, with an error, where that branch
  ends (a high too strong for its rotation).

The velocity and its curl are then the Fourier series of ``psi`` evaluated at any points by
finufft's type-2 transform, to about ``1e-13`` of their largest value.
"""

import math

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from .errors import InputError

#: the grid has converged when its coefficients past a third of the band are below this
#: share of the largest anomaly coefficient; the finest grid is accepted down to
#: SPECTRAL_ACCEPT (a Gaussian preset made periodic by the nearest image has a kink of
#: exp(-(L/2R)^2) at the far edge: 1.6e-5 at R = 0.15 L, resolved by no grid)
SPECTRAL_TAIL, SPECTRAL_ACCEPT = 1e-10, 1e-5
#: points per side to start from, and the most the grid may have per side
GRID_START, GRID_MAX = 128, 512
#: Newton's method stops at this residual relative to the equation's largest term, or where
#: a step no longer halves a residual below NEWTON_FLOOR (rounding: 1e-14 to 1e-12 on 128^2
#: to 512^2), and gives up after so many steps (or where a step does not cut the residual)
NEWTON_TOL, NEWTON_FLOOR = 1e-15, 1e-11
#: the linear solves stop at this 2-norm of their residual relative to the largest term:
#: rounding on the grid, which no further product can cut
GMRES_FLOOR = 1e-13
NEWTON_STEPS = 30
#: and the continuation gives up after so many products with the Jacobian in all (each four
#: FFTs of the grid: 3 s on 128^2, a minute on 512^2 at the most)
MAX_PRODUCTS = 3000
#: the continuation in the anomaly's amplitude refuses a step smaller than this
MIN_CONTINUATION_STEP = 1.0 / 256
#: depth coefficients below this share of the mean's are rounding and are dropped
ROUNDING = 1e-15
#: coefficients below this share of the largest are dropped before the evaluation
DROP = 1e-17


class _OutOfWork(Exception):
    """The continuation has spent its :data:`MAX_PRODUCTS`."""


class BalancedVelocity:
    """``(u, v) = self(x, y)``; :meth:`curl` is the exact vorticity of the same series."""

    def __init__(self, psi_hat, Lx, Ly, grid, iterations, tail):
        self.Lx, self.Ly, self.grid, self.iterations = Lx, Ly, grid, iterations
        self.tail = tail  # the depth's spectral tail on the grid: the balance's accuracy
        nx, ny = psi_hat.shape
        kx = 2 * np.pi * np.fft.fftfreq(nx, Lx / nx)[:, None]
        ky = 2 * np.pi * np.fft.fftfreq(ny, Ly / ny)[None, :]
        coeffs = {
            "u": -1j * ky * psi_hat,
            "v": 1j * kx * psi_hat,
            "curl": -(kx**2 + ky**2) * psi_hat,
        }
        # keep the band that holds the series (a smaller band: a lower rounding floor)
        top = max(float(np.max(np.abs(c))) for c in coeffs.values())
        keep = (
            np.zeros(psi_hat.shape, bool)
            if top == 0
            else np.any([np.abs(c) > DROP * top for c in coeffs.values()], axis=0)
        )
        mx = np.abs(np.fft.fftfreq(nx, 1.0 / nx))[:, None] * keep
        my = np.abs(np.fft.fftfreq(ny, 1.0 / ny))[None, :] * keep
        self._half = (min(int(mx.max()) + 1, nx // 2), min(int(my.max()) + 1, ny // 2))
        self._coeffs = {k: _band(c / (nx * ny), *self._half) for k, c in coeffs.items()}
        modes = 2 * max(self._half)
        self._eps = max(1e-14, 10.0 * 1.25 * 2.0**-53 * modes)

    def _series(self, name, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        c = self._coeffs[name]
        if not np.any(c):
            return np.zeros(x.shape)
        import finufft

        tx = np.ascontiguousarray((2 * np.pi / self.Lx * x).ravel())
        ty = np.ascontiguousarray((2 * np.pi / self.Ly * y).ravel())
        out = finufft.nufft2d2(tx, ty, c, eps=self._eps, isign=1, modeord=1, nthreads=1)
        return out.real.reshape(x.shape)

    def __call__(self, x, y):
        return self._series("u", x, y), self._series("v", x, y)

    def curl(self, x, y):
        return self._series("curl", x, y)


def _band(c, hx, hy):
    """The coefficients ``|m_x| < hx, |m_y| < hy`` of ``c`` (FFT order) as an array of
    ``(2 hx, 2 hy)`` modes in FFT order (the Nyquist row and column zero)."""
    nx, ny = c.shape
    out = np.zeros((2 * hx, 2 * hy), complex)
    ix = np.r_[0:hx, nx - hx + 1 : nx] if hx > 1 else np.r_[0:1]
    iy = np.r_[0:hy, ny - hy + 1 : ny] if hy > 1 else np.r_[0:1]
    ox = np.r_[0:hx, 2 * hx - hx + 1 : 2 * hx] if hx > 1 else np.r_[0:1]
    oy = np.r_[0:hy, 2 * hy - hy + 1 : 2 * hy] if hy > 1 else np.r_[0:1]
    out[np.ix_(ox, oy)] = c[np.ix_(ix, iy)]
    return out


def _grid(depth, Lx, Ly):
    """``(h_hat, (nx, ny))``: the depth's coefficients on the coarsest grid that resolves
    it, or an InputError with the tail that the finest grid leaves."""
    side = GRID_START
    while True:
        scale = side / min(Lx, Ly)
        nx, ny = (max(8, 2 * math.ceil(L * scale / 2)) for L in (Lx, Ly))
        x = np.arange(nx) * (Lx / nx)
        y = np.arange(ny) * (Ly / ny)
        X, Y = np.meshgrid(x, y, indexing="ij")
        h = np.broadcast_to(np.asarray(depth(X, Y), float), X.shape)
        h_hat = np.fft.fft2(h)
        a = np.abs(h_hat)
        a[0, 0] = 0.0
        top = float(a.max())
        mx = np.abs(np.fft.fftfreq(nx, 1.0 / nx))[:, None]
        my = np.abs(np.fft.fftfreq(ny, 1.0 / ny))[None, :]
        tail = (
            float(np.max(np.where((mx > nx / 3) | (my > ny / 3), a, 0.0))) / top if top > 0 else 0.0
        )
        if tail <= SPECTRAL_TAIL:
            return h_hat, (nx, ny), tail
        if 2 * side > GRID_MAX or 4 * nx * ny > 2**22:
            if tail <= SPECTRAL_ACCEPT:
                return h_hat, (nx, ny), tail
            raise InputError(
                f"initial.balance: the depth is not smooth enough to balance spectrally: on "
                f"a {nx} x {ny} grid its Fourier coefficients past a third of the band are "
                f"still {tail:.2g} of the largest (at most {SPECTRAL_ACCEPT:g} is needed); "
                "a depth that jumps at the box's edges or has features far below the grid "
                "spacing cannot be balanced; write it periodic and smooth, or give u and v"
            )
        side *= 2


def balanced_velocity(depth, kind, Lx, Ly, c0, f0):
    """The velocity ``initial.balance=kind`` derives from ``depth(x, y)``, as a
    :class:`BalancedVelocity`; an InputError says why there is none."""
    if f0 == 0:
        raise InputError(
            f"initial.balance={kind!r} needs physics.f0 != 0 (without rotation "
            "there is no geostrophic balance; a round vortex at f0 = 0 is the "
            "balanced_vortex preset's cyclostrophic one)"
        )
    h_hat, (nx, ny), tail = _grid(depth, Lx, Ly)
    # coefficients below ROUNDING of the mean's are the samples' rounding, which the
    # derivatives would amplify by k^2, not the field
    h_hat[np.abs(h_hat) < ROUNDING * abs(h_hat[0, 0])] = 0.0
    h_hat[0, 0] = 0.0
    psi = c0 / f0 * h_hat
    iterations = 0
    if kind == "gradient_wind":
        psi, iterations = _nonlinear_balance(h_hat, Lx, Ly, c0, f0)
    return BalancedVelocity(psi, Lx, Ly, (nx, ny), iterations, tail)


def _nonlinear_balance(h_hat, Lx, Ly, c0, f0):
    """``(psi_hat, newton_steps)`` of the nonlinear balance equation on the grid of
    ``h_hat``: ``F(psi) = f0 lap(psi) + 2 (psi_xx psi_yy - psi_xy^2) - c0 lap(h) = 0``.

    Newton's method with GMRES (preconditioned by ``f0 lap``) on each linear step, and
    continuation in the anomaly: ``h = s h`` from ``s = 0`` (no flow) to 1, the step in s
    halved where Newton does not converge. The branch followed is therefore the regular
    one that starts geostrophic; where it folds (a high too strong for its rotation) the
    step shrinks below :data:`MIN_CONTINUATION_STEP` and the balance is refused.
    """
    nx, ny = h_hat.shape
    kx = 2 * np.pi * np.fft.fftfreq(nx, Lx / nx)[:, None]
    ky = 2 * np.pi * np.fft.fftfreq(ny, Ly / ny)[None, :]
    k2 = kx**2 + ky**2
    k2[0, 0] = 1.0

    def hessian(a_hat):
        return (
            np.fft.ifft2(-(kx**2) * a_hat).real,
            np.fft.ifft2(-(ky**2) * a_hat).real,
            np.fft.ifft2(-kx * ky * a_hat).real,
        )

    forcing = c0 * np.fft.ifft2(-k2 * h_hat).real  # c0 lap(h), zero mean

    def residual(psi_hat, s):
        """F and the Hessian; F relative to its largest term (its rounding's scale)."""
        xx, yy, xy = hessian(psi_hat)
        terms = (f0 * (xx + yy), 2.0 * (xx * yy - xy**2), s * forcing)
        scale = max(float(np.max(np.abs(t))) for t in terms) or 1.0
        return terms[0] + terms[1] - terms[2], scale, (xx, yy, xy)

    def newton(psi_hat, s):
        last = math.inf
        for step in range(1, NEWTON_STEPS + 1):
            r, scale, (xx, yy, xy) = residual(psi_hat, s)
            norm = float(np.max(np.abs(r))) / scale
            if norm <= NEWTON_TOL or (norm <= NEWTON_FLOOR and norm > 0.5 * last):
                return psi_hat, step  # converged, or at the rounding floor
            if not math.isfinite(norm) or norm > 0.9 * last:
                return None, step
            last = norm

            def apply(w, xx=xx, yy=yy, xy=xy):  # J (f0 lap)^-1 w, on zero-mean grids
                work[0] += 1
                if work[0] > MAX_PRODUCTS:
                    raise _OutOfWork
                d_hat = -np.fft.fft2(w.reshape(nx, ny)) / (f0 * k2)
                d_hat[0, 0] = 0.0
                dxx, dyy, dxy = hessian(d_hat)
                out = f0 * (dxx + dyy) + 2.0 * (yy * dxx + xx * dyy - 2.0 * xy * dxy)
                return out.ravel()

            op = LinearOperator((nx * ny, nx * ny), matvec=apply, dtype=float)
            try:
                w, info = gmres(
                    op, -r.ravel(), rtol=1e-6, atol=GMRES_FLOOR * scale, restart=60, maxiter=3
                )
            except _OutOfWork:
                return None, step
            if info < 0 or not np.all(np.isfinite(w)):
                return None, step
            d_hat = -np.fft.fft2(w.reshape(nx, ny)) / (f0 * k2)
            d_hat[0, 0] = 0.0
            psi_hat = psi_hat + d_hat
        return None, NEWTON_STEPS

    geostrophic = c0 / f0 * h_hat
    psi, s, ds, total, work = np.zeros_like(h_hat), 0.0, 1.0, 0, [0]
    while s < 1.0:
        target = min(1.0, s + ds)
        guess = geostrophic * target if s == 0 else psi * (target / s)
        found, steps = newton(guess, target)
        total += steps
        if found is None:
            ds /= 2
            if ds < MIN_CONTINUATION_STEP or work[0] > MAX_PRODUCTS:
                raise InputError(
                    _no_balance(s, f0 * f0 + 2.0 * forcing, np.fft.ifft2(h_hat).real, Lx, Ly)
                )
            continue
        psi, s, ds = found, target, min(1.0, 2 * ds)
    return psi, total


def _no_balance(reached, ellipticity, anomaly, Lx, Ly):
    """The refusal of a gradient-wind balance followed only to ``reached`` of the anomaly;
    ``ellipticity`` is ``f0^2 + 2 c0 lap(h)`` and ``anomaly`` is ``h - mean h`` on the grid."""
    nx, ny = ellipticity.shape
    worst = np.unravel_index(np.argmin(ellipticity), ellipticity.shape)
    where = (
        f"f0^2 + 2 c0 lap(h) is {ellipticity[worst]:.3g} at x={worst[0] * Lx / nx:.4g}, "
        f"y={worst[1] * Ly / ny:.4g}"
    )
    if ellipticity[worst] > 0 or anomaly[worst] > 0:
        why = (
            f"{where}, on a high: a high too strong for physics.f0 has no gradient-wind "
            "balance (a round Gaussian of amplitude A and radius R needs f0^2 > "
            "8 c0 A / R^2)"
        )
    else:
        why = (
            f"{where}: where it is negative the balance equation is not elliptic, and "
            "strong lows there (a geostrophic Rossby number of a few: 2.1 is solved, "
            "8.6 is not) are beyond this solver; "
            "for one round vortex use the balanced_vortex preset, whose gradient wind "
            "is exact"
        )
    return (
        f"initial.balance='gradient_wind': the nonlinear balance could be followed "
        f"from a weak anomaly only to {reached:.3g} of the given one; {why}; weaken the "
        "anomaly, or use 'geostrophic'"
    )

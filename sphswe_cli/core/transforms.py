"""The kernels' 2-D Fourier transforms ``What(k)``, one implementation for the whole core.

``What(k) = int W(x) e^{-i kappa.x} dx`` depends on ``k = |kappa|`` alone. The periodic
kernels are defined by it, in closed form; a compact (or truncated) kernel's is the Hankel
transform ``2 pi int_0^s W(r) J0(k r) r dr`` (:func:`hankel`: Gauss–Legendre panels and
scipy's ``J0``, about 1e-15 absolute), tabulated as a piecewise Chebyshev interpolant
(:class:`HankelTable`) so that millions of wave numbers cost a few thousand quadratures.

:mod:`.spectral` weights its Fourier modes by :func:`transform` and cuts the series where
it has fallen below the tolerance; :mod:`.stability` takes the continuum dispersion
``omega^2 = f0^2 + c0 H k^2 What(k)`` and a periodic kernel's dynamical matrix from it.
"""

import math

import numba as nb
import numpy as np
from scipy.special import j0

from .kernels import PERIODIC_GAUSSIAN, PERIODIC_IMQ

#: the Hankel quadrature's absolute rounding floor (``What(0) = 1``): a tabulated transform
#: below it is rounding, not the kernel
HANKEL_FLOOR = 1e-15

_CHEB_NODES = 16  # Chebyshev nodes per panel of the tabulated transforms


def transform(kernel, k):
    """The 2-D Fourier transform of a kernel as a function of the wave number.

    In closed form for the periodic kernels (the IMQ's ``k = 0`` value is 1: its divergent
    mean is replaced by the mean depth); for the others (compact, or truncated with a
    cut-off) the Hankel transform ``2 pi int_0^s W(r) J0(k r) r dr``, tabulated on
    ``[0, max k]`` (:class:`HankelTable`, within 1e-13 of :func:`hankel`).

    Parameters
    ----------
    kernel : Kernel
        Any kernel (:func:`~.kernels.make_kernel`).
    k : array_like
        Wave numbers ``|kappa| >= 0``, in inverse box units, of any shape.

    Returns
    -------
    ndarray
        ``What(k)``, float64, of the shape of ``k`` (``What(0) = 1``).
    """
    k = np.asarray(k, dtype=np.float64)
    if kernel.kind == PERIODIC_GAUSSIAN:
        width, order = kernel.params[0], int(kernel.params[1] or 2)
        a = 0.25 * (k * width) ** 2
        series = np.ones_like(a)
        term = np.ones_like(a)
        for n in range(1, order // 2):  # sum_{n<m} a^n/n!, order = 2m
            term = term * a / n
            series = series + term
        return np.exp(-a) * series
    if kernel.kind == PERIODIC_IMQ:
        # psi = ((r/R)^2 + c^2)^(-1/2) over the area 2 pi c R^2 (W(0) is a Gaussian's of
        # width c R): a transform of k c R alone, so the run is free of the length unit
        R, c = kernel.params[0], kernel.params[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.exp(-c * R * k) / (c * R * k)
        return np.where(k > 0.0, out, 1.0)
    return HankelTable(kernel, float(np.max(k, initial=0.0))).evaluate(k)


def hankel(kernel, k):
    """The Hankel transform of a compact (or truncated) kernel, by quadrature.

    ``2 pi int_0^s W(r) J0(k r) r dr`` by Gauss–Legendre panels in ``r`` (an even number,
    so that one edge falls on ``s/2``, the cubic spline's kink) fine enough for the fastest
    oscillation of ``J0(k r)``; about 1e-15 absolute (:data:`HANKEL_FLOOR`).

    Parameters
    ----------
    kernel : Kernel
        A kernel with a finite support or cut-off ``s`` (not a periodic one).
    k : array_like
        Wave numbers ``>= 0``; taken as a flat array.

    Returns
    -------
    ndarray
        ``What(k)``, float64, one-dimensional.
    """
    k = np.atleast_1d(np.asarray(k, dtype=np.float64))
    s = kernel.support
    panels = 2 * max(4, int(math.ceil(float(np.max(k, initial=0.0)) * s / 60.0)))
    xg, wg = np.polynomial.legendre.leggauss(32)
    edges = np.linspace(0.0, s, panels + 1)
    half = 0.5 * (edges[1:] - edges[:-1])
    mid = 0.5 * (edges[1:] + edges[:-1])
    r = (mid[:, None] + half[:, None] * xg[None, :]).ravel()
    weight = 2.0 * math.pi * kernel.value(r) * r * (half[:, None] * wg[None, :]).ravel()
    out = np.empty(k.size)
    chunk = max(1, 2**22 // r.size)
    for i in range(0, k.size, chunk):
        out[i : i + chunk] = j0(np.outer(k[i : i + chunk], r)) @ weight
    return out


class HankelTable:
    """:func:`hankel` on ``[0, kmax]`` as a piecewise Chebyshev interpolant.

    Panels of width ``2/s``, 16 nodes each: the transform of a kernel of support ``s`` is
    an entire function of exponential type ``s``, which such panels resolve to rounding, and
    a mode grid of millions of wave numbers then costs a few thousand quadratures.

    Parameters
    ----------
    kernel : Kernel
        A kernel with a finite support or cut-off (not a periodic one).
    kmax : float
        The largest wave number the table holds (beyond it, its last panel extrapolates).
    """

    def __init__(self, kernel, kmax):
        s = kernel.support
        self.dk = 2.0 / s
        self.panels = int(math.floor(kmax / self.dk)) + 1
        n = _CHEB_NODES
        theta = math.pi * (np.arange(n) + 0.5) / n
        t = np.cos(theta)  # nodes of the first kind on [-1, 1]
        lo = np.arange(self.panels) * self.dk
        nodes = (lo[:, None] + 0.5 * self.dk * (t[None, :] + 1.0)).ravel()
        values = hankel(kernel, nodes).reshape(self.panels, n)
        # coefficients c_j = (2 - delta_j0)/n sum_m f(t_m) cos(j theta_m)
        basis = np.cos(np.outer(np.arange(n), theta))
        self.coef = (values @ basis.T) * (2.0 / n)
        self.coef[:, 0] *= 0.5

    def evaluate(self, k):
        """The tabulated transform at wave numbers ``k``.

        Parameters
        ----------
        k : array_like
            Wave numbers in ``[0, kmax]``, of any shape.

        Returns
        -------
        ndarray
            ``What(k)``, float64, of the shape of ``k``.
        """
        k = np.asarray(k, dtype=np.float64)
        out = np.empty(k.size)
        _chebyshev_panels(self.coef, self.dk, np.ascontiguousarray(k).ravel(), out)
        return out.reshape(k.shape)


@nb.njit(cache=True, parallel=True)
def _chebyshev_panels(coef, dk, k, out):
    """Clenshaw's sum of each ``k``'s panel (``k`` beyond the table: its last panel)."""
    last = coef.shape[0] - 1
    n = coef.shape[1]
    for i in nb.prange(k.size):
        p = min(int(k[i] / dk), last)
        t = 2.0 * (k[i] - p * dk) / dk - 1.0
        b1 = 0.0
        b2 = 0.0
        for j in range(n - 1, 0, -1):
            b1, b2 = 2.0 * t * b1 - b2 + coef[p, j], b1
        out[i] = t * b1 - b2 + coef[p, 0]


def fourier_reach(kernel):
    """A wave number beyond which a periodic kernel's transform is below 1e-17 of its peak.

    Parameters
    ----------
    kernel : Kernel
        A periodic kernel (``periodic_gaussian`` of any order, or ``periodic_imq``).

    Returns
    -------
    float
        The wave number, in inverse box units.
    """
    if kernel.kind == PERIODIC_GAUSSIAN:
        # exp(-a) a^(m-1)/(m-1)! < 1e-17 of the peak: a = 17 ln 10 + 5 (m - 1) is enough
        # for m <= 4 (order 8)
        a = 17.0 * math.log(10.0) + 5.0 * (int(kernel.params[1] or 2) // 2 - 1)
        return 2.0 * math.sqrt(a) / kernel.params[0]
    return 17.0 * math.log(10.0) / (kernel.params[0] * kernel.params[1])  # the IMQ's c R

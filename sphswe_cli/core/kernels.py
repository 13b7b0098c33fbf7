"""Smoothing kernels ``W(r) = w(r/s) / s**2`` in the plane (``docs/model.md``, section 2).

Every kernel is written in the dimensionless radius ``q = r/s``, where ``s`` is the support
(compact kernels) or cut-off radius (truncated global kernels), and normalised so that
``∫ W dx = 2 pi ∫_0^1 w(q) q dq = 1``. The core needs two scalar functions, both taken of
``q2 = q**2`` (the Gaussian and the IMQ then need no square root) and computed in the float
type ``F`` (``np.float64``, or ``np.float32`` for a float32 run: every constant is cast, so
no operation is promoted to double):

* ``kernel_w(kind, q2, p, F)``, the dimensionless value ``w(q)``, giving the depth (3.2);
* ``kernel_f(kind, q2, p, F)`` = ``w'(q) / q``, finite at ``q = 0`` for every kernel here, so
  a gradient is ``grad W(x) = kernel_f(|x|^2/s^2) * x / s**4`` with no division by ``r``.

Both return exactly 0 for ``q2 >= 1`` (a select, not a branch). The gather loops clamp
``q2`` to 1 instead of testing ``r < s``: a far candidate then adds an exact zero, and the
loop has no data-dependent branch, so it vectorises.

``kind`` is a small integer; the gathers are specialised on it at compile time (closure
constants of the factories in :mod:`.forces`, :mod:`.interpolate` and :mod:`.loops`), so the
switch below folds away and the kernel's formula is inlined. The Gaussian's exponential is
:func:`exp_neg`, a polynomial, because numba's ``math.exp`` is a library call that keeps a
loop from vectorising.

The truncated kernels (Gaussian, inverse multiquadric) use a shifted-force correction in
``q**2``: ``w_t(q) = g(q) - g(1) - (q**2 - 1) g'(1) / 2``, so that ``w_t(1) = w_t'(1) = 0``
(value and force continuous at the cut-off) while ``w_t`` stays a smooth function of ``q**2``
at the origin. The normalisation of the truncated kernel is then computed in closed form.
"""

import inspect
import math
import os
import zlib

import numba as nb
import numpy as np

WENDLAND_C2 = 0
WENDLAND_C4 = 1
CUBIC_SPLINE = 2
GAUSSIAN = 3
IMQ = 4
#: the global periodic kernels, defined by their Fourier series (:mod:`.spectral` only)
PERIODIC_GAUSSIAN = 5
PERIODIC_IMQ = 6
#: the truncated Gaussians of order 4, 6 and 8 (``gaussian`` with ``order``): a Gaussian
#: times a Laguerre polynomial, whose transform is ``exp(-a) sum_{n<m} a^n/n!``
GAUSSIAN_4 = 7
GAUSSIAN_6 = 8
GAUSSIAN_8 = 9
#: kind of the truncated Gaussian of each order
GAUSSIAN_KINDS = {2: GAUSSIAN, 4: GAUSSIAN_4, 6: GAUSSIAN_6, 8: GAUSSIAN_8}
#: the orders a Gaussian kernel may have (``kernel.order``)
ORDERS = tuple(GAUSSIAN_KINDS)

_PI = math.pi
PARAMS = 8  # length of every kernel's parameter tuple


def _source_stamp():
    """A checksum of the sources that the gathers inline. Numba's cache notices a change
    of a cached function's own file only, not of the functions it inlines from others; the
    gathers capture this stamp as a closure value, which numba's cache key includes, so an
    edited kernel is never served from a stale cache."""
    here = os.path.dirname(os.path.abspath(__file__))
    crc = 0
    for name in ("kernels.py", "neighbours.py", "forces.py"):
        with open(os.path.join(here, name), "rb") as f:
            crc = zlib.crc32(f.read(), crc)
    return crc


SOURCE_STAMP = _source_stamp()

#: fastmath flags of the gathers: reassociation and contraction let LLVM vectorise the
#: pair sums; no ``nnan``/``ninf``, so that NaN and infinity propagate and are caught
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}

#: the float type of each arithmetic precision of the core (``precision`` of a scenario)
FLOAT_TYPES = {"float64": np.float64, "float32": np.float32}

#: :func:`exp_neg` clamps its argument here (``exp(-64)`` = 1.6e-28)
EXP_NEG_MAX = 64.0


@nb.njit(cache=True, inline="always", fastmath=FAST)
def exp_neg(x, F):
    """``exp(-x)`` for ``x >= 0`` in the float type ``F``, with no library call and no inner
    loop, so that a pair loop calling it vectorises (numba's ``math.exp`` is a scalar call
    without Intel's SVML): ``exp(-x) = exp(-x / 128)**128``, the small exponential
    (argument ``y`` at most 1/2) by its polynomial interpolant at the Chebyshev points of
    ``[0, 1/2]`` (coefficients from a 50-digit solve, written out in Horner form), then
    squared seven times. Degree 10 in float64 (relative error 2.2e-16 on ``[0, 1/2]``, as
    Taylor's degree 16; below 1e-13 overall for ``x <= EXP_NEG_MAX`` = 64, the squarings
    doubling the error each time), degree 5 in float32 (1.3e-8 on ``[0, 1/2]``, below float32
    rounding). Beyond 64 the value stays ``exp(-64)``, a tail 1.6e-28 below the peak that no
    sum resolves.

    Parameters
    ----------
    x : float
        The argument, ``>= 0``, of the type ``F``.
    F : type
        ``np.float64`` or ``np.float32``: the float type of every constant and of the result.

    Returns
    -------
    float
        ``exp(-min(x, EXP_NEG_MAX))`` in the type ``F``.
    """
    y = min(x, F(EXP_NEG_MAX)) * F(1.0 / 128.0)
    if F(0.1) == 0.1:  # float64 (folds away at compile time)
        e = F(2.1489623463155237e-07)
        e = e * y + F(-2.6867625024636036e-06)
        e = e * y + F(2.4756298103111157e-05)
        e = e * y + F(-0.00019839406612992203)
        e = e * y + F(0.0013888839425077668)
        e = e * y + F(-0.00833333248783924)
        e = e * y + F(0.041666666576420694)
        e = e * y + F(-0.16666666666104085)
        e = e * y + F(0.49999999999982)
        e = e * y + F(-0.9999999999999978)
        e = e * y + F(1.0)
    else:
        e = F(-0.006504507302585644)
        e = e * y + F(0.0406822005220916)
        e = e * y + F(-0.16641667401368868)
        e = e * y + F(0.4999710205703791)
        e = e * y + F(-0.9999987645338653)
        e = e * y + F(0.999999991429106)
    e = e * e
    e = e * e
    e = e * e
    e = e * e
    e = e * e
    e = e * e
    e = e * e
    return e


@nb.njit(cache=True, inline="always", fastmath=FAST)
def reciprocal_half_1(s, F, sign):
    """``sign / s`` for ``1/2 <= s <= 1`` and ``sign`` +1 or -1, without a division (a
    vector division shares the divider with the square root, and a pair loop that needs both
    runs at the divider's pace): the quadratic estimate ``y0`` with ``1 - s y0 =
    T3(4s - 3) / 99`` (Chebyshev's T3, so the relative error is at most 1/99), refined by
    steps of third order ``y (1 + e + e^2)``, ``e = 1 - s y``, which cube the error: two
    in float64 (1e-18), one of fourth order ``y (1 + e + e^2 + e^3)`` in float32 (1e-8).
    The result is the rounded quotient to within an ulp or two, in eight multiply-adds
    (float64); the sign rides on the estimate's coefficients at no cost.

    Parameters
    ----------
    s : float
        The divisor, ``1/2 <= s <= 1``, of the type ``F``.
    F : type
        ``np.float64`` or ``np.float32``.
    sign : float
        +1 or -1, of the type ``F``.

    Returns
    -------
    float
        ``sign / s`` in the type ``F``.
    """
    one = F(1.0)
    y = sign * F(420.0 / 99.0) - s * (sign * F(576.0 / 99.0) - s * (sign * F(256.0 / 99.0)))
    e = one - sign * s * y
    if F(0.1) == 0.1:  # float64
        y = y + y * (e + e * e)
        e = one - sign * s * y
        y = y + y * (e + e * e)
    else:
        y = y + y * (e + e * (e + e * e))
    return y


@nb.njit(cache=True, inline="always", fastmath=FAST)
def laguerre(kind, t, F):
    """``(P(t), P'(t) - P(t))`` of a high-order Gaussian ``g = exp(-t) P(t)``: ``P`` the
    generalised Laguerre polynomial ``L^(1)_{m-1}``, and ``P' - P = -L^(2)_{m-1}`` (so that
    ``dg/dt = exp(-t) (P' - P)``), for the order ``2m`` of ``kind`` (folds away at compile
    time).

    Parameters
    ----------
    kind : int
        :data:`GAUSSIAN_4`, :data:`GAUSSIAN_6` or :data:`GAUSSIAN_8`.
    t : float
        ``r^2 / l^2`` (dimensionless, ``l`` the width), of the type ``F``.
    F : type
        ``np.float64`` or ``np.float32``.

    Returns
    -------
    P, dP : float
        ``P(t)`` and ``P'(t) - P(t)``, of the type ``F``.
    """
    if kind == GAUSSIAN_4:
        return F(2.0) - t, t - F(3.0)
    if kind == GAUSSIAN_6:
        return (F(3.0) + t * (F(-3.0) + F(0.5) * t), F(-6.0) + t * (F(4.0) + F(-0.5) * t))
    # GAUSSIAN_8
    return (
        F(4.0) + t * (F(-6.0) + t * (F(2.0) + F(-1.0 / 6.0) * t)),
        F(-10.0) + t * (F(10.0) + t * (F(-2.5) + F(1.0 / 6.0) * t)),
    )


@nb.njit(cache=True, inline="always", fastmath=FAST)
def cut_polynomial(kind, u, p, F):
    """``(C(u), C'(u))``: the polynomial in ``u = q**2`` that a high-order Gaussian's cut
    subtracts, of degree ``m`` (order ``2m``), coefficients ``p[2:3+m]`` from the constant
    up (:func:`_gaussian_high`).

    Parameters
    ----------
    kind : int
        :data:`GAUSSIAN_4`, :data:`GAUSSIAN_6` or :data:`GAUSSIAN_8`.
    u : float
        ``q**2``, of the type ``F``.
    p : tuple of float
        The kernel's constants (:attr:`Kernel.params`), of the type ``F``.
    F : type
        ``np.float64`` or ``np.float32``.

    Returns
    -------
    C, dC : float
        ``C(u)`` and ``dC/du``, of the type ``F``.
    """
    if kind == GAUSSIAN_4:
        return (p[2] + u * (p[3] + u * p[4]), p[3] + u * (F(2.0) * p[4]))
    if kind == GAUSSIAN_6:
        return (
            p[2] + u * (p[3] + u * (p[4] + u * p[5])),
            p[3] + u * (F(2.0) * p[4] + u * (F(3.0) * p[5])),
        )
    return (
        p[2] + u * (p[3] + u * (p[4] + u * (p[5] + u * p[6]))),
        p[3] + u * (F(2.0) * p[4] + u * (F(3.0) * p[5] + u * (F(4.0) * p[6]))),
    )


@nb.njit(cache=True, inline="always", fastmath=FAST)
def kernel_w(kind, q2, p, F):
    """Dimensionless kernel value ``w(q)`` at ``q2 = q**2`` (exactly 0 for ``q2 >= 1``), in
    the float type ``F`` (``np.float64`` or ``np.float32``: every constant is cast, so a
    float32 sum stays in float32; ``q2`` and ``p`` are of type ``F``).

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`Kernel.kind`); folds away at compile time.
    q2 : float
        ``(r / s)**2 >= 0``, ``s`` the support, of the type ``F``.
    p : tuple of float
        The kernel's constants in the type ``F`` (:meth:`Kernel.params_in`).
    F : type
        ``np.float64`` or ``np.float32``.

    Returns
    -------
    float
        ``w(q)``, dimensionless (``W(r) = w(r/s) / s**2``), of the type ``F``.
    """
    one = F(1.0)
    if kind == WENDLAND_C2:
        q = math.sqrt(q2)
        t = one - q
        t2 = t * t
        w = p[0] * t2 * t2 * (one + F(4.0) * q)
    elif kind == WENDLAND_C4:
        q = math.sqrt(q2)
        t = one - q
        t2 = t * t
        w = p[0] * t2 * t2 * t2 * (one + F(6.0) * q + F(35.0 / 3.0) * q2)
    elif kind == CUBIC_SPLINE:
        # p = (N, 0, ...): w = N (2-u)^3/4 - N (1-u)^3 [u < 1], u = 2q, as two clamped cubes
        # (no branch: the loop vectorises)
        u = F(2.0) * math.sqrt(q2)
        t = F(2.0) - u
        s = max(one - u, F(0.0))
        w = p[0] * (F(0.25) * t * t * t - s * s * s)
    elif kind == GAUSSIAN:
        # p = (1/N, 1/beta**2, g(1), 0, 0, 0)
        w = p[0] * (exp_neg(q2 * p[1], F) - p[2] + (q2 - one) * p[2] * p[1])
    elif kind == GAUSSIAN_4 or kind == GAUSSIAN_6 or kind == GAUSSIAN_8:
        # p = (1/N, 1/beta**2, the cut polynomial C's coefficients), g(u) = exp(-t) P(t)
        t = q2 * p[1]
        poly, _ = laguerre(kind, t, F)
        cut, _ = cut_polynomial(kind, q2, p, F)
        w = p[0] * (exp_neg(t, F) * poly - cut)
    else:
        # IMQ: p = (1/N, 1/rho**2, c**2, g(1), 0, 0), g(q) = (q**2/rho**2 + c**2)**-1/2
        g1 = p[3]
        dg1 = -p[1] * g1 * g1 * g1  # g'(1) for q = 1
        w = p[0] * (one / math.sqrt(q2 * p[1] + p[2]) - g1 - F(0.5) * (q2 - one) * dg1)
    return w if q2 < one else F(0.0)


@nb.njit(cache=True, inline="always", fastmath=FAST)
def kernel_f(kind, q2, p, F):
    """``w'(q) / q`` at ``q2 = q**2``, finite at the origin (exactly 0 for ``q2 >= 1``), in
    the float type ``F`` (see :func:`kernel_w`).

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`Kernel.kind`); folds away at compile time.
    q2 : float
        ``(r / s)**2 >= 0``, ``s`` the support, of the type ``F``.
    p : tuple of float
        The kernel's constants in the type ``F`` (:meth:`Kernel.params_in`).
    F : type
        ``np.float64`` or ``np.float32``.

    Returns
    -------
    float
        ``w'(q) / q``, dimensionless (``grad W(x)`` is it times ``x / s**4``), of the type ``F``.
    """
    one = F(1.0)
    if kind == WENDLAND_C2:
        t = one - math.sqrt(q2)
        f = F(-20.0) * p[0] * t * t * t
    elif kind == WENDLAND_C4:
        q = math.sqrt(q2)
        t = one - q
        t2 = t * t
        f = F(-56.0 / 3.0) * p[0] * t2 * t2 * t * (one + F(5.0) * q)
    elif kind == CUBIC_SPLINE:
        # p = (N, sqrt(6 N)): -6 N (2 - 3q) inside q < 1/2, -6 N (1 - q)^2 / q beyond, in
        # multiply-adds (docs/performance.md, "The cubic spline's gather", has the why)
        q = math.sqrt(min(q2, one))
        t = p[1] - p[1] * q
        inner = F(-12.0) * p[0] + F(18.0) * p[0] * q
        outer = t * t * reciprocal_half_1(q, F, F(-1.0))
        return outer if q >= F(0.5) else inner
    elif kind == GAUSSIAN:
        f = F(-2.0) * p[0] * p[1] * (exp_neg(q2 * p[1], F) - p[2])
    elif kind == GAUSSIAN_4 or kind == GAUSSIAN_6 or kind == GAUSSIAN_8:
        # w'(q)/q = 2 dw/du, u = q**2
        t = q2 * p[1]
        _, dpoly = laguerre(kind, t, F)
        _, dcut = cut_polynomial(kind, q2, p, F)
        f = F(2.0) * p[0] * (p[1] * exp_neg(t, F) * dpoly - dcut)
    else:
        g1 = p[3]
        g = one / math.sqrt(q2 * p[1] + p[2])
        f = -p[0] * p[1] * (g * g * g - g1 * g1 * g1)
    return f if q2 < one else F(0.0)


@nb.njit(cache=True)
def kernel_w_array(kind, q, p):
    """Vectorised :func:`kernel_w` over an array of ``q >= 0`` (zero beyond the support).

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`Kernel.kind`).
    q : ndarray
        Dimensionless radii ``r / s``, float64, any shape.
    p : tuple of float
        The kernel's constants (:attr:`Kernel.params`, float64).

    Returns
    -------
    ndarray
        ``w(q)``, float64, of the shape of ``q``.
    """
    out = np.empty(q.size)
    for i in range(q.size):
        qi = q.flat[i]
        out[i] = kernel_w(kind, qi * qi, p, np.float64)
    return out.reshape(q.shape)


@nb.njit(cache=True)
def kernel_f_array(kind, q, p):
    """Vectorised :func:`kernel_f` over an array of ``q >= 0`` (zero beyond the support).

    Parameters
    ----------
    kind : int
        The kernel's formula (:attr:`Kernel.kind`).
    q : ndarray
        Dimensionless radii ``r / s``, float64, any shape.
    p : tuple of float
        The kernel's constants (:attr:`Kernel.params`, float64).

    Returns
    -------
    ndarray
        ``w'(q) / q``, float64, of the shape of ``q``.
    """
    out = np.empty(q.size)
    for i in range(q.size):
        qi = q.flat[i]
        out[i] = kernel_f(kind, qi * qi, p, np.float64)
    return out.reshape(q.shape)


class Kernel:
    """A normalised radial kernel with support (or cut-off) radius ``support``.

    Build one with :func:`make_kernel`. ``params`` is the tuple of constants the numba
    functions take; ``kind`` the integer that selects the formula.

    Parameters
    ----------
    name : str
        Its key in :data:`KERNELS`.
    kind : int
        The integer that selects its formula (:data:`WENDLAND_C2`, ...).
    support : float
        Support or cut-off radius ``s`` (> 0), in box units.
    params : sequence of float
        The constants of its formula; stored as the float tuple :attr:`params`, padded with
        zeros to :data:`PARAMS` entries.
    compact : bool
        Whether it vanishes beyond ``support`` by its formula (not by a cut-off).
    description : str
        A line or two for the kernel's listing.
    """

    #: a global kernel on the periodic box, defined by its Fourier series: it has no
    #: real-space formula here and is summed by :mod:`.spectral` alone
    periodic = False

    #: the order of the kernel's smoothing bias: ``1 - What(k) = O(k^order)`` (a
    #: high-order Gaussian's ``kernel.order``; 2 for every other kernel)
    order = 2

    def __init__(self, name, kind, support, params, compact, description):
        if not support > 0.0:
            raise ValueError(f"kernel support must be positive, got {support!r}")
        self.name = name
        self.kind = int(kind)
        self.support = float(support)
        params = tuple(float(v) for v in params)
        # one tuple type for every kernel (the gathers compile once per kernel kind)
        self.params = params + (0.0,) * (PARAMS - len(params))
        self.compact = bool(compact)
        self.description = description

    def params_in(self, precision):
        """:attr:`params` as a tuple of the float type of ``precision`` (what a gather of
        that precision takes).

        Parameters
        ----------
        precision : {"float64", "float32"}
            The arithmetic precision of the gather.

        Returns
        -------
        tuple of float
            :data:`PARAMS` constants, ``float`` for "float64", ``np.float32`` for "float32".
        """
        if precision == "float64":
            return self.params
        F = FLOAT_TYPES[precision]
        return tuple(F(v) for v in self.params)

    def _real_space(self):
        if self.periodic:
            raise ValueError(
                f"kernel {self.name!r} is defined by its Fourier series on the "
                "periodic box: it has no value at a distance (see spectral)"
            )

    def value(self, r):
        """``W(r)`` for an array of distances.

        Parameters
        ----------
        r : array_like
            Distances ``>= 0``, in box units, any shape.

        Returns
        -------
        ndarray
            ``W(r)``, float64, of the shape of ``r``, in 1/length**2 (0 beyond the support).

        Raises
        ------
        ValueError
            For a periodic kernel, which has no real-space formula.
        """
        self._real_space()
        r = np.asarray(r, dtype=np.float64)
        s = self.support
        return kernel_w_array(self.kind, r / s, self.params) / (s * s)

    def dvalue(self, r):
        """Radial derivative ``W'(r)``.

        Parameters
        ----------
        r : array_like
            Distances ``>= 0``, in box units, any shape.

        Returns
        -------
        ndarray
            ``W'(r)``, float64, of the shape of ``r``, in 1/length**3 (0 beyond the support).

        Raises
        ------
        ValueError
            For a periodic kernel, which has no real-space formula.
        """
        self._real_space()
        r = np.asarray(r, dtype=np.float64)
        s = self.support
        q = r / s
        return kernel_f_array(self.kind, q, self.params) * q / s**3

    def grad_factor(self, r):
        """``W'(r) / r``, so that ``grad W(x) = grad_factor(|x|) * x``.

        Parameters
        ----------
        r : array_like
            Distances ``>= 0``, in box units, any shape.

        Returns
        -------
        ndarray
            ``W'(r) / r``, float64, of the shape of ``r``, in 1/length**4 (finite at ``r = 0``,
            0 beyond the support).

        Raises
        ------
        ValueError
            For a periodic kernel, which has no real-space formula.
        """
        self._real_space()
        r = np.asarray(r, dtype=np.float64)
        s = self.support
        return kernel_f_array(self.kind, r / s, self.params) / s**4

    @property
    def truncation(self):
        """The untruncated kernel's value at the cut-off relative to its peak: 0 for the
        compact kernels, ``exp(-(s/l)^2)`` for the Gaussian, ``c / sqrt((s/R)^2 + c^2)``
        for the inverse multiquadric. What the shifted-force cut-off removes."""
        if self.kind == GAUSSIAN:
            return self.params[2]
        if self.kind in GAUSSIAN_KINDS.values():
            return self.cut_size
        if self.kind == IMQ:
            return self.params[3] * math.sqrt(self.params[2])
        return 0.0

    def __repr__(self):
        return f"Kernel({self.name!r}, support={self.support:g})"


def _wendland_c2(support):
    """Wendland C2: ``w = 7/pi (1-q)^4 (1+4q)``. Compact, C2, does not pair."""
    return Kernel(
        "wendland_c2", WENDLAND_C2, support, (7.0 / _PI, 0, 0, 0), True, _wendland_c2.__doc__
    )


def _wendland_c4(support):
    """Wendland C4: ``w = 9/pi (1-q)^6 (1 + 6q + 35/3 q^2)``. Compact, C4, does not pair."""
    return Kernel(
        "wendland_c4", WENDLAND_C4, support, (9.0 / _PI, 0, 0, 0), True, _wendland_c4.__doc__
    )


def _cubic_spline(support):
    """Cubic B-spline M4 with ``h = support/2``: ``w = 40/(7 pi) M4(2q)``. Pairs when wide."""
    norm = 40.0 / (7.0 * _PI)
    return Kernel(
        "cubic_spline",
        CUBIC_SPLINE,
        support,
        (norm, math.sqrt(6.0 * norm), 0, 0),
        True,
        _cubic_spline.__doc__,
    )


def _check_order(name, order):
    if order not in ORDERS:
        raise ValueError(
            f"{name} order must be one of {', '.join(map(str, ORDERS))}, got {order!r}"
        )
    return int(order)


def _laguerre_coefficients(m):
    """The coefficients of ``L^(1)_{m-1}(t)``, constant first."""
    return [(-1) ** i * math.comb(m, m - 1 - i) / math.factorial(i) for i in range(m)]


def _upper_gamma(n, T):
    """``int_T^inf t^n e^-t dt = n! e^-T sum_{j<=n} T^j / j!``."""
    return math.factorial(n) * math.exp(-T) * sum(T**j / math.factorial(j) for j in range(n + 1))


def _moment(m, j, T):
    """``int_0^T t^j e^-t L^(1)_{m-1}(t) dt`` for ``j < m``: the whole integral (1 for
    ``j = 0``, 0 for ``0 < j < m``: the vanishing moments) less the tail beyond ``T``."""
    coef = _laguerre_coefficients(m)
    return (1.0 if j == 0 else 0.0) - sum(c * _upper_gamma(n + j, T) for n, c in enumerate(coef))


def _gaussian(support, width=None, order=2):
    """Truncated Gaussian ``exp(-(r/l)^2)``, shifted-force cut-off at ``support``; of
    ``order`` 4, 6 or 8 the Gaussian times the Laguerre polynomial ``L^(1)_{m-1}(r^2/l^2)``
    (``order = 2m``), whose transform ``exp(-a) sum_{n<m} a^n/n!`` (``a = (k l)^2/4``) is
    positive and differs from 1 by ``O(a^m)`` (``docs/model.md`` §9).

    ``width`` is ``l``; by default a quarter of the cut-off (``exp(-16)`` at the cut-off).
    Cut at three widths the truncation (``exp(-9)``) leaves an error floor that no particle
    count removes (``docs/model.md`` §8).
    """
    order = _check_order("gaussian", order)
    if width is None:
        width = support / 4.0
    if not 0.0 < width:
        raise ValueError(f"gaussian width must be positive, got {width!r}")
    if order > 2:
        return _gaussian_high(support, width, order)
    beta2 = (width / support) ** 2
    # g(1) by the same exponential as the gathers'
    g1 = float(exp_neg(1.0 / beta2, np.float64))
    # N = int 2 pi q w_t dq = pi beta^2 (1 - g1) - pi g1 + pi g'(1)/4, g'(1) = -2 g1 / beta^2
    norm = _PI * beta2 * (1.0 - g1) - _PI * g1 - _PI * g1 / (2.0 * beta2)
    return Kernel(
        "gaussian", GAUSSIAN, support, (1.0 / norm, 1.0 / beta2, g1), False, _gaussian.__doc__
    )


def _gaussian_high(support, width, order):
    """The truncated Gaussian of ``order`` 4, 6 or 8 (see :func:`_gaussian`), cut at the
    support by subtracting the polynomial ``C(u)`` of degree ``m`` in ``u = q^2`` (order
    ``2m``) that keeps the value and the force continuous there (``C(1) = g(1)``,
    ``C'(1) = g'(1)``) and the moments ``int u^j w du`` of the cut kernel zero for
    ``0 < j < m``, as the uncut kernel's are: the cut costs no order
    (``docs/model.md`` §9)."""
    m = order // 2
    beta2 = (width / support) ** 2
    T = 1.0 / beta2
    kind = GAUSSIAN_KINDS[order]
    poly, dpoly = laguerre(kind, T, np.float64)
    e = math.exp(-T)
    g1 = e * float(poly)  # g(u = 1)
    dg1 = T * e * float(dpoly)  # dg/du at u = 1
    # int_0^1 u^j g(u) du = beta^(2j+2) int_0^T t^j e^-t P(t) dt
    gmom = [beta2 ** (j + 1) * _moment(m, j, T) for j in range(m)]
    rows = [[1.0] * (m + 1), [float(i) for i in range(m + 1)]]
    rhs = [g1, dg1]
    for j in range(1, m):
        rows.append([1.0 / (i + j + 1) for i in range(m + 1)])
        rhs.append(gmom[j])
    coef = np.linalg.solve(np.array(rows), np.array(rhs))
    # N = pi int_0^1 (g - C) du
    norm = _PI * (gmom[0] - sum(c / (i + 1) for i, c in enumerate(coef)))
    out = Kernel("gaussian", kind, support, (1.0 / norm, T, *coef), False, _gaussian.__doc__)
    out.order = order
    # what the cut subtracts, relative to the peak: its largest value on the support
    u = np.linspace(0.0, 1.0, 65)
    out.cut_size = float(np.max(np.abs(np.polyval(coef[::-1], u)))) / m
    return out


def _imq(support, R=None, c=1.0):
    """Truncated inverse multiquadric ``((r/R)^2 + c^2)^(-1/2)``, the paper's kernel.

    This is an approximation of the paper's global kernel: the IMQ decays like ``1/r``, so
    in the plane it cannot be normalised and on a periodic box its image sum diverges. Here it
    is cut off at ``support`` with a shifted-force correction (W and W' continuous) and the
    truncated kernel normalised to 1. The faithful periodic IMQ is its Fourier series
    (``docs/model.md``, section 8): the kernel ``periodic_imq``.
    """
    if R is None:
        R = support / 2.5
    if not (R > 0.0 and c > 0.0):
        raise ValueError(f"imq needs R > 0 and c > 0, got R={R!r}, c={c!r}")
    rho2 = (R / support) ** 2
    c2 = c * c
    g1 = 1.0 / math.sqrt(1.0 / rho2 + c2)
    dg1 = -(g1**3) / rho2
    integral = 2.0 * _PI * rho2 * (math.sqrt(1.0 / rho2 + c2) - c)
    norm = integral - _PI * g1 + _PI * dg1 / 4.0
    return Kernel("imq", IMQ, support, (1.0 / norm, 1.0 / rho2, c2, g1), False, _imq.__doc__)


class PeriodicKernel(Kernel):
    """A global kernel on the doubly periodic box, given by its 2-D Fourier transform
    ``What(k)`` (:func:`.spectral.transform`); its ``support`` is nominal (it sets the time
    step from a CFL number and the default width), not a cut-off.

    Parameters
    ----------
    name, kind, support, params, compact, description
        As for :class:`Kernel`; ``params`` is ``(width, order)`` for the periodic Gaussian and
        ``(R, c)`` for the periodic IMQ (lengths in box units).
    """

    periodic = True

    @property
    def truncation(self):
        """0: a periodic kernel is summed whole, with no cut-off."""
        return 0.0


def _periodic_gaussian(support, width=None, order=2):
    """Periodic Gaussian ``exp(-(r/l)^2) / (pi l^2)`` summed over all images: the
    untruncated kernel, ``What(k) = exp(-(k l)^2 / 4)``; of ``order`` 4, 6 or 8 (``2m``)
    ``What(k) = exp(-a) sum_{n<m} a^n/n!``, ``a = (k l)^2 / 4`` (the Gaussian times
    ``L^(1)_{m-1}(r^2/l^2)`` in real space).

    ``width`` is ``l``; by default a quarter of the nominal ``support``.
    """
    order = _check_order("periodic_gaussian", order)
    if width is None:
        width = support / 4.0
    if not 0.0 < width:
        raise ValueError(f"periodic_gaussian width must be positive, got {width!r}")
    out = PeriodicKernel(
        "periodic_gaussian",
        PERIODIC_GAUSSIAN,
        support,
        (width, order),
        False,
        _periodic_gaussian.__doc__,
    )
    out.order = order
    return out


def _periodic_imq(support, R=None, c=1.0):
    """The paper's inverse multiquadric ``psi = ((r/R)^2 + c^2)^(-1/2)`` on the periodic box,
    divided by the area ``2 pi c R^2`` (so that ``W(0) = 1 / (2 pi (c R)^2)``, the peak of a
    Gaussian of width ``c R``), by its Fourier series ``What(k) = exp(-c R k) / (c R k)``,
    the ``k = 0`` term (whose image sum diverges) replaced by the mean depth. A function of
    ``k c R`` alone: the same scenario in other length units is the same run. It cannot be
    normalised (``psi`` decays like ``1/r``), and long waves have ``omega^2 ~ k``
    (docs/model.md §2).

    ``R`` by default ``support / 2.5`` (the nominal ``support`` cuts nothing).
    """
    if R is None:
        R = support / 2.5
    if not (R > 0.0 and c > 0.0):
        raise ValueError(f"periodic_imq needs R > 0 and c > 0, got R={R!r}, c={c!r}")
    return PeriodicKernel(
        "periodic_imq", PERIODIC_IMQ, support, (R, c), False, _periodic_imq.__doc__
    )


KERNELS = {
    "wendland_c2": _wendland_c2,
    "wendland_c4": _wendland_c4,
    "cubic_spline": _cubic_spline,
    "gaussian": _gaussian,
    "imq": _imq,
    "periodic_gaussian": _periodic_gaussian,
    "periodic_imq": _periodic_imq,
}

#: kernels that exist only as Fourier series (``kernel.evaluation: spectral``)
PERIODIC = tuple(name for name, f in KERNELS.items() if f.__name__.startswith("_periodic"))

#: the keyword parameters of each kernel (``make_kernel(name, support, **params)``)
KERNEL_PARAMETERS = {
    name: tuple(p for p in inspect.signature(f).parameters if p != "support")
    for name, f in KERNELS.items()
}


#: the default support of each kernel, in mean particle spacings, chosen on the measured
#: work-precision front of the balanced vortex (docs/accuracy.md): the
#: Gaussian at 6 spacings (width 1.5, cut at 4 widths) is the accurate default. Wendland C2
#: keeps 2.5 (a stable gap of the hexagonal lattice, the benchmark's setting), the cubic
#: spline 2.4 (stable near h = 1.2 spacings), Wendland C4 5, and the truncated IMQ 5
#: (lattice-stable on the hexagonal lattice with R = support/2.5 at 3, 4, 5 and 6 spacings,
#: unstable at 2.5, 3.5, 4.5 and beyond 7). The periodic kernels' supports are nominal: the
#: periodic Gaussian's width is a quarter of it (1.5 spacings, as the truncated default's),
#: the periodic IMQ's R = support/2.5 (2 spacings)
DEFAULT_SUPPORT = {
    "wendland_c2": 2.5,
    "wendland_c4": 5.0,
    "cubic_spline": 2.4,
    "gaussian": 6.0,
    "imq": 5.0,
    "periodic_gaussian": 6.0,
    "periodic_imq": 5.0,
}

#: the default order of the kernels that have one. The periodic Gaussian of order 8 is the
#: default kernel: on the measured joint front of accuracy and fidelity (docs/model.md §9,
#: docs/accuracy.md) it reaches 6e-5 on the balanced vortex at 16,384
#: particles and keeps a balanced dipole and the demo's vortex free of noise for 30
#: inertial times. The truncated ``gaussian`` keeps order 2: its cut leaves a floor that
#: a higher order does not remove.
DEFAULT_ORDER = {"gaussian": 2, "periodic_gaussian": 8}

#: the periodic Gaussian's default width per order, in mean spacings: the measured best
#: width of each (the bias ``O(a^m)`` grows with the width, the noise that the transform
#: lets through falls with it); order 2 keeps a quarter of the nominal support
DEFAULT_PERIODIC_WIDTH = {2: None, 4: 2.0, 6: 2.5, 8: 3.5}


def make_kernel(name, support, **params):
    """Build the kernel ``name`` with support (cut-off) radius ``support``.

    Parameters
    ----------
    name : str
        One of :data:`KERNELS`.
    support : float
        Support radius (compact kernels) or cut-off radius (``gaussian``, ``imq``).
    **params
        ``width`` and ``order`` (2, 4, 6 or 8) for ``gaussian`` and
        ``periodic_gaussian``; ``R`` and ``c`` for ``imq`` and ``periodic_imq`` (lengths in
        box units).

    Returns
    -------
    Kernel
        The kernel: its ``kind``, ``params`` (what the numba sums take), ``support``,
        ``order`` and real-space functions (``value``, ``dvalue``, ``grad_factor``; none
        for a periodic kernel).
    """
    try:
        factory = KERNELS[name]
    except KeyError:
        raise ValueError(f"unknown kernel {name!r}; choose one of {sorted(KERNELS)}") from None
    return factory(support, **params)

"""Spectral evaluation of the SPH sums: the periodic kernel's Fourier series, summed at all
particles by non-uniform FFTs in O(N log N) whatever the kernel's width (docs/spectral.md).

On the box ``[0,Lx) x [0,Ly)`` a kernel ``W`` summed over all its images is the Fourier
series ``W_per(x) = (1/A) sum_kappa What(kappa) e^{i kappa.x}``, ``kappa = 2 pi (k1/Lx,
k2/Ly)``, ``A = Lx Ly``, with ``What`` the kernel's 2-D transform (a function of
``|kappa|``: :func:`.transforms.transform`). Then, with ``c(kappa) = sum_j w_j
e^{-i kappa.X_j}`` (one type-1 NUFFT of the weights ``w_j``, the masses for the depth),

* ``h(x) = (1/A) sum_kappa What c e^{i kappa.x}`` and
* ``grad h(x) = (1/A) sum_kappa i kappa What c e^{i kappa.x}``

at any set of points by one type-2 NUFFT of several coefficient arrays. (3.6) is
``-c0 grad h(X_k)``; (3.7) is ``-(c0/2) (m_k grad n(X_k) + grad h(X_k))`` with the number
density ``n`` the same sum with unit weights (a second strength vector of the same type-1).

The series is cut to the modes ``|k1| <= n1, |k2| <= n2`` (odd counts, so every mode has its
mirror and the sums stay real) beyond which ``What`` and ``|kappa| What`` are below the
tolerance relative to their peaks (:class:`Modes`); the NUFFTs run tighter (a tenth of it
up to :data:`NUFFT_AT_TOLERANCE_UP_TO`, more above: :func:`nufft_eps`); a tolerance whose
NUFFTs would come within :data:`FLOOR_MARGIN` of finufft's rounding floor for the modes a
side is refused, naming the tightest reachable.
The cut kernel ``(1/A) sum What e^{i kappa.x}`` over the kept modes is itself a smooth
periodic kernel with exactly the kept transform, so the lattice theory of :mod:`.stability`
applies to it unchanged.

finufft does the transforms; it is imported here alone, when a scene asks for spectral sums.
The sums are in float64 whatever the particles' precision. finufft's multithreaded
spreading adds in an order that may vary, so a spectral run reproduces itself to rounding
(far below its tolerance), not bit for bit.
"""

import functools
import math

import numba as nb
import numpy as np
from scipy.special import exp1, gamma, gammaincc

from .interpolate import pair_into
from .kernels import (
    CUBIC_SPLINE,
    GAUSSIAN,
    GAUSSIAN_4,
    GAUSSIAN_6,
    GAUSSIAN_8,
    IMQ,
    PERIODIC_GAUSSIAN,
    PERIODIC_IMQ,
    WENDLAND_C2,
    WENDLAND_C4,
)
from .lattice import equal_masses, mean_spacing
from .neighbours import CellList
from .transforms import HANKEL_FLOOR, hankel, transform

#: the tolerances a scene may ask for, and the default
TOLERANCE_RANGE = (1e-14, 1e-2)
DEFAULT_TOLERANCE = 1e-8
#: the largest mode grid (M1 * M2) a run may use: its NUFFT's upsampled grid holds four
#: times as many complex numbers (2**26 modes: 4.3 GB)
MAX_MODES = 2**26

#: the NUFFTs take a thread (up to numba's count) per this many points: below it a second
#: OpenMP thread costs more than it gains (measured on 2 cores, a periodic Gaussian of 3
#: spacings at 1e-6, particle-steps/s with one / two: 150 particles 1.0e6 / 5.2e5, 3e4
#: 4.0e6 / 3.5e6, 1e5 3.8e6 / 4.6e6, 1e6 3.4e6 / 5.0e6)
POINTS_PER_THREAD = 50_000
#: more modes than this many per particle make the spectral sums cost more than the direct
#: ones would (the kernel is narrow for its tolerance): the accuracy report warns
MODES_PER_PARTICLE_WARNING = 4.0

#: the NUFFTs run at a tenth of the tolerance up to this one, and above it at
#: ``eps(1e-4) (tolerance / 1e-4)^(1/3)`` (1/66 of 3e-3, 1/215 of 1e-2): finufft's error is
#: relative to its output's norm, and at the tolerance itself the largest errors against
#: exact sums (144 random particles in a 12 x 12 box, 5 seeds, every kernel;
#: docs/spectral.md, "The tolerance") reached 0.45 of the contract at 1e-4 (Wendland C2),
#: 1.8 (the Gaussian of order 6), 0.9 at 1e-6 (the periodic IMQ) and 3.96 at 3e-3
NUFFT_AT_TOLERANCE_UP_TO = 1e-4
#: the particles are kept in the order of cells this many mean spacings wide (permuted every
#: few steps, like the direct sums'), so that the NUFFTs read and write them in memory order.
#: Measured with finufft alone on 1e6 points at 1e-7, one thread: a type-2 transform of
#: points in random order took 234 ms, of points in cells of 16 x 16 spacings 125 ms (type 1:
#: 165 and 142 ms); cells of 8 to 32 spacings stepped equally fast within the noise
ORDER_CELL_SPACINGS = 16.0

#: how many particle masses' worth of the cut kernel's largest error the tolerance covers
#: (:func:`_cutoff`)
NEAR_FACTOR = 6.0

# -- the transforms' tails, as the cut-off sees them ---------------------------------------

#: the quadrature resolves a transform down to this many times its rounding floor; beyond,
#: the tail tests of :func:`_cutoff` take the transform's power-law envelope instead
RESOLVED_FACTOR = 1e3

#: the power ``p`` of a compact (or truncated) kernel's transform at large ``k``,
#: ``|What| ~ C k^-p``, set by the kernel's least smooth point: a term ``r^n`` (``n`` odd)
#: at the origin gives ``k^-(n+2)``, a jump of the ``j``-th derivative on a circle
#: ``k^-(j+3/2)``. Wendland C2 has ``r^3`` at the origin (its edge gives ``k^-5.5``), C4
#: ``r^5`` (edge ``k^-7.5``); the cubic spline's third derivative jumps at ``s/2`` and
#: ``s``; the truncated Gaussians and IMQ keep value and slope at the cut, and their second
#: derivative jumps there (``tests/integration/test_spectral.py`` checks each against the
#: quadrature)
DECAY_POWER = {
    WENDLAND_C2: 5.0,
    WENDLAND_C4: 7.0,
    CUBIC_SPLINE: 4.5,
    GAUSSIAN: 3.5,
    GAUSSIAN_4: 3.5,
    GAUSSIAN_6: 3.5,
    GAUSSIAN_8: 3.5,
    IMQ: 3.5,
}
#: the quadrature of a compact kernel's transform stops where the transform follows its power
#: law: where the largest, the mean and the root-mean-square ``|What| k^p`` of three octaves
#: in a row (the first above ``k s = 16``) agree to this fraction
ASYMPTOTE_AGREEMENT = 0.05
#: the quadrature gives up beyond this ``k s`` (a kernel of no known power that still
#: resolves there takes the envelope fitted on its last octaves)
QUADRATURE_REACH = 2.0**13


class _Tail:
    """A compact kernel's transform as the cut-off's tests see it: ``|What|`` by quadrature
    at ``k_i = i dk``, ``dk = 1/(2 s)``, up to ``end``, and beyond it the power law
    ``k^-p`` with three coefficients, for the largest ``|What|`` (``peak``: a single mode),
    its mean (``mean``: the near-pair tails) and its root mean square (``rms``: the noise
    tails); the transform oscillates, so the three differ (``2/pi`` and ``1/sqrt 2`` of the
    peak for one circle's oscillation).

    The quadrature runs an octave of ``k`` at a time until the transform follows the power
    :data:`DECAY_POWER` of its kind (:data:`ASYMPTOTE_AGREEMENT`; or, where it stops
    resolving the transform after two octaves agreed, there); each coefficient is the last
    octave's, raised by its growth over the octave before where it still grows. Where the
    quadrature no longer resolves the transform before (:data:`RESOLVED_FACTOR` times its
    rounding floor: a truncated Gaussian cut so far out, 6 widths, that its edge's tail
    lies below rounding and the transform still falls like a Gaussian), the power is fitted
    from the maxima of the last two resolved octaves and the law continued from the last
    resolved value, all three coefficients alike. (The largest ``|What| k^p`` of the upper
    octave, as before, put the law a million times above the transform there.) Rounding
    would otherwise enter the tails (weighted by ``k^2``, growing without end), and zero in
    its place would drop a tail that matters at tight tolerances: at 1e-10 the cut fell
    where Wendland C4's transform was 2e-16, and the gradient's error reached 1.25 of the
    tolerance."""

    def __init__(self, kernel):
        s = kernel.support
        self.dk = 0.5 / s
        power = DECAY_POWER.get(kernel.kind)
        values = []
        stats = []  # (max, mean, rms) of |What| k^p over each octave above k s = 16
        kr = None  # the last wave number the quadrature resolves
        lo, hi = 0, 16  # this octave's samples: i in (lo, hi], k s = i / 2
        self.fitted = True
        while hi / 2 <= QUADRATURE_REACH:
            k = self.dk * np.arange(lo + 1, hi + 1)
            w = np.abs(hankel(kernel, k))
            resolved = np.nonzero(w > RESOLVED_FACTOR * HANKEL_FLOOR)[0]
            if resolved.size:
                kr = k[resolved[-1]]
            elif kr is not None:  # an octave with nothing resolved
                # (on the power law already if the last two octaves agreed)
                self.fitted = not _agree(stats[-2:])
                break
            values.append(w)
            if power is not None and lo >= 32:
                e = w * k**power
                stats.append((e.max(), e.mean(), math.sqrt(np.mean(e * e))))
                if _agree(stats[-2:]) and _agree(stats[-3:-1]):
                    self.fitted = False
                    break
            lo, hi = hi, 2 * hi
        values = np.concatenate(values)
        if not self.fitted:
            self.values = values
            self.power = power
            self.peak, self.mean, self.rms = (
                last * max(1.0, last / before) for last, before in zip(stats[-1], stats[-2])
            )
            return
        # the quadrature no longer resolves the transform beyond kr (or gave up there)
        n = int(round(kr / self.dk)) if kr is not None else 0
        k = self.dk * np.arange(1, n + 1)
        aw = values[:n]
        upper = k > 0.5 * kr if n else k > 0.0
        lower = (k > 0.25 * kr) & ~upper if n else upper
        self.values = aw
        if not (upper.any() and lower.any()):  # too few samples for an envelope
            self.values = np.where(aw < HANKEL_FLOOR, 0.0, aw)
            self.power, self.peak = 1.0, 0.0
        else:
            self.power = max(1.0, math.log2(aw[lower].max() / aw[upper].max()))
            # continued from the level where the quadrature ends
            self.peak = float(aw[n - 1] * kr**self.power)
        self.mean = self.rms = self.peak

    @property
    def end(self):
        """The last wave number the quadrature gives."""
        return self.dk * self.values.size

    def samples(self, n):
        """``(peak, mean, square)`` of ``|What|`` at ``k_i = i dk``, ``i = 1..n``: the
        quadrature up to :attr:`end`, the power law beyond."""
        m = min(n, self.values.size)
        k = self.dk * np.arange(m + 1, n + 1)
        out = []
        for c, e in ((self.peak, 1), (self.mean, 1), (self.rms, 2)):
            out.append(np.concatenate([self.values[:m] ** e, (c * k**-self.power) ** e]))
        return out

    def beyond(self, K, m, square=False):
        """``int_K^inf k^m |What| dk`` (or ``k^m What^2``, ``square``) for ``K >= end``, in
        closed form (infinite where the power law falls too slowly to converge)."""
        c, p = (self.rms**2, 2.0 * self.power) if square else (self.mean, self.power)
        e = p - m - 1.0
        return c * K**-e / e if e > 0.0 else math.inf


def _agree(stats):
    """Whether two octaves' ``(max, mean, rms)`` agree to :data:`ASYMPTOTE_AGREEMENT`."""
    return len(stats) == 2 and all(abs(a / b - 1.0) <= ASYMPTOTE_AGREEMENT for a, b in zip(*stats))


_TAILS = {}


def _tail(kernel):
    """The :class:`_Tail` of a compact kernel, made once per kernel."""
    key = (kernel.kind, kernel.support, tuple(kernel.params))
    if key not in _TAILS:
        if len(_TAILS) > 64:
            _TAILS.clear()
        _TAILS[key] = _Tail(kernel)
    return _TAILS[key]


def _sampled(kernel, k):
    """:func:`transform` at ascending wave numbers ``k`` as the tail tests of
    :func:`_cutoff` take it: a compact kernel's by quadrature up to its :class:`_Tail`'s
    end, its power-law envelope beyond."""
    if kernel.periodic:
        return transform(kernel, k)
    k = np.asarray(k, dtype=np.float64)
    t = _tail(kernel)
    near = k <= t.end
    out = np.empty(k.size)
    out[near] = hankel(kernel, k[near]) if near.any() else 0.0
    out[~near] = t.peak * k[~near] ** -t.power
    return out


def _upper_gamma(s, x):
    """The upper incomplete gamma function ``Gamma(s, x)``, ``s >= 0``."""
    return float(exp1(x)) if s == 0 else float(gammaincc(s, x) * gamma(s))


def _periodic_beyond(kernel, K, m, square=False):
    """``int_K^inf k^m What dk`` (or ``k^m What^2``, ``square``) of a periodic kernel, in
    closed form.

    The Gaussian of order ``2m'``: with ``a = (k l)^2 / 4``, ``k^m What dk = 2^m l^-(m+1)
    a^((m-1)/2) e^-a sum_{n<m'} a^n/n! da``, a sum of ``Gamma(n + (m+1)/2, A)``; its square
    one of ``2^-s Gamma(s, 2A)``, ``s = i + j + (m+1)/2``. The IMQ, ``What = C e^{-b k} / k``
    (``b = c R``, ``C`` read off :func:`transform`): ``C b^-m Gamma(m, b K)`` and ``C^2
    (2b)^-(m-1) Gamma(m-1, 2 b K)``."""
    if kernel.kind == PERIODIC_GAUSSIAN:
        width, order = kernel.params[0], int(kernel.params[1] or 2)
        terms = order // 2
        A = 0.25 * (K * width) ** 2
        scale = 2.0**m / width ** (m + 1)
        total = 0.0
        if square:
            for i in range(terms):
                for j in range(terms):
                    s = i + j + 0.5 * (m + 1)
                    total += (
                        2.0**-s * _upper_gamma(s, 2.0 * A) / (math.factorial(i) * math.factorial(j))
                    )
        else:
            for n in range(terms):
                total += _upper_gamma(n + 0.5 * (m + 1), A) / math.factorial(n)
        return scale * total
    b = kernel.params[0] * kernel.params[1]
    amp = float(transform(kernel, np.array([1.0 / b]))[0]) * math.e / b  # What k e^{b k}
    if square:
        return amp**2 * (2.0 * b) ** (1 - m) * _upper_gamma(m - 1, 2 * b * K)
    return amp * b**-m * _upper_gamma(m, b * K)


# -- modes ---------------------------------------------------------------------------------

#: finufft (2.6) refuses a tolerance below about 2^-53 times the modes a side ("below
#: cond#-limited achievable error": 2.3e-14 at 213 modes, 3.3e-13 at 3001, probed with
#: finufft.Plan(2, (n, n), eps).setpts); this is that bound with a margin
NUFFT_FLOOR_PER_MODE = 1.25 * 2.0**-53
#: the NUFFTs' tolerance must lie this far above that floor: at 2.5 times it (Wendland C4
#: at 1e-11 in a 12 x 12 box) the gradient erred by 2.1 times the contract
FLOOR_MARGIN = 10.0


def nufft_eps(tolerance):
    """The NUFFTs' tolerance for a sums' tolerance (see :data:`NUFFT_AT_TOLERANCE_UP_TO`).

    Parameters
    ----------
    tolerance : float
        The spectral sums' accuracy target.

    Returns
    -------
    float
        The relative tolerance finufft is asked for (at least 1e-15).
    """
    top = NUFFT_AT_TOLERANCE_UP_TO
    if tolerance > top:
        return 0.1 * top * (tolerance / top) ** (1.0 / 3.0)
    return max(0.1 * tolerance, 1e-15)


def _cutoff(kernel, tolerance, kmin, area_per_particle, reach=1.0):
    """The wave number ``K`` beyond which the series may be cut, and ``G = max |k What|``.

    Three tests, each for the depth (``What``, relative to ``What_ref = max(What(0),
    What(kmin))``: 1 for a normalised kernel, the longest wave's weight for the
    unnormalised IMQ) and for its gradient (``k What``, relative to ``G``):

    * coherent: every single mode beyond ``K`` is below the tolerance (a lattice's
      reciprocal vectors put a whole mass ``sum m`` into one mode);
    * incoherent: the modes beyond ``K`` of particles placed at random, whose ``|c|^2 ~
      sum m^2``, add up to 4 standard deviations below the tolerance:
      ``4 sqrt(a / 2 pi int_K^inf k^p What^2 dk)`` with ``p = 1`` (depth) or 3 (gradient),
      ``a`` the area per particle;
    * near pairs: the cut kernel's error at a distance is at most ``1/2 pi int_K^inf k^p
      |What| dk`` (``p = 1`` for the value, 2 for the gradient), largest where the kernel
      is least smooth (a compact kernel's edge), and the few neighbours there add it up
      coherently: :data:`NEAR_FACTOR` particle masses' worth of it stays below the
      tolerance. (Measured on 1500 random particles, the largest error was 0.06 to 0.66
      of one mass's worth for the gradient and 0.2 to 3.5 for the depth, over Wendland C2,
      C4, the cubic spline and the truncated Gaussian at tolerances 1e-5 to 1e-10.)

    The tails run to infinity. The transform is sampled at ``k_i = i / (2 w)``, ``w`` the
    kernel's length (support, width, or ``c R``; a compact kernel's transform oscillates
    with period ``2 pi / s``), the tails summed by the trapezoidal rule up to ``k_max``
    (``64 / w``, and for a compact kernel past the end of its quadrature, :class:`_Tail`)
    and beyond it in closed form: a periodic kernel's exactly (:func:`_periodic_beyond`), a
    compact kernel's as its power law's integral. The cut is the first sample after the last
    one that fails. Where even the last sample fails, a periodic kernel's samples are
    extended, and a compact kernel's cut, which then lies on its power law, is solved for
    there (:func:`_power_law_cut`) and rounded up to a sample. So the cut does not depend on
    ``k_max``: ``reach`` (at least 1) multiplies it, and the tests double it."""
    if kernel.kind == PERIODIC_GAUSSIAN:
        length = kernel.params[0]
    elif kernel.kind == PERIODIC_IMQ:
        length = kernel.params[0] * kernel.params[1]
    else:
        length = kernel.support
    dk = 0.5 / length
    tail = None if kernel.periodic else _tail(kernel)
    top = 64.0 / length if tail is None else max(64.0 / length, tail.end)
    n = int(math.ceil(max(1.0, reach) * top / dk))
    ref_w = max(1.0, float(np.abs(_sampled(kernel, np.array([kmin])))[0]))
    a = area_per_particle / (2.0 * math.pi)
    while True:
        k = dk * np.arange(1, n + 1)
        kmax = float(k[-1])
        if tail is None:
            peak = np.abs(transform(kernel, k))
            mean, square = peak, peak * peak

            def beyond(m, sq=False, K=kmax):
                return _periodic_beyond(kernel, K, m, sq)
        else:
            peak, mean, square = tail.samples(n)

            def beyond(m, sq=False, K=kmax):
                return tail.beyond(K, m, sq)

        g = k * peak
        ref_g = float(np.max(g[k >= kmin])) if np.any(k >= kmin) else float(np.max(g))

        def above(f, rest):  # int_k^inf f: the trapezoidal rule to kmax, rest beyond
            return rest + np.concatenate(
                [np.cumsum((0.5 * (f[1:] + f[:-1]) * dk)[::-1])[::-1], [0.0]]
            )

        with np.errstate(invalid="ignore"):  # (an infinite tail: every sample fails)
            noise_w = 4.0 * np.sqrt(a * above(k * square, beyond(1, True)))
            noise_g = 4.0 * np.sqrt(a * above(k**3 * square, beyond(3, True)))
            near_w = NEAR_FACTOR * a * above(k * mean, beyond(1))
            near_g = NEAR_FACTOR * a * above(k * k * mean, beyond(2))
        tw, tg = tolerance * ref_w, tolerance * ref_g
        bad = np.nonzero(
            (np.maximum.reduce([peak, noise_w, near_w]) > tw)
            | (np.maximum.reduce([g, noise_g, near_g]) > tg)
        )[0]
        if not bad.size:
            return float(k[0]), ref_g
        if bad[-1] < k.size - 1:
            return float(k[bad[-1] + 1]), ref_g
        if tail is not None:  # the cut lies on the power law: solve for it
            K = max(kmax, _power_law_cut(tail, tw, tg, a))
            if not math.isfinite(K):
                raise ValueError(
                    f"the transform of kernel {kernel.name} falls like k^-{tail.power:.3g}, "
                    f"too slowly for its tails to fall to the tolerance {tolerance:g}: a "
                    "tolerance it cannot reach"
                )
            return dk * math.ceil(K / dk), ref_g
        if kmax * length > 2**16:
            raise ValueError(
                f"the transform of kernel {kernel.name} has not fallen to the tolerance "
                f"{tolerance:g} by k = {kmax:.3g}: a tolerance it cannot reach"
            )
        n *= 2


def _power_law_cut(tail, tw, tg, a):
    """The smallest ``K`` at which the tests of :func:`_cutoff` hold on a compact kernel's
    power law (``K`` beyond the end of its quadrature): each test is ``A K^-e <= T``."""
    p = tail.power
    # (coefficient, e, T, whether the coefficient is divided by e: a tail's integral)
    tests = [
        (tail.peak, p, tw, False),
        (tail.peak, p - 1.0, tg, False),  # single modes
        # noise: (4 sqrt(a int))^2 <= T^2, int = rms^2 K^-(2p - m - 1) / (2p - m - 1)
        (16.0 * a * tail.rms**2, 2.0 * p - 2.0, tw * tw, True),
        (16.0 * a * tail.rms**2, 2.0 * p - 4.0, tg * tg, True),
        # near pairs: NEAR_FACTOR a mean K^-(p - m - 1) / (p - m - 1)
        (NEAR_FACTOR * a * tail.mean, p - 2.0, tw, True),
        (NEAR_FACTOR * a * tail.mean, p - 3.0, tg, True),
    ]
    K = 0.0
    for coef, e, t, integral in tests:
        if coef <= 0.0:
            continue
        if e <= 0.0:
            return math.inf
        if integral:
            coef /= e
        K = max(K, (coef / t) ** (1.0 / e))
    return K


def _count(n):
    """A mode count for a message: in full up to a billion, else to three digits."""
    return f"{n:,}" if n < 1e9 else f"{n:.3g}"


class Modes:
    """The Fourier modes a kernel needs on the box for a tolerance, with ``particles``
    particles.

    The tolerance is the contract of the spectral sums against the exact periodic ones: the
    depth within ``tolerance * h_mean`` (times ``What(2 pi / L)``, the longest wave's
    weight, for the unnormalised IMQ) and the acceleration within ``tolerance * c0 h_mean
    G`` (``G = grad_scale = max_k k What(k)``, the steepest gradient of one Fourier mode of
    relative amplitude one: about the largest acceleration of a random state).

    Parameters
    ----------
    kernel : Kernel
        Any kernel (the transform :func:`.transforms.transform` weights the modes).
    Lx, Ly : float
        Sides of the periodic box.
    tolerance : float
        The sums' accuracy target, in :data:`TOLERANCE_RANGE`.
    particles : int
        How many particles the sums run over (the noise and near-pair tests of
        :func:`_cutoff` depend on the area per particle).

    Attributes
    ----------
    n1, n2 : int
        The largest ``|k1|, |k2|`` kept (``shape = (2 n1 + 1, 2 n2 + 1)``), the smallest
        that hold every wave number up to the cut-off of :func:`_cutoff`.
    cutoff, grad_scale : float
        That cut-off wave number, and ``G``.
    eps : float
        The NUFFTs' tolerance (:func:`nufft_eps`).
    weights : ndarray
        ``What(kappa) / A`` on the grid (float64).
    kx, ky : ndarray
        The wave vectors' components (broadcastable to the grid).

    Raises
    ------
    ValueError
        For a tolerance out of range, more than :data:`MAX_MODES` modes, or NUFFTs that
        would come within :data:`FLOOR_MARGIN` of finufft's rounding floor.
    """

    def __init__(self, kernel, Lx, Ly, tolerance, particles):
        lo, hi = TOLERANCE_RANGE
        if not lo <= tolerance <= hi:
            raise ValueError(f"spectral tolerance must lie in [{lo:g}, {hi:g}], got {tolerance!r}")
        self.tolerance = float(tolerance)
        kmin = 2.0 * math.pi / max(Lx, Ly)
        self.particles = int(particles)
        self.cutoff, self.grad_scale = _cutoff(
            kernel, tolerance, kmin, Lx * Ly / max(1, self.particles)
        )
        self.n1 = max(1, int(math.ceil(self.cutoff * Lx / (2.0 * math.pi))))
        self.n2 = max(1, int(math.ceil(self.cutoff * Ly / (2.0 * math.pi))))
        self.shape = (2 * self.n1 + 1, 2 * self.n2 + 1)
        if self.count > MAX_MODES:
            raise ValueError(
                f"kernel {kernel.name} needs {_count(self.shape[0])} x "
                f"{_count(self.shape[1])} Fourier modes "
                f"on this box for the tolerance {tolerance:g}, more than {MAX_MODES:,}: "
                "widen the kernel, loosen the tolerance, or sum it directly"
            )
        self.eps = nufft_eps(self.tolerance)  # the NUFFTs' own relative error
        self.floor = NUFFT_FLOOR_PER_MODE * max(self.shape)
        if self.eps < FLOOR_MARGIN * self.floor:
            need = FLOOR_MARGIN * self.floor / self.eps * self.tolerance  # scaled up
            reachable = 10.0 ** math.ceil(math.log10(need))
            raise ValueError(
                f"the NUFFTs cannot reach it with {self.shape[0]} x {self.shape[1]} modes: "
                f"finufft's rounding floor grows with the modes a side (about "
                f"{self.floor:.2g} here, where {self.eps:.2g} is needed); the tightest "
                f"tolerance this kernel and box allow is about {reachable:g}"
            )
        self.kx = (2.0 * math.pi / Lx) * np.arange(-self.n1, self.n1 + 1)[:, None]
        self.ky = (2.0 * math.pi / Ly) * np.arange(-self.n2, self.n2 + 1)[None, :]
        self._kernel, self._area = kernel, Lx * Ly

    @functools.cached_property
    def weights(self):
        """``What(kappa) / A`` on the grid, made when the sums first need it (a plan needs
        only the shape: a compact kernel's tabulated transform on millions of modes takes
        most of a second)."""
        return transform(self._kernel, np.sqrt(self.kx**2 + self.ky**2)) / self._area

    @property
    def count(self):
        """The number of modes, ``M1 * M2``."""
        return self.shape[0] * self.shape[1]

    def as_dict(self):
        """What a run records of its modes.

        Returns
        -------
        dict
            ``modes`` (the grid's shape), ``nufft_tolerance`` and ``cutoff_wavenumber``.
        """
        return {
            "modes": list(self.shape),
            "nufft_tolerance": self.eps,
            "cutoff_wavenumber": self.cutoff,
        }


# -- the sums ------------------------------------------------------------------------------


def _import_finufft():
    """finufft, imported here alone (a scene without spectral sums never needs it).

    Its wheel brings an OpenMP runtime of its own beside numba's; the OpenMP wait policy is
    left alone, since it is read by both: ``OMP_WAIT_POLICY=PASSIVE`` puts numba's threads
    to sleep between its parallel loops too, which doubles the time of a small run (144
    particles, the periodic IMQ, 1e4 steps: 6.6 s against 3.2 s with no policy set), and
    ``ACTIVE`` lets each runtime's idle threads spin on the cores the other needs. What
    keeps finufft's threads from crowding numba's out of a small problem is
    :data:`POINTS_PER_THREAD`."""
    import finufft

    return finufft


class SpectralSums:
    """The SPH sums of one particle state by non-uniform FFTs: the spectral engine of
    :class:`~.sums.ParticleSums` (which the :class:`~.integrators.Stepper` keeps), for a
    model whose ``evaluation`` is ``"spectral"``.

    The type-1 transform of the masses is kept until the particles move
    (:meth:`invalidate`), so the tracers' forces after a kick cost one type-2 transform at
    the tracers alone.

    Parameters
    ----------
    model : Model
        Box, kernel, ``c0``, momentum form and tolerance (its :meth:`~.model.Model.spectral_modes`
        give the modes).
    state : State
        The particles; read, never modified.
    """

    #: the particles' storage is permuted into the order of cells now and then
    #: (:data:`ORDER_CELL_SPACINGS`): the type-2 transforms at the particles then take them in
    #: storage order, unsorted, and every transform reads and writes memory in order
    cell_sorted = True

    def __init__(self, *, model, state):
        _import_finufft()

        self.model = model
        self.state = state
        self.modes = model.spectral_modes(state.n)
        self._plans = {}
        width = min(
            ORDER_CELL_SPACINGS * mean_spacing(max(1, state.n), model.Lx, model.Ly),
            0.49 * min(model.Lx, model.Ly),
        )
        self._cells = CellList(state.n, width, model.Lx, model.Ly, state.precision)
        self._ids_ready = False
        self._mass_coef = self._number_coef = None
        self._scaled = None  # the particles' positions as the NUFFTs take them
        self._factors = None  # What / A and its i kappa multiples, made on first use
        self._scaled_finite = True
        self._complex_mass = None
        self._buffers = {}  # complex work arrays kept between transforms (:meth:`_buffer`)
        self._points_of = {}  # the positions each plan holds (setpts is skipped if unmoved)

    # -- the ParticleSums interface ------------------------------------------------------

    def invalidate(self, ids_ready=False):
        """The particles moved, or (``ids_ready`` false) may have been permuted.

        Parameters
        ----------
        ids_ready : bool
            The mover wrote the cells of the new positions into :meth:`cell_ids`: the
            storage was not permuted, so the complex masses are kept.
        """
        self._mass_coef = None
        self._scaled = None
        self._ids_ready = ids_ready
        if not ids_ready:
            self._complex_mass = None

    def cell_ids(self):
        """The ordering cells' per-particle cells, for a drift that computes them as it
        moves.

        Returns
        -------
        cell_of : ndarray
            Per storage slot, its cell index.
        ncx, ncy : int
            The cells along x and y.
        """
        c = self._cells
        return c.cell_of, c.ncx, c.ncy

    @property
    def cell_order(self):
        """``order[k]``: the storage slot of the ``k``-th particle in cell order."""
        s = self.state
        self._cells.build(s.x, s.y, s.mass, ids_ready=self._ids_ready)
        self._ids_ready = False
        return self._cells.order

    def depth_at_particles(self, *, out=None, weights=None):
        """Depth (3.2) at the particles, in storage order.

        Parameters
        ----------
        out : ndarray, optional
            Where to write it.
        weights : array_like, optional
            Weights in place of the masses: ``sum_j w_j W(X_k - X_j)``.

        Returns
        -------
        ndarray
            The depth at each storage slot (``out`` when given).
        """
        s = self.state
        out = np.empty(s.n, s.precision) if out is None else out
        if weights is None:  # as the force's pass computes it (:meth:`acceleration`)
            cm = self._masses()
            out[:] = self._type2_packed(self._particles(), [(cm, None), (self._number_coef, None)])[
                0
            ].real
            return out
        coef = self._type1([np.asarray(weights, dtype=np.float64)])[0]
        out[:] = self._type2(self._particles(), [(coef, None)])[0]
        return out

    def acceleration(self, *, out=None, depth=None, ndens=None):
        """Acceleration of the model's momentum form at the particles, in storage order.

        Parameters
        ----------
        out : (ndarray, ndarray), optional
            ``(ax, ay)`` to write into.
        depth : ndarray, optional
            Also the depth (3.2), written here, from the same type-2 transform.
        ndens : ndarray, optional
            With ``depth``: as well the number density, written here.

        Returns
        -------
        ax, ay : ndarray
            The acceleration's components (``out`` when given).
        """
        s, m = self.state, self.model
        ax, ay = (np.empty(s.n, s.precision), np.empty(s.n, s.precision)) if out is None else out
        # (with equal masses (3.7) is (3.6): m_k grad n = grad h)
        symmetric = m.momentum == "3.7" and not equal_masses(s.mass)
        cm = self._masses()
        cn = self._number_coef
        fields = [(cm, "x"), (cm, "y")]
        if symmetric:
            fields += [(cn, "x"), (cn, "y")]
        sums = self._type2_packed(self._particles(), fields)
        if symmetric:
            _unpack_symmetric(sums[0], sums[1], s.mass, -0.5 * m.c0, ax, ay)
        else:
            _unpack(sums[0], -m.c0, ax, ay)
        if depth is not None:  # its own transform: the force's bits stay the same
            rest = self._type2_packed(self._particles(), [(cm, None), (cn, None)])[0]
            depth[:] = rest.real
            if ndens is not None:
                ndens[:] = rest.imag
        return ax, ay

    def grad_depth_at(self, x, y, *, out=None):
        """``grad h`` at points (folded into the box here).

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        out : (ndarray, ndarray), optional
            Arrays of that size to write into.

        Returns
        -------
        hx, hy : ndarray
            The gradient's components at the points (``out`` when given).
        """
        cm = self._masses()
        return pair_into(out, *self._type2(self._folded(x, y), [(cm, "x"), (cm, "y")]))

    def depth_at(self, x, y):
        """Depth (3.2) at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.

        Returns
        -------
        ndarray
            The depth at each point, float64.
        """
        return self._type2(self._folded(x, y), [(self._masses(), None)])[0]

    def number_density(self):
        """``n_k = sum_j W(|X_k - X_j|)`` at the particles.

        Returns
        -------
        ndarray
            The number density at each storage slot.
        """
        self._masses()
        rest = self._type2_packed(
            self._particles(), [(self._mass_coef, None), (self._number_coef, None)]
        )[0]
        return np.ascontiguousarray(rest.imag)

    def fields_at(self, x, y, *, shepard=False, ndens=None):
        """Depth, u, v, vorticity (the exact curl of the interpolant) and hq at points, as
        :meth:`~.sums.ParticleSums.fields_at` defines them.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        shepard : bool
            Also the Shepard-normalised depth ``depth_shepard``.
        ndens : ndarray, optional
            The number density at the particles for ``shepard`` (else one more sum).

        Returns
        -------
        dict of str to ndarray
            Flat float64 arrays ``depth``, ``u``, ``v``, ``vorticity`` and ``hq`` (and
            ``depth_shepard`` with ``shepard``).
        """
        s = self.state
        m = np.asarray(s.mass, dtype=np.float64)
        strengths = [m, m * s.u, m * s.v, m * s.pv]
        if shepard:
            if ndens is None:
                ndens = self.number_density()
            strengths.append(1.0 / np.asarray(ndens, dtype=np.float64))
        c = self._type1(strengths)
        fields = [
            (c[0], None),
            (c[1], None),
            (c[2], None),
            (c[3], None),
            (c[0], "x"),
            (c[0], "y"),
            (c[1], "y"),
            (c[2], "x"),
        ]
        if shepard:
            fields.append((c[4], None))
        res = self._type2(self._folded(x, y), fields)
        h, hu, hv, hq, hx, hy, huy, hvx = res[:8]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = hu / h
            v = hv / h
            zeta = ((hvx - v * hx) - (huy - u * hy)) / h
            out = {"depth": h, "u": u, "v": v, "vorticity": zeta, "hq": hq}
            if shepard:
                out["depth_shepard"] = h / res[8]
        return out

    # -- transforms ----------------------------------------------------------------------

    def _masses(self):
        """The masses' coefficients, and the unit weights' (``_number_coef``), from one
        complex transform of ``m + i``, kept until the particles move. Every sum at the
        particles takes them from here, and the force is never packed with anything else,
        so a force comes out the same bits whether or not the depth is asked with it: a
        resumed run recomputes the force its checkpoint left, and goes on bit for bit."""
        if self._mass_coef is None:
            if self._complex_mass is None:  # (kept until the storage is permuted)
                self._complex_mass = np.asarray(self.state.mass, dtype=np.float64) + 1j
            self._mass_coef, self._number_coef = self._type1(
                [self.state.mass, None],
                packed=[self._complex_mass],
                out=self._buffer("masses", self.modes.shape),
            )
        return self._mass_coef

    def _buffer(self, key, shape):
        """A complex work array of ``shape``, kept under ``key`` between transforms: fresh
        memory costs its page faults on every step (about 3 ms for each transform's output
        at 1e6 particles, as much again for its input)."""
        buf = self._buffers.get(key)
        if buf is None or buf.shape != shape:
            buf = self._buffers[key] = np.empty(shape, np.complex128)
        return buf

    def _factor(self, derivative):
        """``What / A``, times ``i kappa_x`` (``"x"``) or ``i kappa_y`` (``"y"``), or the
        pair ``"xy"``, ``What / A (i kappa_x - kappa_y)``, that packs the two derivatives
        of one field into one complex transform (``f_x + i f_y``)."""
        if self._factors is None:
            md = self.modes
            self._factors = {
                None: md.weights,
                "x": 1j * md.kx * md.weights,
                "y": 1j * md.ky * md.weights,
                "xy": (1j * md.kx - md.ky) * md.weights,
            }
        return self._factors[derivative]

    def _particles(self):
        """The particles' positions scaled to ``[0, 2 pi)``, kept until they move."""
        if self._scaled is None:
            s, m = self.state, self.model
            xs, ys = self._buffers.get("positions") or (np.empty(s.n), np.empty(s.n))
            self._buffers["positions"] = xs, ys
            self._scaled_finite = _scale_into(
                s.x, s.y, 2.0 * math.pi / m.Lx, 2.0 * math.pi / m.Ly, xs, ys
            )
            self._scaled = (xs, ys)  # a new tuple: the plans set their points again
        return self._scaled

    def _folded(self, x, y):
        m = self.model
        x = np.ascontiguousarray(x, dtype=np.float64).ravel()
        y = np.ascontiguousarray(y, dtype=np.float64).ravel()
        if x.shape != y.shape:
            raise ValueError(f"x and y must have the same size, got {x.size} and {y.size}")
        return (np.mod(x, m.Lx) * (2.0 * math.pi / m.Lx), np.mod(y, m.Ly) * (2.0 * math.pi / m.Ly))

    def _plan(self, kind, count, points):
        """finufft's plan of this type for ``count`` transforms, holding ``points``.

        A type-2 transform at the particles takes them unsorted, in their storage (cell)
        order, where finufft's own sort costs more than it saves; a type-1 transform still
        gains by it. (The benchmark's step of 1e6 particles, a periodic Gaussian of 3
        spacings at 1e-6 on one thread: 250 ms, 280 ms with the type-2 sort, 298 ms
        without the type-1 sort.)"""
        finufft = _import_finufft()
        threads = max(1, min(nb.get_num_threads(), points[0].size // POINTS_PER_THREAD))
        ordered = kind == 2 and points is self._scaled
        key = (kind, count, threads, ordered)
        if key not in self._plans:
            self._plans[key] = finufft.Plan(
                kind,
                self.modes.shape,
                n_trans=count,
                eps=self.modes.eps,
                isign=-1 if kind == 1 else 1,
                nthreads=threads,
                spread_sort=0 if ordered else 2,
            )
        plan = self._plans[key]
        if self._points_of.get(key) is not points:
            plan.setpts(*points)
            self._points_of[key] = points
        return plan

    def _type1(self, strengths, out=None, packed=None):
        """``c(kappa) = sum_j w_j e^{-i kappa.X_j}`` for each strength vector, on the modes.

        The strengths are real, so each ``c`` is Hermitian (``c(-kappa) = conj c(kappa)``, on
        the grid's symmetric modes): two of them go through one complex transform as
        ``w_1 + i w_2`` and are parted by that symmetry, which halves the transforms. ``out``:
        where a single strength's transform is written (it is returned as is); ``packed``:
        the complex rows of the first pairs, made already (their strengths are not read)."""
        points = self._particles()
        if not self._scaled_finite:
            return [np.full(self.modes.shape, np.nan + 0j) for _ in strengths]
        done = list(packed or ())
        pairs = done + [
            np.asarray(strengths[i], dtype=np.float64) + 1j * strengths[i + 1]
            for i in range(2 * len(done), len(strengths) - 1, 2)
        ]
        if len(strengths) % 2:
            pairs.append(np.asarray(strengths[-1], dtype=np.complex128))
        plan = self._plan(1, len(pairs), points)
        out = plan.execute(np.stack(pairs) if len(pairs) > 1 else pairs[0], out=out)
        out = out if len(pairs) > 1 else out[None]
        coef = []
        for c in out[: len(strengths) // 2]:
            flipped = np.conj(c[::-1, ::-1])  # conj c(-kappa)
            coef += [0.5 * (c + flipped), -0.5j * (c - flipped)]
        if len(strengths) % 2:
            coef.append(out[-1])
        return coef

    def _type2(self, points, fields):
        """``sum_kappa c(kappa) F(kappa) e^{i kappa.x}`` at the points for each field
        ``(c, derivative)``, ``F`` its :meth:`_factor`, as contiguous arrays.

        Every field is the transform of a real function (Hermitian coefficients), so its sum
        is real: two fields go through one complex transform as ``f_1 + i f_2``, the
        first's sum the real part and the second's the imaginary part (each within the
        NUFFT's tolerance of the other's imaginary residue); :meth:`_type2_packed` returns
        them so."""
        sums = []
        for o in self._type2_packed(points, fields):
            sums += [np.ascontiguousarray(o.real), np.ascontiguousarray(o.imag)]
        return sums[: len(fields)]

    def _type2_packed(self, points, fields):
        """The sums of :meth:`_type2`, two fields to a complex row (the first the real part),
        in an array kept between steps."""
        n = points[0].size
        count = (len(fields) + 1) // 2
        if n == 0:
            return np.empty((count, 0), np.complex128)
        if not (self._scaled_finite if points is self._scaled else _finite(points)):
            return np.full((count, n), np.nan + 1j * np.nan)
        # (a non-finite coefficient needs no check: it only spreads NaN into the sums)
        at_particles = points is self._scaled
        data = self._buffer(("coefficients", count), (count, *self.modes.shape))
        outs = self._buffer(("sums", count, at_particles), (count, n))
        for i, (c1, d1) in enumerate(fields[0::2]):
            c2, d2 = fields[2 * i + 1] if 2 * i + 1 < len(fields) else (None, None)
            if c1 is c2 and (d1, d2) == ("x", "y"):
                _product(c1.ravel(), self._factor("xy").ravel(), data[i].ravel())
            elif c2 is None:
                _product(c1.ravel(), self._factor(d1).ravel(), data[i].ravel())
            else:
                _pair_product(
                    c1.ravel(),
                    self._factor(d1).ravel(),
                    c2.ravel(),
                    self._factor(d2).ravel(),
                    data[i].ravel(),
                )
        plan = self._plan(2, count, points)
        out = plan.execute(data if count > 1 else data[0], out=outs if count > 1 else outs[0])
        return out if count > 1 else out[None]


# The passes over the modes and the particles beside the transforms, parallel like them
# (numpy's are serial: at 1e6 particles on two threads they were 8 ms of a 165 ms step)


@nb.njit(cache=True, parallel=True)
def _product(c, f, out):
    """``out = c f`` (flat complex arrays)."""
    for i in nb.prange(c.size):
        out[i] = c[i] * f[i]


@nb.njit(cache=True, parallel=True)
def _pair_product(c1, f1, c2, f2, out):
    """``out = c1 f1 + i c2 f2``: two real fields' coefficients in one transform."""
    for i in nb.prange(c1.size):
        out[i] = c1[i] * f1[i] + 1j * (c2[i] * f2[i])


@nb.njit(cache=True, parallel=True)
def _unpack(o, scale, ax, ay):
    """``ax, ay = scale (Re o, Im o)``: the (3.6) acceleration from ``grad h`` packed as
    ``h_x + i h_y``."""
    for i in nb.prange(o.size):
        ax[i] = scale * o[i].real
        ay[i] = scale * o[i].imag


@nb.njit(cache=True, parallel=True)
def _unpack_symmetric(o, on, mass, scale, ax, ay):
    """The (3.7) acceleration ``scale (m_k grad n + grad h)`` from ``grad h`` and
    ``grad n`` packed as ``o`` and ``on``."""
    for i in nb.prange(o.size):
        mk = np.float64(mass[i])
        ax[i] = scale * (mk * on[i].real + o[i].real)
        ay[i] = scale * (mk * on[i].imag + o[i].imag)


@nb.njit(cache=True, parallel=True)
def _scale_into(x, y, fx, fy, xs, ys):
    """``xs = fx x``, ``ys = fy y`` (in float64); whether all of them are finite."""
    bad = 0
    for i in nb.prange(x.size):
        a = np.float64(x[i]) * fx
        b = np.float64(y[i]) * fy
        xs[i] = a
        ys[i] = b
        if not (np.isfinite(a) and np.isfinite(b)):
            bad += 1
    return bad == 0


def _finite(points):
    x, y = points
    return bool(np.isfinite(x).all() and np.isfinite(y).all())

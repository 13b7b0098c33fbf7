"""Linear theory of the discrete system: dispersion and the stability of a time step.

Linearise the particle dynamics about a lattice ``X0`` at rest with equal masses ``m``
(then (3.6) and (3.7) coincide). A displacement ``xi_k = xi e^{i k.X0_k}`` obeys
``xi'' = -D(k) xi - f0 xi'_perp`` with the 2x2 *dynamical matrix*

    D(k) = c0 m sum_{r != 0} (grad grad W)(r) (1 - cos(k.r)),

summed over the lattice vectors ``r`` within the support. In the continuum limit
``D -> c0 H k k^T What(k)``, so the gravity branch is ``omega^2 = f0^2 + c0 H k^2 What(k)``
with one factor of the kernel's transform (docs/model.md §8), and the lattice adds its aliasing.

A composition of exact flows maps ``(xi, xi')`` linearly over one step; its 4x4 *step matrix*
``G(k)`` is built from the same coefficient table the integrator uses, so the estimate is
exact for the scheme that runs.

A lattice can itself be unstable: where ``D(k)`` has a negative eigenvalue the exact flow
grows (a square lattice can be physically shear-unstable, and some kernels pair on the
hexagonal one too); the step is not to blame for that. The step's own stability is therefore
judged on the *stable part* of the spectrum: ``D(k)`` with its negative eigenvalues clipped to
zero, a neutral flow whatever the rotation. The step is stable when the spectral radius of
its ``G`` over the Brillouin zone is at most ``1 + NEUTRAL_TOL``, so that no physically
stable branch grows numerically, and a physically unstable mode neither hides nor excuses
one that does. The lattice's physical growth is the exact flow's, on the full ``D``, and is
reported separately. With rotation the bound on ``omega^2 dt^2`` depends on ``f0 dt`` and
collapses in narrow bands near ``f0 dt = n pi``: the step matrix captures those resonances
too.
"""

import math

import numpy as np

from .flows import rotation_coefficients
from .integrators import get_scheme
from .kernels import kernel_f_array
from .transforms import fourier_reach, transform

# Spectral radii below 1 + this count as neutral (a zero-stiffness direction is a Jordan
# block whose computed eigenvalues split by ~sqrt(eps)).
NEUTRAL_TOL = 1e-6
#: resonance bands near f0 dt = n pi scanned finely by largest_stable_dt (n = 1, 2, ...)
RESONANCE_BANDS_SCANNED = 8


# -- lattice sums --------------------------------------------------------------------------


def lattice_points(a1, a2, radius):
    """Lattice vectors ``i a1 + j a2`` with ``0 < |r| < radius``.

    Parameters
    ----------
    a1, a2 : array_like
        Primitive lattice vectors, shape (2,).
    radius : float
        The open radius the vectors lie within.

    Returns
    -------
    ndarray
        The vectors, shape (M, 2).
    """
    a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
    area = abs(a1[0] * a2[1] - a1[1] * a2[0])
    nmax = int(math.ceil(radius * max(np.linalg.norm(a1), np.linalg.norm(a2)) / area)) + 2
    i, j = np.meshgrid(np.arange(-nmax, nmax + 1), np.arange(-nmax, nmax + 1))
    r = i.reshape(-1, 1) * a1 + j.reshape(-1, 1) * a2
    d = np.hypot(r[:, 0], r[:, 1])
    return r[(d > 0) & (d < radius)]


def kernel_hessian(kernel, r):
    """``grad grad W`` at the vectors ``r``.

    With ``grad W = f(q) x / s^4``: ``d_i d_j W = (f delta_ij + f'(q) x_i x_j / (q s^2)) / s^4``;
    ``f'`` by a central difference (one-sided at the support).

    Parameters
    ----------
    kernel : Kernel
        A compact or truncated kernel.
    r : array_like
        Nonzero vectors, shape (M, 2).

    Returns
    -------
    ndarray
        The Hessians, shape (M, 2, 2).
    """
    s = kernel.support
    r = np.asarray(r, float)
    q = np.hypot(r[:, 0], r[:, 1]) / s
    f = kernel_f_array(kernel.kind, q, kernel.params)
    dq = 1e-6
    hi = np.minimum(q + dq, 1.0)
    lo = np.maximum(q - dq, 0.0)
    df = (
        kernel_f_array(kernel.kind, hi, kernel.params)
        - kernel_f_array(kernel.kind, lo, kernel.params)
    ) / (hi - lo)
    outer = r[:, :, None] * r[:, None, :]
    eye = np.eye(2)[None]
    return (f[:, None, None] * eye + (df / (q * s * s))[:, None, None] * outer) / s**4


def dynamical_matrix(kernel, a1, a2, kvecs, c0m):
    """The dynamical matrices ``D(k)`` of a lattice at rest.

    A periodic kernel (a Fourier series, :mod:`.spectral`) has no lattice vectors to sum
    over: its ``D`` is the same sum by Poisson's formula over the reciprocal lattice,
    ``D(k) = (c0 m / a) sum_G [(k+G)(k+G)^T What(k+G) - G G^T What(G)]`` (``a`` the
    lattice's cell area; the ``G = 0`` term is the continuum's ``c0 H k k^T What(k)``,
    the others the lattice's aliasing; ``What`` from :func:`.transforms.transform`).

    Parameters
    ----------
    kernel : Kernel
        Any kernel.
    a1, a2 : array_like
        Primitive lattice vectors, shape (2,).
    kvecs : array_like
        Wave vectors, shape (K, 2).
    c0m : float
        ``c0`` times the particle mass ``m``.

    Returns
    -------
    ndarray
        ``D(k)``, shape (K, 2, 2).
    """
    if kernel.periodic:
        return _dynamical_matrix_fourier(kernel, a1, a2, kvecs, c0m)
    r = lattice_points(a1, a2, kernel.support)
    hess = kernel_hessian(kernel, r)
    phase = 1.0 - np.cos(np.asarray(kvecs, float) @ r.T)  # (K, M)
    return c0m * np.einsum("km,mij->kij", phase, hess)


def _dynamical_matrix_fourier(kernel, a1, a2, kvecs, c0m):
    a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
    A = np.array([a1, a2])
    cell = abs(float(np.linalg.det(A)))
    B = 2.0 * math.pi * np.linalg.inv(A).T
    kvecs = np.atleast_2d(np.asarray(kvecs, float))
    reach = fourier_reach(kernel) + float(np.max(np.hypot(kvecs[:, 0], kvecs[:, 1])))
    G = lattice_points(B[0], B[1], reach)
    G = np.vstack([np.zeros((1, 2)), G])
    gg = G[:, :, None] * G[:, None, :]
    base = np.einsum("g,gij->ij", transform(kernel, np.hypot(G[:, 0], G[:, 1])), gg)
    out = np.empty((kvecs.shape[0], 2, 2))
    for i, k in enumerate(kvecs):
        q = k[None, :] + G
        w = transform(kernel, np.hypot(q[:, 0], q[:, 1]))
        out[i] = np.einsum("g,gi,gj->ij", w, q, q) - base
    return (c0m / cell) * out


def brillouin_samples(a1, a2, n=24):
    """Wave vectors ``(i b1 + j b2)/n`` for ``0 <= i, j < n`` except 0: a sample of the
    Brillouin zone.

    ``n = 24`` contains the M (1/2) and K (1/3) points of the hexagonal lattice.

    Parameters
    ----------
    a1, a2 : array_like
        Primitive lattice vectors, shape (2,) (``b1, b2`` their reciprocal vectors).
    n : int
        Samples per side.

    Returns
    -------
    ndarray
        The wave vectors, shape (n^2 - 1, 2).
    """
    a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
    A = np.array([a1, a2])
    B = 2.0 * math.pi * np.linalg.inv(A).T  # rows b1, b2 with a_i . b_j = 2 pi delta_ij
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    k = (i.reshape(-1, 1) * B[0] + j.reshape(-1, 1) * B[1]) / n
    return k[1:]


# -- continuum and lattice dispersion -----------------------------------------------------


def kernel_transform(kernel, k):
    """The kernel's 2-D Fourier transform ``What(k)`` (``What(0) = 1``), as a 1-D array.

    :func:`.transforms.transform` (closed forms, or the tabulated Hankel transform) at
    ``np.atleast_1d(k)``: the one transform that the spectral sums use too.

    Parameters
    ----------
    kernel : Kernel
        Any kernel.
    k : array_like
        Wave numbers ``>= 0`` (a scalar is taken as one).

    Returns
    -------
    ndarray
        ``What(k)``, float64, at least one-dimensional.
    """
    return transform(kernel, np.atleast_1d(np.asarray(k, float)))


def omega_continuum(kernel, k, c0, depth, f0=0.0):
    """Gravity-branch frequency ``sqrt(f0^2 + c0 H k^2 What(k))`` of the continuum.

    Parameters
    ----------
    kernel : Kernel
        Any kernel.
    k : array_like
        Wave numbers ``>= 0``.
    c0 : float
        Gravity-like constant.
    depth : float
        Rest depth ``H``.
    f0 : float
        Coriolis parameter.

    Returns
    -------
    ndarray
        ``omega(k)``, at least one-dimensional.
    """
    k = np.asarray(k, float)
    return np.sqrt(f0 * f0 + c0 * depth * k * k * kernel_transform(kernel, k))


def omega_lattice(kernel, a1, a2, kvecs, c0m, f0=0.0):
    """Both branch frequencies of the lattice.

    From ``omega^4 - omega^2 (tr D + f0^2) + det D = 0``.

    Parameters
    ----------
    kernel : Kernel
        Any kernel.
    a1, a2 : array_like
        Primitive lattice vectors, shape (2,).
    kvecs : array_like
        Wave vectors, shape (K, 2) (or one, shape (2,)).
    c0m : float
        ``c0`` times the particle mass.
    f0 : float
        Coriolis parameter.

    Returns
    -------
    omega_fast, omega_slow : ndarray
        The two frequencies at each wave vector, shape (K,).
    """
    D = dynamical_matrix(kernel, a1, a2, np.atleast_2d(kvecs), c0m)
    tr = D[:, 0, 0] + D[:, 1, 1] + f0 * f0
    det = D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0]
    disc = np.sqrt(np.maximum(tr * tr - 4.0 * det, 0.0))
    return np.sqrt(0.5 * (tr + disc)), np.sqrt(np.maximum(0.5 * (tr - disc), 0.0))


# -- step matrices -------------------------------------------------------------------------


def _drift_matrix(f0, t):
    """The exact rotating drift A over ``t`` on ``(xi, xi')``, a 4x4 matrix."""
    c, s, a, b = rotation_coefficients(f0, t)
    G = np.eye(4)
    G[0:2, 2:4] = [[a, b], [-b, a]]
    G[2:4, 2:4] = [[c, s], [-s, c]]
    return G


def step_matrices(scheme, D, dt, f0):
    """Linear one-step maps of ``scheme`` on ``(xi, xi')``.

    Parameters
    ----------
    scheme : str
        A key of :data:`~.integrators.SCHEMES`.
    D : ndarray
        Dynamical matrices, shape (K, 2, 2).
    dt : float
        The time step.
    f0 : float
        Coriolis parameter.

    Returns
    -------
    ndarray
        The step matrices ``G``, shape (K, 4, 4).
    """
    sch = get_scheme(scheme)
    K = D.shape[0]
    if not sch.splitting:
        J = np.zeros((K, 4, 4))
        J[:, 0:2, 2:4] = np.eye(2)
        J[:, 2:4, 0:2] = -D
        J[:, 2:4, 2:4] = [[0.0, f0], [-f0, 0.0]]
        hJ = dt * J
        G = np.broadcast_to(np.eye(4), (K, 4, 4)).copy()
        term = G.copy()
        for n in range(1, 5):
            term = term @ hJ / n
            G = G + term
        return G
    G = np.broadcast_to(np.eye(4), (K, 4, 4)).copy()
    for flow, c in sch.stages():
        if flow == "A":
            S = _drift_matrix(f0, c * dt)[None]
        else:
            S = np.broadcast_to(np.eye(4), (K, 4, 4)).copy()
            S[:, 2:4, 0:2] = -c * dt * D
        G = S @ G
    return G


def step_error(kernel, k, c0, depth, f0, dt, scheme):
    """The one-step error of ``scheme`` on the gravity branch at wave numbers ``k``: the
    distance of the step matrix's nearest eigenvalue from the exact ``exp(i omega dt)``,
    ``omega^2 = f0^2 + c0 H k^2 What(k)`` (phase and amplitude together; at most 2).

    A wave at ``k`` is off after ``n`` steps by about ``n`` times this, relative to its
    amplitude.

    Parameters
    ----------
    kernel : Kernel
        Any kernel (its transform :func:`.transforms.transform` sets the stiffness).
    k : array_like
        Wave numbers ``>= 0``.
    c0 : float
        Gravity-like constant.
    depth : float
        Rest depth ``H``.
    f0 : float
        Coriolis parameter.
    dt : float
        The time step.
    scheme : str
        A key of :data:`~.integrators.SCHEMES`.

    Returns
    -------
    ndarray
        The error at each wave number, at least one-dimensional, in ``[0, 2]``.
    """
    k = np.atleast_1d(np.asarray(k, float))
    stiff = c0 * depth * k * k * np.real(kernel_transform(kernel, k))
    D = np.zeros((k.size, 2, 2))
    D[:, 0, 0] = stiff
    lam = np.linalg.eigvals(step_matrices(scheme, D, dt, f0))
    exact = np.exp(1j * np.sqrt(f0 * f0 + np.maximum(stiff, 0.0)) * dt)
    return np.minimum(np.min(np.abs(lam - exact[:, None]), axis=1), 2.0)


def balance_error(scheme, f0, stiffness, dt):
    """The imbalance ``scheme`` sees in an exactly balanced flow: on a particle held by a
    restoring force of ``stiffness`` (``c0`` times the depth's curvature) and the rotation
    ``f0``, the relative difference between the velocity-to-displacement ratio of the
    step matrix's slow eigenvector and the exact one (Verlet's is about
    ``(f0 dt)^2 / 12``). A balanced flow started from the exact balance is off the
    scheme's by this much, and adjusts.

    Parameters
    ----------
    scheme : str
        A key of :data:`~.integrators.SCHEMES`.
    f0 : float
        Coriolis parameter.
    stiffness : float
        The restoring force per unit displacement (its magnitude is used).
    dt : float
        The time step.

    Returns
    -------
    float
        The relative error, 0 where there is no slow motion.
    """
    K = abs(float(stiffness))
    if K == 0.0 or dt == 0.0:
        return 0.0
    D = np.array([[[K, 0.0], [0.0, K]]])
    lam, V = np.linalg.eig(step_matrices(scheme, D, dt, f0)[0])
    J = np.zeros((4, 4))
    J[0:2, 2:4] = np.eye(2)
    J[2:4, 0:2] = -D[0]
    J[2:4, 2:4] = [[0.0, f0], [-f0, 0.0]]
    w, W = np.linalg.eig(J)
    num = V[:, int(np.argmin(np.abs(np.angle(lam))))]
    exact = W[:, int(np.argmin(np.abs(w.imag)))]
    if abs(num[0]) == 0.0 or abs(exact[0]) == 0.0:
        return 0.0
    ratio_num, ratio_exact = num[2:4] / num[0], exact[2:4] / exact[0]
    return float(np.linalg.norm(ratio_num - ratio_exact) / np.linalg.norm(ratio_exact))


def spectral_radius(G):
    """The largest eigenvalue modulus of each matrix.

    Parameters
    ----------
    G : ndarray
        Square matrices, shape (..., n, n).

    Returns
    -------
    ndarray
        Their spectral radii, shape (...).
    """
    return np.max(np.abs(np.linalg.eigvals(G)), axis=-1)


def stable_part(D):
    """``D`` (K, 2, 2) with the negative eigenvalues of each (symmetric) matrix clipped to
    zero: the lattice's physically stable branches, with its unstable directions made
    neutral. A matrix with no negative eigenvalue is returned unchanged.

    Parameters
    ----------
    D : ndarray
        Symmetric matrices, shape (K, 2, 2).

    Returns
    -------
    ndarray
        The clipped matrices, a new array of that shape.
    """
    lam, vec = np.linalg.eigh(D)
    out = np.array(D, float, copy=True)
    bad = lam.min(axis=1) < 0.0
    if np.any(bad):
        v = vec[bad]
        out[bad] = np.einsum("kij,kj,klj->kil", v, np.maximum(lam[bad], 0.0), v)
    return out


def flow_growth_rate(D, f0):
    """Largest growth rate of the exact linear flow: > 0 only where the lattice itself is
    unstable (a negative stiffness).

    Parameters
    ----------
    D : ndarray
        Dynamical matrices, shape (K, 2, 2).
    f0 : float
        Coriolis parameter.

    Returns
    -------
    float
        The growth rate (1/time), 0 when every mode is neutral.
    """
    K = D.shape[0]
    J = np.zeros((K, 4, 4))
    J[:, 0:2, 2:4] = np.eye(2)
    J[:, 2:4, 0:2] = -D
    J[:, 2:4, 2:4] = [[0.0, f0], [-f0, 0.0]]
    return max(0.0, float(np.max(np.linalg.eigvals(J).real)))


class StabilityEstimate:
    """The result of :meth:`LatticeModes.estimate`.

    Parameters
    ----------
    **kw
        The attributes below, and the ``scheme``, ``dt`` and ``f0`` estimated.

    Attributes
    ----------
    omega_max : float
        Highest frequency the kernel and lattice admit (without rotation).
    omega_max_dt, f0_dt : float
        The two numbers that decide stability.
    growth : float
        The step's own growth per step: the spectral radius of the step matrix on the
        stable part of the spectrum (each ``D(k)`` with its negative eigenvalues clipped to
        zero, :func:`stable_part`), maximised over the Brillouin zone. Above 1 only where
        the step grows a physically stable branch.
    full_growth : float
        The spectral radius of the step matrix on the full ``D``, maximised over the zone:
        the growth per step a run sees, the lattice's own instability included (equal to
        ``growth`` on a stable lattice).
    flow_growth : float
        ``exp(gamma dt)`` of the exact linear flow (1 unless the lattice is unstable): the
        lattice's physical growth over one step, whatever the scheme.
    stable : bool
        ``growth <= 1 + NEUTRAL_TOL``: the step is numerically stable, whether or not the
        lattice is.
    worst_k : ndarray
        The wave vector of the fastest numerical growth (of ``growth``).
    """

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @property
    def growth_rate_per_step(self):
        """``log(growth)``: the e-foldings per step of the fastest numerically growing mode
        (0 when the step is stable)."""
        return math.log(self.growth)

    def as_dict(self):
        """The estimate as a dict of plain numbers (``worst_k`` a list).

        Returns
        -------
        dict
            Every attribute of the estimate.
        """
        out = dict(self.__dict__)
        out["worst_k"] = [float(v) for v in self.worst_k]
        return out

    def __repr__(self):
        return (
            f"StabilityEstimate(omega_max_dt={self.omega_max_dt:.4g}, f0_dt={self.f0_dt:.4g}, "
            f"growth={self.growth:.6g}, stable={self.stable})"
        )


class LatticeModes:
    """The dynamical matrices of a lattice over a Brillouin-zone sample, computed once.

    Parameters
    ----------
    kernel : Kernel
        Any kernel.
    a1, a2 : array_like
        Primitive lattice vectors (see :func:`~sphswe_cli.core.lattice.lattice_vectors`).
    c0 : float
        Gravity-like constant.
    depth : float
        Rest depth ``H`` the particles carry (``m = H * cell area``); use the largest depth
        of a non-uniform state, since the stiffness grows with it.
    n : int
        Brillouin-zone sample per side.

    Attributes
    ----------
    kvecs : ndarray
        The wave vectors (K, 2).
    D : ndarray
        Their dynamical matrices (K, 2, 2).
    D_stable : ndarray
        The stable part of each (:func:`stable_part`), on which the step's own stability
        is judged; ``D`` itself where the lattice is stable.
    omega_max : float
        The highest frequency of a stable branch (without rotation).
    min_stiffness : float
        The lowest eigenvalue of ``D``: negative where the lattice itself is unstable.
    """

    def __init__(self, kernel, a1, a2, c0, depth, n=24):
        a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
        cell = abs(a1[0] * a2[1] - a1[1] * a2[0])
        self.kvecs = brillouin_samples(a1, a2, n)
        self.D = dynamical_matrix(kernel, a1, a2, self.kvecs, c0 * depth * cell)
        eig = np.linalg.eigvalsh(self.D)
        self.omega_max = float(math.sqrt(max(eig.max(), 0.0)))
        self.min_stiffness = float(eig.min())
        self.D_stable = stable_part(self.D) if self.min_stiffness < 0.0 else self.D

    def growth_rate(self, f0=0.0):
        """Growth rate of the fastest unstable mode of the exact linear flow on this
        lattice: the lattice's own instability, whatever the time step.

        Parameters
        ----------
        f0 : float
            Coriolis parameter.

        Returns
        -------
        float
            The growth rate (1/time), 0 when every mode is neutral.
        """
        return flow_growth_rate(self.D, f0)

    def _flow(self, f0):
        cache = self.__dict__.setdefault("_flow_cache", {})
        if f0 not in cache:
            cache[f0] = flow_growth_rate(self.D, f0)
        return cache[f0]

    def _stable_growth(self, dt, f0, scheme):
        """Spectral radius of the step matrix on the stable part of ``D``, per wave vector."""
        return spectral_radius(step_matrices(scheme, self.D_stable, dt, f0))

    def _is_stable(self, dt, f0, scheme):
        return bool(np.max(self._stable_growth(dt, f0, scheme)) <= 1.0 + NEUTRAL_TOL)

    def estimate(self, dt, f0=0.0, scheme="verlet"):
        """Stability of ``scheme`` with step ``dt`` and Coriolis ``f0``: the step's own
        (``growth``, ``stable``, on the stable part of the spectrum), with the growth a run
        sees (``full_growth``) and the lattice's physical growth (``flow_growth``) beside
        it.

        Parameters
        ----------
        dt : float
            The time step.
        f0 : float
            Coriolis parameter.
        scheme : str
            A key of :data:`~.integrators.SCHEMES`.

        Returns
        -------
        StabilityEstimate
            The estimate, with ``scheme``, ``dt`` and ``f0``.
        """
        rho = self._stable_growth(dt, f0, scheme)
        worst = int(np.argmax(rho))
        growth = float(rho[worst])
        if self.D_stable is self.D:
            full = growth
        else:
            full = float(np.max(spectral_radius(step_matrices(scheme, self.D, dt, f0))))
        return StabilityEstimate(
            omega_max=self.omega_max,
            omega_max_dt=self.omega_max * dt,
            f0_dt=f0 * dt,
            growth=growth,
            full_growth=full,
            flow_growth=math.exp(self._flow(f0) * dt),
            stable=bool(growth <= 1.0 + NEUTRAL_TOL),
            worst_k=self.kvecs[worst],
            scheme=scheme,
            dt=float(dt),
            f0=float(f0),
        )

    def largest_stable_dt(
        self, f0=0.0, scheme="verlet", dt_max=None, samples=400, per_octave=12, octaves=32
    ):
        """Largest ``dt`` such that every step up to it is stable (:meth:`estimate`: no
        physically stable branch grows by more than ``1 + NEUTRAL_TOL`` per step, whatever
        the lattice's own instability does).

        Rotation opens narrow resonance bands near ``f0 dt = n pi`` (just below it, about
        ``(omega/f0)^2`` wide: 7e-3 rad at ``f0 = 20 omega_max``, 5e-4 at 60), far narrower
        than any uniform scan of ``(0, dt_max]`` resolves when ``f0 >> omega_max``. So the
        scan adds, on both sides of each ``n pi / f0`` below ``dt_max``, points at distances
        ``pi 2^(-j/per_octave)`` for ``octaves`` octaves (the first
        :data:`RESONANCE_BANDS_SCANNED` bands), walks them in increasing order until the first
        unstable one, and bisects between it and the last stable one.

        Parameters
        ----------
        f0 : float
            Coriolis parameter.
        scheme : str
            A key of :data:`~.integrators.SCHEMES`.
        dt_max : float, optional
            The largest step considered (default ``4 / omega_max``).
        samples : int
            Points of the uniform scan of ``(0, dt_max]``.
        per_octave, octaves : int
            The scan near each resonance: points per octave of distance, and octaves.

        Returns
        -------
        float
            The largest stable step (``dt_max`` when every step up to it is stable).
        """
        if dt_max is None:
            dt_max = 4.0 / max(self.omega_max, 1e-300)
        f0 = float(f0)
        uniform = np.linspace(dt_max / samples, dt_max, samples)
        near = []
        if f0:
            offsets = math.pi * 2.0 ** (-np.arange(0, per_octave * octaves + 1) / per_octave)
            # the first band is met long before the last when f0 >> omega_max: a few do
            n_max = min(int(abs(f0) * dt_max / math.pi), RESONANCE_BANDS_SCANNED)
            for n in range(1, n_max + 1):
                centre = n * math.pi
                near.append(np.concatenate([centre - offsets, [centre], centre + offsets]))
        grid = np.unique(np.concatenate([uniform] + [x / abs(f0) for x in near]))
        grid = grid[(grid > 0) & (grid <= dt_max)]
        lo = 0.0
        for dt in grid:  # increasing: stop at the first unstable step
            if self._is_stable(dt, f0, scheme):
                lo = dt
                continue
            hi = dt
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                if self._is_stable(mid, f0, scheme):
                    lo = mid
                else:
                    hi = mid
            return float(lo)
        return float(dt_max)


def longitudinal_bound(f0_dt, scheme="verlet", lo=0.0, hi=8.0):
    """Largest stable ``lambda dt^2`` for one longitudinal mode (``D = diag(lambda, 0)``) at
    a given ``f0 dt``: the map docs/model.md §8 quotes (4.0 at 0, 3.66 at 1, ...).

    Parameters
    ----------
    f0_dt : float
        ``f0`` times the step.
    scheme : str
        A key of :data:`~.integrators.SCHEMES`.
    lo, hi : float
        The range of ``lambda dt^2`` searched.

    Returns
    -------
    float
        The bound (``hi`` when every value up to it is stable).
    """
    return _mode_bound(f0_dt, np.diag([1.0, 0.0]), scheme, lo, hi)


def isotropic_bound(f0_dt, scheme="verlet", lo=0.0, hi=8.0):
    """Largest stable ``lambda dt^2`` for an isotropic mode (``D = lambda I``).

    Parameters
    ----------
    f0_dt : float
        ``f0`` times the step.
    scheme : str
        A key of :data:`~.integrators.SCHEMES`.
    lo, hi : float
        The range of ``lambda dt^2`` searched.

    Returns
    -------
    float
        The bound (``hi`` when every value up to it is stable).
    """
    return _mode_bound(f0_dt, np.eye(2), scheme, lo, hi)


def _mode_bound(f0_dt, shape, scheme, lo, hi, samples=800):
    def stable(lam):
        rho = spectral_radius(step_matrices(scheme, (lam * shape)[None], 1.0, f0_dt))
        return rho[0] <= 1.0 + NEUTRAL_TOL

    grid = np.linspace(lo, hi, samples + 1)[1:]
    bad = next((g for g in grid if not stable(g)), None)
    if bad is None:
        return hi
    a, b = bad - (hi - lo) / samples, bad
    for _ in range(50):
        mid = 0.5 * (a + b)
        a, b = (mid, b) if stable(mid) else (a, mid)
    return a

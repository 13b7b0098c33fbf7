"""The error a run will make, predicted from the scene before anything is built.

Every term is a relative L2 norm of the depth anomaly (or of the velocity) at the end time,
from the initial fields sampled on the plan's fine grid and the run's settings; the terms
are independent and add in quadrature. docs/model.md §12 derives each:

* ``kernel``: the kernel's bias on the initial fields: the SPH depth's smoothing
  ``(1 - What(k))`` of the initial spectrum where the masses are not interpolated, and the
  flow's response to the SPH tendency's departure from the exact one (balance);
* ``dispersion``: the inertia-gravity waves of the flow run at the SPH frequency
  ``omega^2 = f0^2 + c0 H k^2 What(k)`` instead of the exact one;
* ``time``: the composition's error on those waves, step by step, and the balanced
  flow's distance from the composition's own balance;
* ``disorder``: the kernel's lattice ripple (on the lattice as the flow's strain deforms it)
  and cut-off, sampled as noise by the particles the flow moves off the lattice: a law
  fitted once on measurements;
* ``remesh``: what the remeshes of a remeshed run smooth: the kernel's bias once per remesh
  with lattice masses, squared with corrected ones, nothing with interpolated ones (a
  remeshed run's disorder and mixing are counted over the time between remeshes only);
* ``sums``: the sums' own floor: the spectral sums' tolerance, or float64's rounding;
* ``float32``: the rounding floor of single precision.
"""

import math

import numpy as np

from . import core

#: shells of |k| on which the wave numbers are gathered
SHELLS = 256
#: no term is larger than this (an error of 2 is a field of the right size, wrong sign)
CAP = 2.0
#: the disorder law (docs/model.md §12), fitted on the `make tradeoff` runs:
#: ``SCALE * (ripple + truncation) * min(excursion / spacing, 1) / (rms anomaly / H)``, at most
#: ``SATURATION`` (the error of a field as large as the signal and unrelated to it)
DISORDER_SCALE = 0.6
DISORDER_SATURATION = 1.2
#: ... and at most ``(strain / DISORDER_STRAIN) ** 2``: a lattice the flow does not deform
#: samples no ripple (the vortex of `make tradeoff` strains by 0.27, a linear wave by 1e-5)
DISORDER_STRAIN = 0.1
#: the float32 floor, fitted on `make precision` (the demo's vortex, 145 and 1155 steps):
#: ``SCALE * 2**-24 * steps ** POWER`` of the mean depth, over the anomaly's rms
FLOAT32_SCALE = 16.0
FLOAT32_STEPS_POWER = 0.25
#: a phase error e on a standing wave leaves |cos(wt) - cos(wt + e)|, whose mean square
#: over the waves' phases is e^2 / 2
PHASES = math.sqrt(0.5)
TERMS = ("kernel", "dispersion", "time", "disorder", "remesh", "sums", "float32")
#: above this mixing index (:meth:`Spectrum.mixing`) the flow disorders its particles within
#: the run, and the noise that makes is not in the prediction (docs/model.md §12)
MIXING_CAVEAT = 0.25
#: above this strain of its lattice (the flow's largest rate of deformation times the
#: excursion) the flow rearranges its particles, and the noise that can grow from it is not
#: in the prediction (fitted: the dipole of docs/accuracy.md strained 1.2 and the demo's
#: vortex 0.75 stay clean; the balanced_vortex preset strained 2.2 and the tight dipole 2.7
#: rot, their noise the same at 16,384 and 65,536 particles; remeshed, they do not)
STRAIN_CAVEAT = 1.5
#: the spectral sums' rms error over their tolerance (a bound), fitted on the spectral
#: Gaussian at tolerance 1e-4 and 65,536 particles (`make tradeoff`)
SUMS_RMS = 0.1
#: float64's rounding, relative, per sqrt(step), on the mean depth
FLOAT64_ROUNDING = 2.0**-52
#: the dispersion term takes the lattice's own frequency (:func:`lattice_frequency`) at
#: this many of the strongest waves, down to this fraction of the strongest; the rest the
#: continuum's
LATTICE_WAVES = 512
LATTICE_WAVES_FLOOR = 1e-6
#: the ripple of the strained lattice: the largest over this many orientations of the
#: flow's shear relative to the lattice rows, in [0, pi)
SHEAR_ANGLES = 12
#: the largest shear of the lattice the ripple is taken at: a flow that shears it further
#: has rearranged its particles rather than kept an affine lattice (the long-horizon runs
#: of docs/accuracy.md reach 1.7 and stay within the law); it also bounds the wave numbers
#: the transform is summed at
SHEAR_MAX = 2.0
#: the power of the kernel's bias ``1 - What`` that one remesh leaves on the depth, by how
#: it makes its masses (:mod:`.remesh`): lattice masses smooth once more, the Richardson
#: step squares that, interpolated masses are the depth at every site
REMESH_BIAS_POWER = {"lattice": 1, "corrected": 2, "interpolate": None}


def _grid(shape, Lx, Ly):
    ny, nx = shape
    kx = 2.0 * math.pi * np.fft.fftfreq(nx, Lx / nx)[None, :]
    ky = 2.0 * math.pi * np.fft.fftfreq(ny, Ly / ny)[:, None]
    return kx * np.ones(shape), ky * np.ones(shape)


class Spectrum:
    """The initial fields in Fourier space and their split into the linear modes:
    ``vortical`` (steady) and ``wave`` (inertia-gravity), at each wave number, in the energy
    inner product ``c0 h h* + H (u u* + v v*)`` where they are orthogonal."""

    def __init__(self, fields, Lx, Ly, c0, f0):
        h, u, v = fields
        self.H = float(np.mean(h))
        self.c0, self.f0 = c0, f0
        self.kx, self.ky = _grid(h.shape, Lx, Ly)
        self.k = np.hypot(self.kx, self.ky)
        self.h, self.u, self.v = h, u, v
        self.state = np.stack([np.fft.fft2(h - self.H), np.fft.fft2(u), np.fft.fft2(v)])
        self.norm_h = float(np.sqrt(np.sum(np.abs(self.state[0]) ** 2)))
        self.norm_u = float(np.sqrt(np.sum(np.abs(self.state[1:]) ** 2)))
        ones = np.ones_like(self.state[0])
        self._g = np.stack([f0 * ones, -1j * c0 * self.ky * ones, 1j * c0 * self.kx * ones])
        self._weight = np.array([c0, self.H, self.H])[:, None, None]
        self._gg = np.sum(self._weight * np.abs(self._g) ** 2, axis=0)
        self.speed = float(np.max(np.hypot(u, v)))
        #: the largest rate of deformation (the velocity gradient's symmetric part, its
        #: Frobenius norm): what moves neighbours relative to one another
        ux, uy, vx, vy = self.dx(u), self.dy(u), self.dx(v), self.dy(v)
        self.deformation = float(np.max(np.sqrt(ux**2 + vy**2 + 0.5 * (uy + vx) ** 2)))
        #: the restoring force on a displaced particle: c0 times the depth's largest
        #: curvature (half its Laplacian)
        self.stiffness = 0.5 * c0 * float(np.max(np.abs(self.dx(self.dx(h)) + self.dy(self.dy(h)))))
        #: the initial state's depth-equivalent amplitudes in the two modes (:meth:`split`)
        self.vortical, self.wave = self.split(self.state)
        ev, ew = float(np.sum(self.vortical**2)), float(np.sum(self.wave**2))
        #: the energy fraction of the flow in its steady (vortical) mode
        self.balanced = ev / (ev + ew) if ev + ew > 0 else 0.0

    def dx(self, a):
        return np.real(np.fft.ifft2(1j * self.kx * np.fft.fft2(a)))

    def dy(self, a):
        return np.real(np.fft.ifft2(1j * self.ky * np.fft.fft2(a)))

    def split(self, a):
        """``(vortical, wave)``: the depth-equivalent amplitudes (the square root of the
        energy over c0) of ``a``'s two parts at each wave number."""
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(self._gg > 0, np.sum(self._weight * a * np.conj(self._g), 0) / self._gg, 0)
        on = c[None] * self._g
        amp = [
            np.sqrt(np.sum(self._weight * np.abs(x) ** 2, axis=0) / self.c0) for x in (on, a - on)
        ]
        return amp[0], amp[1]

    def mixing(self, T):
        """The rate at which the flow advects its own vorticity (rms of ``u . grad zeta``
        over rms of ``zeta``) times how long it carries a particle one way
        (:meth:`excursion`): 0 for a steady vortex or a linear wave, about 1 for a flow that
        mixes its particles within the run."""
        zeta = self.dx(self.v) - self.dy(self.u)
        size = float(np.sqrt(np.mean(zeta**2)))
        if not size > 0:
            return 0.0
        adv = self.u * self.dx(zeta) + self.v * self.dy(zeta)
        return self.excursion(T) * float(np.sqrt(np.mean(adv**2))) / size

    def excursion(self, T):
        """How long the flow carries a particle one way over ``T``: ``T`` for its steady
        part, ``1 / omega`` (at most ``T``) for its waves, weighted by their energies."""
        ev, ew = float(np.sum(self.vortical**2)), float(np.sum(self.wave**2))
        if not ev + ew > 0:
            return 0.0
        omega = float(np.sum(self.wave**2 * self.omega()) / ew) if ew > 0 else 0.0
        back = min(T, 1.0 / omega) if omega > 0 else T
        return (ev * T + ew * back) / (ev + ew)

    def omega(self, w=1.0):
        return np.sqrt(self.f0**2 + self.c0 * self.H * self.k**2 * w)

    def tendency(self, h, rho=None):
        """The exact tendency of the state (h, u, v) in Fourier space; with ``rho`` the
        SPH one, whose depth is ``h`` and whose masses carry ``rho``."""
        u, v, c0, f0 = self.u, self.v, self.c0, self.f0
        rho = h if rho is None else rho
        return np.stack(
            [
                np.fft.fft2(-(self.dx(rho * u) + self.dy(rho * v))),
                np.fft.fft2(-(u * self.dx(u) + v * self.dy(u)) + f0 * v - c0 * self.dx(h)),
                np.fft.fft2(-(u * self.dx(v) + v * self.dy(v)) - f0 * u - c0 * self.dy(h)),
            ]
        )


def _rel(amp, norm):
    return min(float(np.sqrt(np.sum(amp**2))) / norm, CAP) if norm > 0 else 0.0


def _waves(spec, tend):
    """The inertia-gravity waves' depth-equivalent amplitude at each wave number: the
    tendency's part off the steady mode over the wave's frequency (a free wave's own
    amplitude; none for a steady flow, balanced to all orders)."""
    omega = spec.omega()
    _, forced = spec.split(tend)
    with np.errstate(divide="ignore", invalid="ignore"):
        amp = np.where(omega > 0, forced / omega, 0.0)
    amp[0, 0] = 0.0
    return amp


def lattice_frequency(spec, kernel, vectors, amp, kmax, omega):
    """``omega`` with the SPH frequency of the lattice itself where the waves ``amp`` are
    strongest: ``omega^2 = f0^2 + k.D(k).k / k^2`` from the lattice's dynamical matrix, the
    continuum's ``c0 H k^2 What(k)`` plus the lattice's aliasing (which a compact kernel's
    short support makes comparable to its bias)."""
    flat = amp.ravel() * (spec.k.ravel() <= kmax)
    if not np.any(flat > 0):
        return omega
    order = np.argsort(flat)[::-1][:LATTICE_WAVES]
    order = order[flat[order] > LATTICE_WAVES_FLOOR * flat[order[0]]]
    kv = np.column_stack([spec.kx.ravel()[order], spec.ky.ravel()[order]])
    a1, a2 = (np.asarray(a, float) for a in vectors)
    cell = abs(a1[0] * a2[1] - a1[1] * a2[0])
    D = core.dynamical_matrix(kernel, a1, a2, kv, spec.c0 * spec.H * cell)
    along = np.einsum("ki,kij,kj->k", kv, D, kv) / np.sum(kv * kv, axis=1)
    out = omega.copy().ravel()
    out[order] = np.sqrt(spec.f0**2 + np.maximum(along, 0.0))
    return out.reshape(omega.shape)


def shells(k, power, kmax, floor=None):
    """``(centre, power)`` of :data:`SHELLS` shells of ``|k|`` (at their power-weighted mean
    ``|k|``) holding ``power`` (entries at or below ``floor``, by default 1e-30 of the
    total, left out), wave numbers beyond ``kmax`` merged at ``kmax``."""
    if floor is None:
        floor = 1e-30 * max(float(np.sum(power)), 1e-300)
    keep = power > floor
    if not keep.any():
        return np.zeros(0), np.zeros(0)
    k, power = np.minimum(k[keep], kmax), power[keep]
    edges = np.linspace(0.0, float(k.max()) * (1.0 + 1e-12), SHELLS + 1)
    shell = np.clip(np.searchsorted(edges, k, side="right") - 1, 0, SHELLS - 1)
    total = np.bincount(shell, power, SHELLS)
    full = total > 0
    return np.bincount(shell, power * k, SHELLS)[full] / total[full], total[full]


def kernel_transform(kernel, k):
    """``What`` at the wave numbers ``k`` (any shape), real."""
    flat = np.real(core.spectral.transform(kernel, np.ravel(k)))
    return flat.reshape(np.shape(k))


def _reciprocal_lengths(a1, a2, images):
    B = 2.0 * math.pi * np.linalg.inv(np.array([a1, a2], float).T).T
    m = np.arange(-images, images + 1)
    M, N = np.meshgrid(m, m)
    k = np.hypot(*(B @ np.stack([M.ravel(), N.ravel()])))
    return k[k > 0]


def alias_ripple(kernel, a1, a2, images=8):
    """The depth ripple of a perfect lattice of vectors ``a1``, ``a2`` at uniform depth,
    from the kernel's transform (Poisson summation): ``2 sum |What(G)|`` over the
    reciprocal lattice vectors ``G != 0`` up to ``images`` in each direction. It is the
    kernel's own, free of the spectral sums' tolerance."""
    k = _reciprocal_lengths(a1, a2, images)
    return 2.0 * float(np.sum(np.abs(kernel_transform(kernel, k))))


def strained_ripple(kernel, a1, a2, strain, images=8):
    """The largest :func:`alias_ripple` of the lattice ``a1``, ``a2`` at rest and sheared
    by ``strain`` (the Frobenius norm of the strain tensor: a simple shear of
    ``sqrt(2) strain``, at most :data:`SHEAR_MAX`) along any of :data:`SHEAR_ANGLES`
    directions. A lattice the flow has deformed brings reciprocal vectors closer to the
    origin, where a narrow kernel's transform is much larger (the Gaussian of width 1
    spacing: 11 times the rest ripple at the `make tradeoff` vortex's strain of 0.27)."""
    a1, a2 = np.asarray(a1, float), np.asarray(a2, float)
    shear = min(math.sqrt(2.0) * strain, SHEAR_MAX)
    lattices = [np.eye(2)]
    if shear > 0:
        for angle in np.arange(SHEAR_ANGLES) * math.pi / SHEAR_ANGLES:
            c, s = math.cos(angle), math.sin(angle)
            R = np.array([[c, -s], [s, c]])
            lattices.append(R @ np.array([[1.0, shear], [0.0, 1.0]]) @ R.T)
    k = np.stack([_reciprocal_lengths(F @ a1, F @ a2, images) for F in lattices])
    return 2.0 * float(np.max(np.sum(np.abs(kernel_transform(kernel, k)), axis=1)))


def predict(
    spec,
    kernel,
    *,
    masses,
    spacing,
    dt,
    steps,
    scheme,
    truncation,
    vectors,
    precision,
    sums_tolerance=None,
    remesh=None,
):
    """The predicted error: ``{"depth": {"total", "terms"}, "velocity": {...}}``; None for
    a uniform initial depth, whose anomaly no error can be relative to.

    ``spec``: the initial :class:`Spectrum`; ``masses``: the plan's mass rule;
    ``spacing``: the particles' mean spacing; ``truncation``: the kernel's value at its
    cut-off, relative to its peak; ``vectors``: the lattice's primitive vectors (its
    ripple, :func:`strained_ripple`, and its own wave frequencies);
    ``precision``: ``float64`` or ``float32``; ``sums_tolerance``: the spectral sums'
    relative accuracy (the NUFFTs' tolerance; None for direct sums); ``remesh``: ``(steps
    between remeshes, masses)`` of a remeshed run, or None.
    """
    if not spec.norm_h > 0:
        return None
    T = dt * steps
    kmax = math.pi / spacing  # the particles' Nyquist wave number
    w = kernel_transform(kernel, np.minimum(spec.k, kmax))
    norm = spec.norm_h
    terms = dict.fromkeys(TERMS, 0.0)
    terms_u = dict.fromkeys(TERMS, 0.0)
    tend = spec.tendency(spec.h)
    hh = spec.state[0]
    if masses == "interpolate":  # the SPH depth is the initial one, its masses deconvolved
        safe = np.where(w > 1e-3, w, 1.0)
        rho = spec.H + np.real(np.fft.ifft2(np.where(w > 1e-3, hh / safe, hh)))
        bias0 = np.zeros_like(spec.k)
        sph = spec.tendency(spec.h, rho)
        sph[0] *= w
    else:  # the SPH depth is the initial one smoothed
        smooth = spec.H + np.real(np.fft.ifft2(w * hh))
        bias0 = np.abs((w - 1.0) * hh)
        sph = spec.tendency(smooth, spec.h)
        sph[0] *= w
    # (the depth tendency's linear part, W times the exact one, is the dispersion's)
    sph[0] += (1.0 - w) * np.fft.fft2(-spec.H * (spec.dx(spec.u) + spec.dy(spec.v)))
    vortical, wave = spec.split(sph - tend)
    omega = spec.omega()
    with np.errstate(divide="ignore", invalid="ignore"):
        response = np.where(omega > 0, wave / omega, 0.0) + np.minimum(vortical * T, CAP * norm)
    response[0, 0] = 0.0
    terms["kernel"] = _rel(np.maximum(bias0, response), norm)
    # the waves at the SPH frequency: their phase error over the run
    amp = _waves(spec, tend)
    omega_sph = spec.omega(w)
    omega_sph = lattice_frequency(spec, kernel, vectors, amp, kmax, omega_sph)
    shift = np.minimum(np.abs(omega_sph - omega) * T, CAP)
    terms["dispersion"] = PHASES * _rel(amp * shift, norm)
    centre, power = shells(spec.k, amp**2, kmax)
    if centre.size:
        err = core.step_error(kernel, centre, spec.c0, spec.H, spec.f0, dt, scheme)
        terms["time"] = PHASES * _rel(np.sqrt(power) * np.minimum(steps * err, CAP), norm)
    # the balanced part of the flow, off the scheme's own balance (docs/model.md §12)
    imbalance = core.balance_error(scheme, spec.f0, spec.stiffness, dt)
    terms["time"] = math.hypot(terms["time"], spec.balanced * imbalance)
    # a remesh puts the particles back on their lattice: what disorders them is the flow
    # between two remeshes
    fresh = T if remesh is None else min(T, dt * remesh[0])
    if remesh is not None:
        power = REMESH_BIAS_POWER[remesh[1]]
        if power is not None:
            count = steps // remesh[0]
            bias = np.minimum(count * np.abs(1.0 - w) ** power, CAP) * np.abs(hh)
            terms["remesh"] = _rel(bias, norm)
    # (a lattice the flow does not deform moves as a whole and samples no ripple)
    strain = spec.deformation * spec.excursion(fresh)
    moved = min(spec.speed * spec.excursion(fresh) / spacing, (strain / DISORDER_STRAIN) ** 2, 1.0)
    disorder = strained_ripple(kernel, *vectors, strain) + truncation
    rms = norm / spec.k.size / spec.H  # the anomaly's rms over the mean depth
    terms["disorder"] = min(DISORDER_SCALE * disorder * moved / rms, DISORDER_SATURATION)
    relative = spec.H * spec.k.size / norm  # the mean depth over the anomaly's rms
    # the sums' own floor: the spectral tolerance, or float64's rounding
    floor = SUMS_RMS * sums_tolerance if sums_tolerance else FLOAT64_ROUNDING * math.sqrt(steps)
    terms["sums"] = min(floor * relative, CAP)
    if precision == "float32":
        floor = FLOAT32_SCALE * 2.0**-24 * steps**FLOAT32_STEPS_POWER
        terms["float32"] = min(floor * relative, CAP)
    # the velocity's terms: the same error states, as the velocity of waves of that depth
    ratio = math.sqrt(spec.c0 / spec.H) * norm / spec.norm_u if spec.norm_u > 0 else 0.0
    for name in TERMS:
        terms_u[name] = min(terms[name] * ratio, CAP)

    def total(t):
        return min(math.sqrt(sum(x * x for x in t.values())), CAP)

    mixing = spec.mixing(fresh)
    caveats = []
    if strain > STRAIN_CAVEAT:
        within = "the run" if remesh is None else "the time between remeshes"
        caveats.append(
            f"the flow strains its lattice by {strain:.2g} within {within} (above "
            f"{STRAIN_CAVEAT:g}), enough to rearrange its particles: the particle noise that "
            "can grow from it is not in this prediction (diagnostics.quality's u_U_rms_rel "
            "measures it during the run; remeshing keeps it down)"
        )
    if mixing > MIXING_CAVEAT:
        within = "the run" if remesh is None else "the time between remeshes"
        caveats.append(
            f"the flow advects its own vorticity fast enough to mix its particles within "
            f"{within} (mixing index {mixing:.2g}, above {MIXING_CAVEAT:g}): the particle noise "
            "that makes is not in this prediction (diagnostics.quality's u_U_rms_rel measures "
            "it during the run)"
        )
    return {
        "mixing": mixing,
        "strain": strain,
        "caveats": caveats,
        "depth": {"total": total(terms), "terms": terms},
        # (None where the initial flow is at rest: no velocity to be relative to)
        "velocity": {"total": total(terms_u), "terms": terms_u} if spec.norm_u > 0 else None,
    }

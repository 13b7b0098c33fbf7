"""Scenario -> a frozen :class:`RunPlan`: every derived number, every cross-field rule.

The plan is made before anything large is built: the lattice's shape and particle count,
the kernel in box units, the time step (given, or from the CFL rule on the initial fields),
the steps and every cadence in whole steps, the output grid, the stability of the step
(the lattice's modes under the scheme's own step matrix) and the accuracy estimates (the
kernel's lattice ripple and truncation level). Rules that tie sections of a scenario
together are checked here and nowhere else; rules inside one section are the schema's.
Every failure is an :class:`~.errors.InputError` that names the key.

The plan is stored in every file of a run (attribute ``plan``, JSON) and in every
checkpoint; ``sphswe validate`` prints it and ``sphswe analyze`` reads it back.
"""

import contextlib
import dataclasses
import json
import math
import os
from dataclasses import dataclass

import cf_units
import numpy as np

from . import core, initial, loopbuild, predict
from .errors import InputError
from .scenario import culprits
from .scenario.schema import Kernel

WHOLE_STEP_TOL = 1e-9
#: the fine grid on which the plan samples the initial fields (max depth, max speed, sign)
FIELD_SAMPLES = 256
#: memory a run needs per particle, bytes: the core's 144 (make bench, 1e6 particles) and
#: the copies that diagnostics and output make of a few particle arrays
BYTES_PER_PARTICLE = 400
#: memory per grid point (the fields and the SPH sums' work arrays, float64) and per loop
#: point (positions, velocities, segment work, the padded output frame)
BYTES_PER_GRID_POINT = 120
BYTES_PER_LOOP_POINT = 160
#: refuse a run whose output would fill more than this fraction of the free disk space,
#: warn above WARN
DISK_REFUSE, DISK_WARN = 1.0, 0.5
#: tracer loops are warned about above this lattice ripple (max |grad h| spacing / H)
RIPPLE_WARNING = 1e-2
#: warn when unstable lattice modes grow by more than this many e-foldings over the run
LATTICE_EFOLDINGS_WARNING = 1.0
#: warn when the cut kernel is still above this fraction of its peak at the cut-off: a
#: Gaussian cut at 3 widths (exp(-9) = 1.2e-4) has an error floor that more particles do
#: not remove, cut at 3.5 widths (4.8e-6) or 4 (1.1e-7) it converges
#: (docs/accuracy.md)
TRUNCATION_WARNING = 1e-5
#: warn when the kernel's depth ripple on the lattice exceeds this fraction of the initial
#: depth's relative variation: on the balanced vortex (a 1% anomaly) every setting with a
#: ripple above 1e-5 scored worse than doing nothing, every one below it better
#: (docs/accuracy.md)
DEPTH_RIPPLE_WARNING = 1e-3
#: refuse a kernel whose values would lose more than this fraction to rounding in the run's
#: precision: a kernel so flat across its support (a Gaussian far wider than its cut-off,
#: an IMQ with a huge c) that its values are differences of nearly equal numbers
KERNEL_ROUNDING_LIMIT = 1e-3
#: the most steps a run may have (its step counter, its files' indices are 64-bit)
MAX_STEPS = 2**63 - 1
#: with spectral sums (no cut-off at half the box), the longest support allowed, in box
#: sides: beyond, the kernel smooths over the whole box (and its transform's tests, and
#: the lattice that measures its ripple, grow without bound)
SPECTRAL_SUPPORT_LIMIT = 1.0


@dataclass(frozen=True)
class Stability:
    """The step's linear stability on the initial lattice (:class:`core.LatticeModes`), and
    the lattice's own: ``lattice_growth_rate`` is the growth rate (per unit time) of the
    fastest unstable lattice mode of the exact linear flow (0 when the lattice is stable),
    ``lattice_efoldings`` that times the run's duration."""

    omega_max: float
    omega_max_dt: float
    f0_dt: float
    growth_per_step: float
    stable: bool
    lattice_growth_rate: float
    lattice_efoldings: float


@dataclass(frozen=True)
class Accuracy:
    """Accuracy estimates known before the run.

    ``lattice_ripple``: ``max |grad h| * spacing / H`` between the sites of the perfect
    lattice at rest, the depth gradient a tracer feels where the fluid is uniform (0 for an
    ideal kernel). ``depth_ripple``: ``(max h - min h) / mean h`` there (at grid points),
    ``depth_bias`` the depth's relative error at the lattice's particles, and
    ``depth_variation`` ``(max - min) / mean`` of the initial depth: the signal the ripple
    must stay far below. ``truncation``: the untruncated kernel's value at the cut-off
    relative to its peak (0 for compact kernels). ``mass_conditioning``: the smallest
    over the largest eigenvalue of the kernel matrix on the perfect lattice (the lattice
    sums of the kernel's transform), the conditioning of the interpolated-mass solve: its
    inverse amplifies round-off in the masses; ``masses: auto`` interpolates only where it
    is at least ``MASS_CONDITIONING_MIN``. ``time_error``: the composition's expected
    error of the depth anomaly at the end (relative L2), by linear theory: the initial
    state's inertia-gravity-wave part, mis-stepped at each wave number (None for a uniform
    depth; docs/model.md §3).
    """

    lattice_ripple: float
    depth_ripple: float
    depth_bias: float
    depth_variation: float
    truncation: float
    # (absent from the plans of runs written before they were estimated)
    mass_conditioning: float = math.nan
    time_error: float | None = None
    #: the error predicted at the end (:func:`.predict.predict`): for ``depth`` and
    #: ``velocity``, the ``total`` and its named ``terms``
    predicted_error: dict | None = None


@dataclass(frozen=True)
class RunPlan:
    """Everything a run derives from its scenario. Lengths in box units unless named
    ``*_spacings``; times in the scenario's time unit."""

    lattice: str
    masses: str
    lattice_shape: tuple
    particles: int
    spacing: float
    kernel: str
    support_spacings: float
    support: float
    kernel_params: dict
    neighbours: float
    dt: float
    dt_from: str
    steps: int
    t_end: float
    output_every: int
    diagnostics_every: int
    checkpoint_every_steps: int | None
    checkpoint_every_minutes: float | None
    checkpoint_keep: int
    grid_shape: tuple
    depth_min0: float
    depth_max0: float
    speed_max0: float
    stability: Stability
    accuracy: Accuracy
    loops: tuple
    warnings: tuple
    #: estimated peak memory and bytes written (files and checkpoints) by the whole run
    memory_bytes: int = 0
    output_bytes: int = 0
    #: how the sums are evaluated; for spectral sums the accuracy target, the Fourier modes
    #: and the NUFFTs' tolerance that follow from it
    evaluation: str = "direct"
    tolerance: float | None = None
    modes: tuple | None = None
    nufft_tolerance: float | None = None
    #: noise control: steps between remeshes (None: never) and how the masses are made
    remesh_every: int | None = None
    remesh_masses: str | None = None
    #: the flow's physical scales, each ``[value, unit]`` (:func:`_scales`)
    scales: dict = dataclasses.field(default_factory=dict)
    #: how the CFL step was shortened to divide the output cadence ("" where it was not)
    dt_fitted: str = ""
    #: what the scene does not ask for, and the run therefore does not compute
    left_out: tuple = ()

    def to_dict(self):
        return dataclasses.asdict(self)

    def to_json(self):
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d):
        d = dict(d)
        d["stability"] = Stability(**d["stability"])
        d["accuracy"] = Accuracy(**d["accuracy"])
        for key in ("lattice_shape", "grid_shape", "warnings", "left_out"):
            if key in d:
                d[key] = tuple(d[key])
        if d.get("modes") is not None:
            d["modes"] = tuple(d["modes"])
        d["loops"] = tuple(tuple(lp) for lp in d["loops"])
        return cls(**d)

    @classmethod
    def from_json(cls, text):
        return cls.from_dict(json.loads(text))

    def with_steps(self, steps):
        """The same plan run for another number of steps (extending a run)."""
        return dataclasses.replace(self, steps=int(steps), t_end=int(steps) * self.dt)

    def model(self, scenario):
        """The :class:`core.Model` the plan's scenario asks for."""
        kernel = core.make_kernel(self.kernel, self.support, **self.kernel_params)
        return core.Model(
            Lx=scenario.domain.Lx,
            Ly=scenario.domain.Ly,
            kernel=kernel,
            c0=scenario.physics.c0,
            f0=scenario.physics.f0,
            momentum=scenario.momentum,
            evaluation=self.evaluation,
            tolerance=self.tolerance,
        )

    def lines(self):
        """The plan as ``key: value`` lines, for people."""
        out = []
        for key, value in self.to_dict().items():
            if key == "scales":
                out += [
                    f"scales.{k}: {_show(v[0])}" + (f" {v[1]}" if v[1] else "")
                    for k, v in value.items()
                    if v[0] is not None
                ]
            elif isinstance(value, dict) and key != "kernel_params":
                out += _flat_lines(key, value)
            elif key == "warnings":
                out += [f"warning: {w}" for w in value]
            elif key == "left_out":
                out += [f"left_out: {w}" for w in value]
            else:
                out.append(f"{key}: {_show(value)}")
        return out


def _flat_lines(prefix, d):
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out += _flat_lines(f"{prefix}.{k}", v)
        else:
            out.append(f"{prefix}.{k}: {_show(v)}")
    return out


def _show(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return str(v)


def whole_steps(value, dt, key):
    """``value / dt`` as a whole number of steps, or an InputError naming ``key``."""
    n = value / dt
    if not math.isfinite(n):
        raise InputError(f"{key}={value!r} is not a finite number of steps of dt={dt!r}")
    k = int(round(n))
    if k < 1 or abs(n - k) > WHOLE_STEP_TOL * max(1.0, n):
        raise InputError(
            f"{key}={value!r} is not a whole number of steps of dt={dt!r} "
            f"({n:.6g} steps); the step is never shortened to land on it"
        )
    return k


def _kernel_keys(sc, support_spacings):
    """The kernel keys that shape it, as ``key=value`` (defaults included: a default
    width or R follows from the support)."""
    k = sc.kernel
    own = core.KERNEL_PARAMETERS[k.type]
    out = [
        f"kernel.type={k.type}",
        f"kernel.support={support_spacings:g}" + ("" if k.support is not None else " (default)"),
    ]
    if "width" in own:
        out.append(
            f"kernel.width={k.width:g}"
            if k.width is not None
            else f"kernel.width={k.resolved_width:g} (default"
            + (
                f" of order {k.resolved_order})"
                if k.type == "periodic_gaussian" and core.DEFAULT_PERIODIC_WIDTH[k.resolved_order]
                else " support/4)"
            )
        )
    if "R" in own:
        out.append(
            f"kernel.R={k.R:g}"
            if k.R is not None
            else f"kernel.R={support_spacings / 2.5:g} (default support/2.5)"
        )
    if "c" in own:
        out.append(f"kernel.c={k.c:g}")
    if k.resolved_order is not None:
        out.append(f"kernel.order={k.resolved_order}" + (" (default)" if k.order is None else ""))
    return ", ".join(out)


def _kernel(sc, spacing, support):
    k = sc.kernel
    params = {}
    if k.width is not None:
        params["width"] = k.width * spacing
    elif k.type == "periodic_gaussian" and core.DEFAULT_PERIODIC_WIDTH[k.resolved_order]:
        params["width"] = core.DEFAULT_PERIODIC_WIDTH[k.resolved_order] * spacing
    # (otherwise the kernel's own default: a quarter of the support)
    if k.R is not None:
        params["R"] = k.R * spacing
    if "c" in core.KERNEL_PARAMETERS[k.type]:
        params["c"] = k.c
    if k.resolved_order not in (None, 2):
        params["order"] = k.resolved_order
    support_spacings = support / spacing
    try:
        with np.errstate(all="raise"):
            kernel = core.make_kernel(k.type, support, **params)
    except ValueError as exc:
        raise InputError(f"kernel: {exc}") from None
    except (ArithmeticError, FloatingPointError) as exc:
        raise InputError(
            f"{_kernel_keys(sc, support_spacings)}: the {k.type} kernel cannot "
            f"be computed in floating point with these ({exc}); bring them to "
            "a moderate range"
        ) from None
    _check_kernel(sc, kernel, spacing, support_spacings)
    return kernel, params


def _check_kernel(sc, kernel, spacing, support_spacings):
    """Refuse a kernel that the run's arithmetic cannot represent: non-finite constants, a
    kernel so flat across its support that rounding swamps its variation, or one so narrow
    that a particle's nearest neighbours weigh less than its rounding."""
    keys = _kernel_keys(sc, support_spacings)
    if kernel.periodic:
        _check_periodic_kernel(sc, kernel, keys)
        return
    eps = float(np.finfo(sc.precision).eps)
    try:
        with np.errstate(all="ignore"):
            w0, w1 = (
                float(v) * kernel.support**2
                for v in kernel.value(np.array([0.0, min(spacing, 0.999 * kernel.support)]))
            )
            truncation = float(kernel.truncation)
            integral = _kernel_integral(kernel)
    except ArithmeticError:  # numba's division by zero, an overflow
        w0 = w1 = truncation = integral = math.nan
    if not (
        all(math.isfinite(v) for v in kernel.params)
        and math.isfinite(w0)
        and math.isfinite(w1)
        and math.isfinite(truncation)
    ):
        raise InputError(
            f"{keys}: the {kernel.name} kernel cannot be computed in floating "
            "point with these (its constants over- or underflow); bring them to "
            "a moderate range"
        )
    variation = 1.0 - truncation
    flat = (
        f"the {kernel.name} kernel is flat across its support (it varies by "
        f"{variation:.3g} of its value)"
    )
    flat_hint = {
        "gaussian": "a smaller kernel.width (or a larger kernel.support)",
        "imq": "a smaller kernel.c (or a smaller kernel.R)",
    }.get(kernel.name, "other kernel settings")
    if variation < KERNEL_ROUNDING_LIMIT and eps / max(variation, 1e-300) > KERNEL_ROUNDING_LIMIT:
        raise InputError(
            f"{keys}: {flat}, so {sc.precision} rounding ({eps:.2g}) would be "
            f"{eps / max(variation, 1e-300):.3g} of that variation and every SPH "
            f"sum noise; use {flat_hint}"
        )
    if variation > 0.5 and spacing < kernel.support and not w1 >= eps * abs(w0):
        hint = {"gaussian": "a larger kernel.width", "imq": "a larger kernel.c"}.get(
            kernel.name, "a larger kernel.support"
        )
        raise InputError(
            f"{keys}: the {kernel.name} kernel is so narrow that a neighbour one mean "
            f"spacing away weighs {max(w1 / w0, 0.0):.3g} of a particle's own weight, below "
            f"{sc.precision} rounding ({eps:.2g}): the particles would not feel each other; "
            f"use {hint}"
        )
    if not (kernel.params[0] > 0 and w0 > 0 and abs(integral - 1.0) <= KERNEL_ROUNDING_LIMIT):
        why = (
            f"its normalisation constant comes out {kernel.params[0]:.3g}"
            if not kernel.params[0] > 0
            else f"its value at the centre comes out {w0:.3g}"
            if not w0 > 0
            else f"its integral over the plane comes out {integral:.6g}, not 1"
            if math.isfinite(integral)
            else "its integral is not finite"
        )
        if variation < 0.01:
            raise InputError(
                f"{keys}: {flat}, so much that its normalisation is lost to "
                f"float64 rounding ({why}); use {flat_hint}"
            )
        raise InputError(
            f"{keys}: the {kernel.name} kernel cannot be normalised in floating "
            f"point with these ({why}); bring them to a moderate range"
        )


def _kernel_integral(kernel, panels=64, nodes=16):
    """``int W 2 pi r dr`` of a real-space kernel by Gauss–Legendre panels (uniform, and
    refined geometrically towards the centre, where a narrow kernel lives): 1 for a kernel
    whose normalisation survived floating point."""
    edges = np.unique(
        np.concatenate([np.linspace(0.0, 1.0, panels + 1), np.geomspace(1e-6, 1.0 / panels, 24)])
    )
    xg, wg = np.polynomial.legendre.leggauss(nodes)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    q = (mid[:, None] + half[:, None] * xg[None, :]).ravel()
    weight = (half[:, None] * wg[None, :]).ravel()
    r = q * kernel.support
    with np.errstate(all="ignore"):
        return float(np.sum(2.0 * math.pi * kernel.value(r) * r * weight) * kernel.support)


def _check_periodic_kernel(sc, kernel, keys):
    """Refuse a periodic kernel whose Fourier series has fallen below rounding at the
    box's longest wave: it is flat across the box, the sums are the mean depth alone and
    the particles feel no force."""
    eps = float(np.finfo(sc.precision).eps)
    L = max(sc.domain.Lx, sc.domain.Ly)
    with np.errstate(all="ignore"):
        w = float(np.abs(core.spectral.transform(kernel, np.array([2.0 * math.pi / L])))[0])
    if not (all(math.isfinite(v) for v in kernel.params) and math.isfinite(w) and w > eps):
        raise InputError(
            f"{keys}: the {kernel.name} kernel is flat across the box: its "
            f"Fourier transform at the longest wave (2 pi/{L:g}) is {w:.3g}, "
            f"below {sc.precision} rounding ({eps:.2g}), so the sums would be "
            "the mean depth alone and the particles would feel no force; make "
            "it narrower"
        )


def _initial_keys(sc):
    """What made the initial fields: the expressions' keys, or the preset and its most
    suspect parameter (or a physical constant, or the box, that the preset uses)."""
    init = sc.initial
    if init.preset is None:
        return ", ".join(
            f"initial.{k}" for k in ("depth", "u", "v") if getattr(init, k) is not None
        )
    keys = culprits.name(sc, ("initial.params", "physics", "domain"), fallback="")
    return f"initial.preset {init.preset}" + (f" with {keys}" if keys else "")


#: the conserved energy, and each particle's share of it, must lie this far inside
#: float64's range: the run divides by the initial energy, and a share that underflows
#: makes it 0
ENERGY_RANGE = (1e-290, 1e290)


def _check_energy(sc, n, depth_min, depth_max, speed):
    """Refuse initial fields whose energy ``sum m (c0 h + |U|^2) / 2`` over- or underflows
    float64 (a depth of 1e-200: every particle's share rounds to 0)."""
    area = sc.domain.Lx * sc.domain.Ly
    c0 = sc.physics.c0
    lo, hi = ENERGY_RANGE
    with np.errstate(all="ignore"):
        big = (
            np.float64(0.5)
            * area
            * depth_max
            * (c0 * np.float64(depth_max) + np.float64(speed) ** 2)
        )
        small = np.float64(0.5) * area / n * depth_min * (c0 * np.float64(depth_min))
    if not (np.isfinite(big) and big < hi and small > lo):
        what = "overflows" if not (np.isfinite(big) and big < hi) else "underflows"
        raise InputError(
            f"{_initial_keys(sc)}: the initial state's energy {what} float64 "
            f"(c0={c0:g}, depth from {depth_min:.3g} to {depth_max:.3g}, speed "
            f"up to {speed:.3g}, a box of area {area:.3g} shared by {n:,} "
            "particles); bring the depth, c0 or the box to a physical range"
        )


def _sample_fields(sc, depth, velocity):
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    n = FIELD_SAMPLES
    X, Y = np.meshgrid((np.arange(n) + 0.5) * Lx / n, (np.arange(n) + 0.5) * Ly / n)
    with np.errstate(all="ignore"):
        h = np.asarray(depth(X, Y), dtype=float) * np.ones_like(X)
        u, v = velocity(X, Y)
        speed = np.hypot(u * np.ones_like(X), v * np.ones_like(X))
    if not np.all(np.isfinite(h)):
        raise InputError(
            f"{_initial_keys(sc)}: the initial depth is not finite everywhere in the box"
        )
    if not np.all(np.isfinite(speed)):
        raise InputError(
            f"{_initial_keys(sc)}: the initial velocity is not finite everywhere in the box"
        )
    if not np.min(h) > 0:
        k = np.unravel_index(int(np.argmin(h)), h.shape)
        raise InputError(
            f"{_initial_keys(sc)}: initial depth must be positive; it is "
            f"{h[k]:.3g} at (x, y) = ({X[k]:.4g}, {Y[k]:.4g})"
        )
    return (
        float(np.min(h)),
        float(np.max(h)),
        float(np.max(speed)),
        float(np.ptp(h) / np.mean(h)),
    ), (h, u * np.ones_like(X), v * np.ones_like(X))


#: the kernel resolves a feature of length L when its transform is within this of 1 at
#: k = 1/L, the middle of the feature's spectrum (a smaller feature is smoothed by more
#: than that; the second-order Gaussian 1.5 spacings wide resolves 3.3 spacings, the
#: default kernel 1.5)
RESOLVED_BIAS = 0.05
#: a periodicity jump of an initial expression, relative to the field's variation (value)
#: or to it over the box side (first derivative), above which the plan warns
PERIODICITY_JUMP = 1e-3
#: the acceleration of gravity in m s-2, and how close to it c0 must be to look like it
GRAVITY, GRAVITY_MATCH = 9.80665, 0.01


def _derivative(a, L, axis):
    """The periodic spectral derivative of ``a`` (sampled on cell centres) along ``axis``."""
    k = 2.0 * math.pi * np.fft.fftfreq(a.shape[axis], L / a.shape[axis])
    shape = [1, 1]
    shape[axis] = -1
    return np.real(np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(a, axis=axis), axis=axis))


def _feature(sc, fields):
    """``(length, field)``: the shortest of the initial fields' feature lengths, half a
    field's range over its steepest gradient (a Gaussian of radius R gives 1.17 R, a
    tanh layer of thickness d gives d); ``(None, None)`` for a uniform state."""
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    h, u, v = fields
    best = (None, None)
    speed = max(float(np.max(np.hypot(u, v))), 0.0)
    for name, a, floor in (
        ("depth", h, 1e-9 * float(np.mean(h))),
        ("u", u, 1e-9 * speed),
        ("v", v, 1e-9 * speed),
    ):
        half = 0.5 * float(np.ptp(a))
        if not half > floor:
            continue
        grad = float(np.max(np.hypot(_derivative(a, Lx, 1), _derivative(a, Ly, 0))))
        if grad > 0 and (best[0] is None or half / grad < best[0]):
            best = (half / grad, name)
    return best


def _resolved_length(kernel):
    """The shortest feature length ``1/k`` at which ``1 - What(k)`` is still within
    :data:`RESOLVED_BIAS` (by bisection in ``k``, from the kernel's own transform)."""
    lo, hi = 0.0, 64.0 / kernel.support
    if kernel.name == "periodic_imq":  # not 1 at any k: no resolved scale
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        w = float(core.spectral.transform(kernel, np.array([mid]))[0])
        lo, hi = (mid, hi) if abs(1.0 - w) <= RESOLVED_BIAS else (lo, mid)
    return 1.0 / lo if lo > 0 else None


def _scales(sc, fields, kernel, spacing, speed, check_feature=True):
    """The flow's physical scales, each ``[value, unit]``, and the warnings they earn: a
    feature the kernel does not resolve, and a c0 that looks like g in m s-2 in other
    units."""
    L, T = sc.domain.length_unit, sc.domain.time_unit
    c0, f0 = sc.physics.c0, sc.physics.f0
    h = fields[0]
    H = float(np.mean(h))
    c = math.sqrt(c0 * H)
    feature, which = _feature(sc, fields)
    resolved = _resolved_length(kernel)
    Ld = c / abs(f0) if f0 else None
    out = {
        "wave_speed": [c, f"{L} {T}-1"],
        "deformation_radius": [Ld, L],
        "inertial_period": [2.0 * math.pi / abs(f0) if f0 else None, T],
        "feature_length": [feature, L + (f" ({which})" if which else "")],
        "feature_spacings": [feature / spacing if feature else None, ""],
        "kernel_resolves": [resolved, L],
        "rossby": [speed / (abs(f0) * feature) if f0 and feature and speed > 0 else None, ""],
        "burger": [(Ld / feature) ** 2 if Ld and feature else None, ""],
    }
    warnings = []
    if check_feature and feature and resolved and feature < resolved:
        warnings.append(
            f"the initial {which} has a feature {feature:.3g} {L} long ({feature / spacing:.2g} "
            f"mean spacings: half its range over its steepest gradient), shorter than the "
            f"{resolved:.3g} {L} ({resolved / spacing:.2g} spacings) at which "
            f"{_kernel_keys(sc, kernel.support / spacing)} still holds a feature to "
            f"{100 * RESOLVED_BIAS:g}%: the SPH fields will smooth it; use more particles "
            "or a narrower kernel"
        )
    if (L, T) != ("m", "s") and abs(c0 / GRAVITY - 1.0) < GRAVITY_MATCH:
        try:
            g = cf_units.Unit("m s-2").convert(GRAVITY, cf_units.Unit(f"{L} {T}-2"))
        except Exception:  # noqa: BLE001 (a unit cf_units cannot relate: no comparison)
            g = None
        if g is not None and abs(g / GRAVITY - 1.0) > GRAVITY_MATCH:
            warnings.append(
                f"physics.c0={c0:g} looks like g in m s-2, but the scenario's lengths are in "
                f"{L} and its times in {T} (domain.length_unit, domain.time_unit), where g is "
                f"{g:.4g} {L} {T}-2: the waves would run at {c:.3g} {L} {T}-1, "
                f"{math.sqrt(c0 / g):.3g} times too fast; give c0 in the scenario's units"
            )
    return out, warnings


def _periodicity(sc, depth, velocity):
    """Warnings for initial expressions that do not join across the box's edges: the
    largest jump of the value, or of the first derivative, between opposite edges."""
    if sc.initial.preset is not None:  # the presets are periodic by construction
        return []
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    n = FIELD_SAMPLES
    t = (np.arange(n) + 0.5) / n
    eps = 1e-6
    out = []
    for key, f in (
        ("initial.depth", depth),
        ("initial.u", lambda x, y: velocity(x, y)[0]),
        ("initial.v", lambda x, y: velocity(x, y)[1]),
    ):
        if getattr(sc.initial, key.split(".")[1]) is None:
            continue

        def at(x, y, f=f):
            with np.errstate(all="ignore"):
                return np.asarray(f(x, y), dtype=float) * np.ones_like(x)

        X, Y = np.meshgrid(t * Lx, t * Ly)
        span = float(np.ptp(at(X, Y)))
        if not span > 0:
            continue
        for edge, side in (("x", Lx), ("y", Ly)):

            def line(s, edge=edge, side=side, at=at):  # the field along edge = s * side
                across = s * side + 0.0 * t
                return at(across, t * Ly) if edge == "x" else at(t * Lx, across)

            f0_, f1_ = line(0.0), line(1.0)
            jump = float(np.max(np.abs(f1_ - f0_)))
            slope = float(np.max(np.abs((line(eps) - f0_) - (f1_ - line(1.0 - eps))))) / (
                eps * side
            )
            if jump > PERIODICITY_JUMP * span or slope * side > 10 * PERIODICITY_JUMP * span:
                out.append(
                    f"{key}: the expression does not join across the box's {edge} edges: it "
                    f"jumps by {jump:.3g} (its range is {span:.3g}) and its slope by "
                    f"{slope:.3g} between {edge} = 0 and {edge} = "
                    f"{Lx if edge == 'x' else Ly:g}; the box is periodic, so the particles "
                    "meet a step there: write it periodic (sin, cos, mod, or a sum over "
                    "images)"
                )
                break
    return out


def _time_error(sc, kernel, spec, dt, steps, spacing):
    """The composition's expected error of the depth anomaly at the end, by linear wave
    theory: the inertia-gravity waves of the flow (the initial state's own, and those its
    nonlinear tendency excites: the tendency's part off the steady vortical mode, over the
    wave's frequency), mis-stepped at each wave number by
    :func:`core.step_error`, ``steps`` times; a relative L2 norm of the anomaly.
    None where the depth is uniform. ``spec``: the initial :class:`.predict.Spectrum`;
    ``spacing``: the particles' mean spacing."""
    norm = spec.norm_h**2
    if not norm > 0.0:
        return None
    omega = spec.omega()
    with np.errstate(divide="ignore", invalid="ignore"):
        excited = np.where(omega > 0, spec.split(spec.tendency(spec.h))[1] / omega, 0.0)
    amp = spec.wave + excited
    amp[0, 0] = 0.0
    # the step's error depends on |k| alone: shells of |k| (merged beyond 2 pi / spacing,
    # which the particles miss)
    centre, total = predict.shells(spec.k, amp**2, 2.0 * math.pi / spacing, floor=1e-30 * norm)
    if not centre.size:
        return 0.0
    err = core.step_error(kernel, centre, sc.physics.c0, spec.H, sc.physics.f0, dt, sc.time.scheme)
    growth = np.minimum(steps * err, 2.0)
    return float(math.sqrt(np.sum(total * growth**2) / norm))


def _instability_message(sc, dt, est, modes):
    # no composition is stable past omega_max dt = 4: the search need not go further
    limit = modes.largest_stable_dt(
        sc.physics.f0, sc.time.scheme, dt_max=min(dt, 4.0 / modes.omega_max)
    )
    where = ""
    if sc.physics.f0 and est.omega_max_dt < 2.0:
        n_pi = round(est.f0_dt / math.pi)
        where = (
            f" (f0*dt = {est.f0_dt:.4g}: inside the rotation resonance band just "
            f"below f0*dt = {n_pi}*pi)"
            if n_pi >= 1 and abs(est.f0_dt - n_pi * math.pi) < 0.5
            else f" (f0*dt = {est.f0_dt:.4g}: rotation lowers the stable range there)"
        )
    source = "time.dt" if sc.time.dt is not None else f"from time.cfl={sc.time.cfl:g}"
    return (
        f"time step dt={dt:.6g} ({source}) is unstable for scheme {sc.time.scheme!r}: "
        f"omega_max*dt "
        f"= {est.omega_max_dt:.4g}, growth {est.growth:.6g} per step{where}; the largest "
        f"stable dt for this scene is {limit:.6g}"
        + (" (set time.dt or lower time.cfl)" if sc.time.dt is None else "")
    )


def _loops(sc):
    """The loops' ``(kind, name)`` and the lengths of their curves at t = 0."""
    specs, lengths = [], []
    if sc.loops and not core.get_scheme(sc.time.scheme).splitting:
        raise InputError(
            f"loops: circulation loops move under the split flows, so they need a "
            f"splitting scheme; time.scheme {sc.time.scheme!r} has none"
        )
    for i, lp in enumerate(sc.loops):
        where = f"loops[{i}]" + (f" ({lp.name})" if lp.name else "")
        if lp.kind == core.TRACER and sc.momentum != core.MOMENTUM_MASS:
            raise InputError(
                f"{where}: a tracer loop needs momentum '3.6', not '{sc.momentum}': tracers "
                "move in the field U whose acceleration is -c0 grad h, which is the "
                "particles' acceleration only under (3.6); under (3.7) the loop would not "
                "follow the fluid. Use kind 'particles' to see (3.7)'s circulation"
            )
        lengths.append(_check_loop_extent(lp, where, sc.domain.Lx, sc.domain.Ly))
        specs.append((lp.kind, lp.name))
    return tuple(specs), lengths


#: a loop may span at most this many box sides, and its centre lie this far out (loops
#: live on unwrapped coordinates, but beyond these they are numbers, not curves)
LOOP_EXTENT_LIMIT = 10.0
LOOP_CENTER_LIMIT = 1e3


def _check_loop_extent(lp, where, Lx, Ly):
    """Refuse a loop too large or too far out to be a curve; returns its length."""
    box = max(Lx, Ly)
    if lp.center is not None and not max(abs(c) for c in lp.center) <= LOOP_CENTER_LIMIT * box:
        raise InputError(
            f"{where}: center {lp.center} lies more than "
            f"{LOOP_CENTER_LIMIT:g} box sides away; the box is periodic, so put "
            "it inside"
        )
    x, y = loopbuild.curve(lp, Lx, Ly, 1024)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float(np.hypot(np.ptp(x), np.ptp(y)))
        length = float(np.sum(np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)))
    if not extent <= LOOP_EXTENT_LIMIT * box:
        size = f"{extent:.3g}" if math.isfinite(extent) else "beyond floating point"
        key = {"circle": "radius", "ellipse": "semi_axes", "rectangle": "size", "points": "points"}[
            lp.shape
        ]
        value = getattr(lp, key)
        if value is not None:
            where += f": {where.split(' ')[0]}.{key}={culprits.show(value)}"
        raise InputError(
            f"{where}: the curve spans {size}, more than "
            f"{LOOP_EXTENT_LIMIT:g} box sides ({LOOP_EXTENT_LIMIT * box:g}); "
            "a loop is a curve in the fluid: make it smaller"
        )
    return length


def _physical_memory():
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _gib(b):
    return f"{b / 2**30:.3g} GiB"


def _check_memory(parts):
    """Refuse when the parts' bytes (``{key: (bytes, what)}``) exceed physical memory,
    naming the key of the largest."""
    memory = _physical_memory()
    total = sum(b for b, _ in parts.values())
    if memory is None or total <= memory:
        return total
    key, (b, what) = max(parts.items(), key=lambda kv: kv[1][0])
    raise InputError(
        f"{key}: {what} need about {_gib(b)} of memory"
        + (f" (the run about {_gib(total)} in all)" if total > 1.05 * b else "")
        + f", more than this machine's {_gib(memory)}; make it smaller"
    )


def _loop_points(lp, length, spacing, n):
    """The most points a loop can hold: a tracer loop's max_points; a particle loop's
    particles along its curve of ``length`` (never more than all of them)."""
    if lp.kind == core.TRACER:
        return lp.max_points
    return int(min(n, 4 * length / spacing + 64))


def _sizes(sc, n, grid_shape, spacing, steps, out_every, loop_lengths):
    """``(memory, output)`` bytes of the whole run; refuses sizes beyond memory, naming the
    key. Output: every frame of every file, and the checkpoints kept."""
    out = sc.output
    size = 4 if out.dtype == "float32" else 8
    grid_points = grid_shape[0] * grid_shape[1] if out.grid else 0
    loop_points = [
        _loop_points(lp, length, spacing, n) for lp, length in zip(sc.loops, loop_lengths)
    ]
    parts = {
        ("particles.count" if sc.particles.count is not None else "particles.spacing"): (
            n * BYTES_PER_PARTICLE,
            f"{n:,} particles",
        ),
        "output.grid_size": (
            grid_points * BYTES_PER_GRID_POINT,
            f"{grid_shape[0]} x {grid_shape[1]} grid points",
        ),
    }
    for i, pts in enumerate(loop_points):
        key = f"loops[{i}].max_points" if sc.loops[i].kind == core.TRACER else f"loops[{i}]"
        parts[key] = (pts * BYTES_PER_LOOP_POINT, f"{pts:,} loop points")
    memory = _check_memory(parts)
    frames = steps // out_every + 2  # the first, every cadence, a last one
    diag_frames = steps // sc.diagnostics.every_steps + 2
    per_frame = 0
    if out.trajectories:
        per_frame += n * len(set(out.particle_fields) | {"x", "y"}) * size
    per_frame += grid_points * len(out.grid_fields) * size
    per_frame += sum(loop_points) * 2 * size
    constant = n * 20 + diag_frames * (40 + 6 * len(loop_points)) * 8
    checkpoints = sc.checkpoint.keep * (n * 8 * 8 + sum(loop_points) * 8 * 8)
    return int(memory), int(frames * per_frame + constant + checkpoints)


_NUMERIC_FAILURES = (ArithmeticError, FloatingPointError, MemoryError, ValueError)


def _failure(exc):
    """What a failed computation's exception says, for a message."""
    text = str(exc) or type(exc).__name__
    return {
        "(34, 'Numerical result out of range')": "a result beyond floating point",
        "math range error": "a result beyond floating point",
    }.get(text, text)


@contextlib.contextmanager
def _numbers(sc, what, prefixes=(), values=None):
    """Turn an overflow, an underflow to a zero divisor, an array too large to allocate or
    a non-finite matrix while ``what`` is computed into an :class:`InputError` that names
    the key (under ``prefixes``) that most likely produced it (:mod:`.scenario.culprits`);
    an :class:`InputError` raised inside passes unchanged."""
    try:
        yield
    except _NUMERIC_FAILURES as exc:
        keys = culprits.name(sc, prefixes, values)
        them = "them" if ", " in keys else "it"
        if isinstance(exc, MemoryError):
            problem = f"{what} needs more memory than there is"
        elif isinstance(exc, (ArithmeticError, FloatingPointError)):
            problem = f"the scenario's numbers overflow while {what} ({_failure(exc)})"
        else:  # a ValueError: inf/NaN in a matrix, an array too large, a math domain
            problem = f"the scenario's numbers fail while {what} ({_failure(exc)})"
        raise InputError(f"{keys}: {problem}; bring {them} to a physical range") from None


def make_plan(scenario, params, force=False):
    """The :class:`RunPlan` of a validated scenario; raises :class:`InputError`.

    ``force``: plan a step the stability estimate says is unstable (a warning instead of
    the refusal), to see it fail (``sphswe run --force``)."""
    # each stage names its own keys; this is the net under them all
    with _numbers(scenario, "the run is planned"):
        return _make_plan(scenario, params, force)


#: a spectral run's initial depth variation must exceed its tolerance this many times
SPECTRAL_SIGNAL_MARGIN = 100.0

#: the smallest conditioning of the lattice's kernel matrix at which ``masses: auto``
#: interpolates: below it round-off in the target depth (1e-16) reaches the masses
#: amplified past 1e-8, and a kernel this ill-conditioned is of high order and wide, so that
#: lattice masses' smoothing bias is already O((k l)^order) (docs/model.md §6)
MASS_CONDITIONING_MIN = 1e-8


def _lattice(sc):
    """``(nx, ny, n, spacing)`` of the lattice fitted to the box, refusing a box and count
    (or spacing) that make no lattice, or one too large for the memory."""
    p = sc.particles
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    key = "particles.count" if p.count is not None else "particles.spacing"
    if p.count is None and p.spacing is None:
        raise InputError(
            "particles.count: null (and particles.spacing: null) leaves the count to "
            "accuracy.target_error, whose search sphswe run and sphswe validate make; give a "
            "count here"
        )
    with _numbers(sc, "the lattice is fitted to the box", ("domain", key)):
        nx, ny = initial.lattice_shape(p.lattice, Lx, Ly, p.count, p.spacing)
        n = nx * ny
        spacing = core.mean_spacing(n, Lx, Ly)
        if not (math.isfinite(spacing) and spacing > 0):
            raise ZeroDivisionError(f"mean spacing {spacing!r}")
    what = f"{n:,} particles" if n < 1e15 else f"{n:.3g} particles"
    if p.count is not None and n > 2 * p.count:
        # the lattice needs two rows and two columns: a thin box takes more than asked
        what += (
            f" (not the {p.count:,} of particles.count: a lattice of at least 2 x 2 "
            f"fitted to the {Lx:g} x {Ly:g} box of domain.Lx and domain.Ly, whose sides "
            "are too unequal)"
        )
        key = "domain.Lx" if Lx > Ly else "domain.Ly"
    elif p.count is None:
        what += f" (particles.spacing={p.spacing:g} in the {Lx:g} x {Ly:g} box)"
    _check_memory({key: (n * BYTES_PER_PARTICLE, what)})
    return nx, ny, n, spacing


#: the periodic IMQ's default step is ``OMEGA_CFL * cfl / omega_max`` (omega_max dt = 1 at
#: the default cfl 0.25), its support being nominal: its fastest wave is set by ``c R``
OMEGA_CFL = 4.0


def _time_step(sc, support, depth_max, speed, omega_max):
    """``(dt, dt_from)``: time.dt, or the CFL rule's; refused unless positive and finite."""
    if sc.time.dt is not None:
        return float(sc.time.dt), "time.dt"
    with _numbers(
        sc,
        "the time step is derived from time.cfl",
        ("time.cfl", "kernel.support", "physics.c0", "initial"),
    ):
        if sc.kernel.type == "periodic_imq":  # by its fastest wave, and the flow's speed
            dt = sc.time.cfl * min(
                OMEGA_CFL / omega_max, support / speed if speed > 0 else math.inf
            )
        else:
            dt = sc.time.cfl * support / (math.sqrt(sc.physics.c0 * depth_max) + speed)
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(
            f"time.cfl={sc.time.cfl:g}: gives the time step dt={dt!r} (cfl * "
            f"support {support:.4g} / (sqrt(c0 max h) + max|U|) = {sc.time.cfl:g} "
            f"* {support:.4g} / {math.sqrt(sc.physics.c0 * depth_max) + speed:.4g}"
            "), not a positive finite number; bring time.cfl to a physical range "
            "(or set time.dt)"
        )
    return dt, "time.cfl"


#: supports (in spacings) tried for a setting whose lattice is stable
CANDIDATE_SUPPORTS = (2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0)


def _stable_setting(sc, spacing, depth_max, vectors, duration):
    """A kernel setting near the scene's whose lattice modes were checked not to grow over
    the run (the same kernel at another support, else the default kernel), as advice."""
    k = sc.kernel
    here = k.support if k.support is not None else core.DEFAULT_SUPPORT[k.type]
    tries = [
        (k.type, s) for s in sorted(CANDIDATE_SUPPORTS, key=lambda s: abs(s - here)) if s != here
    ]
    default = Kernel()
    tries.append((default.type, None))
    for kind, support in tries:
        if kind == default.type and support is None:
            trial = default.model_copy(update={"evaluation": k.evaluation})
        else:
            trial = k.model_copy(update={"support": support})
        s = sc.model_copy(update={"kernel": trial})
        spacings = support if support is not None else core.DEFAULT_SUPPORT[kind]
        try:
            kernel, _ = _kernel(s, spacing, spacings * spacing)
            modes = core.LatticeModes(kernel, *vectors, sc.physics.c0, depth_max)
            rate = float(modes.growth_rate(sc.physics.f0))
        except (InputError, ValueError, ArithmeticError, np.linalg.LinAlgError):
            continue
        if rate * duration <= LATTICE_EFOLDINGS_WARNING:
            what = (
                f"kernel.support={spacings:g}"
                if kind == k.type
                else f"the default kernel ({kind} at {spacings:g} spacings)"
            )
            return (
                f"{what} is stable on this lattice (checked: its fastest lattice mode "
                f"grows {rate * duration:.2g} e-foldings over the run)"
            )
    return "no support of this kernel tried was stable; choose another kernel"


def _fitted_step(sc, dt, dt_from):
    """``(dt, note)``: under ``time.cfl``, the largest step at or below the CFL one that
    divides ``output.every_time`` into whole steps, and what was done; a ``time.dt`` the
    user chose is kept as it is."""
    every = sc.output.every_time
    if dt_from != "time.cfl" or every is None:
        return dt, ""
    k = math.ceil(every / dt * (1.0 - WHOLE_STEP_TOL))
    if not 0 < k < MAX_STEPS:
        return dt, ""  # (whole_steps names the cadence)
    fitted = every / k
    if fitted == dt:
        return dt, ""
    return fitted, (
        f"the CFL step {dt:.6g} shortened by {100 * (1 - fitted / dt):.3g} % to "
        f"{fitted:.6g}, so that output.every_time={every:g} is {k} steps"
    )


def _steps(sc, dt, dt_from):
    if sc.time.steps is not None:
        return sc.time.steps
    n = sc.time.t_end / dt - WHOLE_STEP_TOL
    if not (math.isfinite(n) and n < MAX_STEPS):
        value = sc.time.dt if dt_from == "time.dt" else sc.time.cfl
        raise InputError(
            f"time.t_end={sc.time.t_end:g}: is {n:.3g} steps of dt={dt:.6g} "
            f"(from {dt_from}={value:g}), more than the {MAX_STEPS:,} a run may "
            "have; shorten time.t_end or lengthen the step"
        )
    return int(math.ceil(n))


def _remesh(sc, dt, steps, conditioning, loops):
    """``(steps between remeshes, masses)``, or ``(None, None)`` for a run without them;
    refuses what a remesh would make meaningless."""
    r = sc.remesh
    if not r.on:
        return None, None
    if r.every_steps is not None:
        every, key = int(r.every_steps), f"remesh.every_steps={r.every_steps}"
    else:
        key = f"remesh.every_time={r.every_time:g}"
        n = r.every_time / dt
        if not n < MAX_STEPS:
            raise InputError(
                f"{key}: is {n:.3g} steps of dt={dt:.6g}, more than the "
                f"{MAX_STEPS:,} a run may have; shorten it"
            )
        every = max(1, int(round(n)))  # a cadence, not a record time: the nearest step
    if sc.output.trajectories:
        raise InputError(
            f"{key}: a remesh replaces the particles by new ones on the "
            "lattice, so trajectories.nc would join unrelated particles under "
            "one identity; set output.trajectories: false (the grid and the "
            "tracer loops follow the flow across remeshes)"
        )
    chains = [i for i, (kind, _) in enumerate(loops) if kind == core.PARTICLES]
    if chains:
        raise InputError(
            f"{key}: loops[{chains[0]}] is a chain of particles "
            f"(kind '{core.PARTICLES}'), which a remesh replaces; use kind "
            f"'{core.TRACER}', whose points the SPH velocity carries"
        )
    if every >= steps:
        raise InputError(
            f"{key}: is {every} steps, not fewer than the run's {steps}: the "
            "run would never remesh; shorten it or set remesh.every_* to null"
        )
    masses = r.masses
    if masses == "auto":
        masses = "interpolate" if conditioning >= MASS_CONDITIONING_MIN else "corrected"
    return every, masses


def _predicted(sc, spectrum, kernel, masses, spacing, dt, steps, vectors, spectral, remesh):
    """The plan's ``accuracy.predicted_error`` (:func:`.predict.predict`); None where the
    scene's numbers overflow the estimate (a prediction never refuses a run)."""
    try:
        with np.errstate(all="ignore"):
            out = predict.predict(
                spectrum,
                kernel,
                masses=masses,
                spacing=spacing,
                dt=dt,
                steps=steps,
                scheme=sc.time.scheme,
                truncation=float(kernel.truncation),
                vectors=vectors,
                precision=sc.precision,
                sums_tolerance=None if spectral is None else spectral.eps,
                remesh=remesh,
            )
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        return None
    if out is None:
        return None
    numbers = [out["depth"]["total"], *out["depth"]["terms"].values(), out["mixing"], out["strain"]]
    if out["velocity"]:
        numbers += [out["velocity"]["total"], *out["velocity"]["terms"].values()]
    return out if all(math.isfinite(x) for x in numbers) else None


def _left_out(sc, masses, loops):
    """What the scene does not ask for, which the run does not compute."""
    out = []
    if sc.physics.f0 == 0:
        out.append("rotation: physics.f0 is 0, so the drift is the plain one")
    if not loops:
        out.append("circulation loops: none asked for (no loop gathers, no loops.nc)")
    if masses == "equal":
        out.append("the number density: with equal masses it is the depth over the mass")
        if sc.momentum == core.MOMENTUM_DEPTH:
            out.append("(3.7)'s own sum: with equal masses it is (3.6), which the run sums")
    if not sc.output.trajectories:
        out.append("trajectories.nc: output.trajectories is false")
    if not sc.output.grid:
        out.append("grid.nc and its gathers: output.grid is false")
    if not sc.diagnostics.enstrophy:
        out.append("the PV and enstrophy sums: diagnostics.enstrophy is false")
    if not sc.diagnostics.quality:
        out.append("the flow-quality measures: diagnostics.quality is false")
    if not sc.remesh.on:
        out.append("remeshing: remesh is off")
    out.append(
        "the SPH depth at the particles between records: summed only at the steps a file "
        "or a diagnostic records"
    )
    return tuple(out)


def _make_plan(scenario, params, force=False):
    sc = scenario
    p = sc.particles
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    nx, ny, n, spacing = _lattice(sc)
    support_spacings = (
        sc.kernel.support if sc.kernel.support is not None else core.DEFAULT_SUPPORT[sc.kernel.type]
    )
    support = support_spacings * spacing
    evaluation = sc.kernel.resolved_evaluation
    if evaluation == "direct" and not support < 0.5 * min(Lx, Ly):
        raise InputError(
            f"kernel.support={support_spacings:g} mean spacings is "
            f"{support:.4g} long, not below half the shorter box side "
            f"({0.5 * min(Lx, Ly):.4g}); use fewer spacings or more particles"
        )
    if evaluation == "spectral" and not support <= SPECTRAL_SUPPORT_LIMIT * max(Lx, Ly):
        raise InputError(
            f"kernel.support={support_spacings:g} mean spacings is "
            f"{support:.4g} long, more than {SPECTRAL_SUPPORT_LIMIT:g} times the "
            f"box's longer side ({max(Lx, Ly):.4g}): the kernel would smooth over "
            "the whole box; use fewer spacings"
        )
    neighbours = math.pi * support_spacings**2 - 1.0
    if neighbours < sc.kernel.min_neighbours:
        raise InputError(
            f"kernel.support={support_spacings:g} mean spacings holds about "
            f"{neighbours:.1f} neighbours, fewer than kernel.min_neighbours="
            f"{sc.kernel.min_neighbours:g}; the SPH sums would be meaningless"
        )
    kernel, kernel_params = _kernel(sc, spacing, support)
    tolerance = sc.kernel.resolved_tolerance
    summing = dict(evaluation=evaluation, tolerance=tolerance)
    spectral = None
    if evaluation == "spectral":
        with _numbers(sc, "the kernel's Fourier modes are chosen", ("kernel",)):
            try:
                spectral = core.spectral.Modes(kernel, Lx, Ly, tolerance, n)
            except ValueError as exc:
                raise InputError(
                    f"kernel.tolerance={tolerance:g} with "
                    f"{_kernel_keys(sc, support_spacings)}: {exc}"
                ) from None
    # (after the spectral modes, which refuse a kernel too narrow to sum)
    with _numbers(sc, "the mass solve's conditioning on the lattice is measured", ("kernel",)):
        conditioning = initial.lattice_conditioning(kernel, p.lattice, spacing, **summing)
    masses = p.masses
    if masses == "auto":
        # (the periodic IMQ's transform is far from 1 at resolved scales: only interpolated
        # masses give its depth the initial one, jittered or not)
        masses = (
            "equal"
            if p.placement == "equal_mass"
            else "lattice"
            if conditioning < MASS_CONDITIONING_MIN
            or (p.jitter and sc.kernel.type != "periodic_imq")
            else "interpolate"
        )
    if masses == "alternating" and ny % 2:
        raise InputError(
            f"particles.masses 'alternating' needs an even number of lattice "
            f"rows, and this {p.lattice} lattice has {ny}; change "
            "particles.count or particles.spacing"
        )
    with _numbers(sc, "the initial fields are sampled", ("initial", "physics", "domain")):
        depth_of, velocity_of = initial.initial_fields(sc, params)
        (depth_min, depth_max, speed, variation), fields = _sample_fields(sc, depth_of, velocity_of)
    _check_energy(sc, n, depth_min, depth_max, speed)
    loops, loop_lengths = _loops(sc)

    a1, a2 = core.lattice_vectors(p.lattice, Lx, Ly, nx, ny)
    with _numbers(sc, "the lattice's waves are found", ("physics.c0", "initial", "kernel")):
        modes = core.LatticeModes(kernel, a1, a2, sc.physics.c0, depth_max)
    dt, dt_from = _time_step(sc, support, depth_max, speed, float(modes.omega_max))
    dt, dt_fitted = _fitted_step(sc, dt, dt_from)
    steps = _steps(sc, dt, dt_from)
    out_every = (
        sc.output.every_steps
        if sc.output.every_steps is not None
        else whole_steps(sc.output.every_time, dt, "output.every_time")
    )

    remesh_every, remesh_masses = _remesh(sc, dt, steps, conditioning, loops)

    # inf/NaN in the step matrices (LinAlgError, a ValueError), a math domain error: named
    with _numbers(
        sc,
        f"the stability of the step dt={dt:.6g} is estimated",
        (dt_from, "physics.c0", "physics.f0", "initial", "kernel"),
    ):
        scale = (sc.physics.c0 * depth_max * dt**2 / spacing**2, sc.physics.f0 * dt)
        if not all(math.isfinite(v) for v in scale):  # the step matrices would hold inf/NaN
            raise OverflowError(f"c0 H dt^2 / spacing^2 = {scale[0]:g}, f0 dt = {scale[1]:g}")
        est = modes.estimate(dt, sc.physics.f0, sc.time.scheme)
        forced = []
        if not est.stable:
            if not force:
                raise InputError(_instability_message(sc, dt, est, modes))
            forced.append("--force: " + _instability_message(sc, dt, est, modes))
        lattice_rate = float(modes.growth_rate(sc.physics.f0))
    with _numbers(
        sc, "the composition's time error is estimated", (dt_from, "time.scheme", "initial")
    ):
        with np.errstate(all="ignore"):
            spectrum = predict.Spectrum(fields, Lx, Ly, sc.physics.c0, sc.physics.f0)
        time_error = _time_error(sc, kernel, spectrum, dt, int(steps), spacing)
    with _numbers(sc, "the flow's scales are measured", ("initial", "physics", "domain")):
        # (an expression that jumps at the edges has no feature length but the jump's)
        periodicity = _periodicity(sc, depth_of, velocity_of)
        scales, scale_warnings = _scales(
            sc, fields, kernel, spacing, speed, check_feature=not periodicity
        )
        scale_warnings += periodicity

    with _numbers(
        sc,
        "the run's memory and output are estimated",
        ("output", "loops", "time", "particles", "diagnostics", "checkpoint"),
    ):
        if sc.output.grid_size is not None:
            gnx, gny = sc.output.grid_size
        else:
            # one point per two particles: the grid spacing is 1.4 mean spacings, finer than
            # the kernel (2.5 spacings by default), which is all the SPH fields resolve
            gnx = max(2, int(round(math.sqrt(0.5 * n * Lx / Ly))))
            gny = max(2, int(round(0.5 * n / gnx)))
        memory_bytes, output_bytes = _sizes(
            sc, n, (gnx, gny), spacing, int(steps), int(out_every), loop_lengths
        )

    with _numbers(sc, "the kernel's ripple on the lattice is measured", ("kernel",)):
        ripple = initial.lattice_ripple(kernel, p.lattice, spacing, **summing)
        depth_ripple, depth_bias = initial.lattice_depth_ripple(
            kernel, p.lattice, spacing, **summing
        )
    efoldings = lattice_rate * int(steps) * dt
    predicted = _predicted(
        sc,
        spectrum,
        kernel,
        masses,
        spacing,
        dt,
        int(steps),
        (a1, a2),
        spectral,
        None if remesh_every is None else (remesh_every, remesh_masses),
    )
    warnings = forced + scale_warnings
    if efoldings > LATTICE_EFOLDINGS_WARNING:
        warnings.append(
            f"the {p.lattice} lattice with {sc.kernel.type} at {support_spacings:g} spacings is "
            f"linearly unstable: its fastest lattice mode grows at {lattice_rate:.3g} per unit "
            f"time, {efoldings:.3g} e-foldings over the run, so the particles will pair or "
            f"cluster; {_stable_setting(sc, spacing, depth_max, (a1, a2), steps * dt)}"
        )
    if variation > 0 and depth_ripple > DEPTH_RIPPLE_WARNING * variation:
        warnings.append(
            f"kernel {sc.kernel.type} at {support_spacings:g} spacings ripples the depth by "
            f"{depth_ripple:.2g} of its mean between the particles of a {p.lattice} lattice, "
            f"{depth_ripple / variation:.2g} of the initial depth's variation "
            f"({variation:.2g}): moving particles will turn that ripple into noise on the "
            f"flow (the default, periodic_gaussian of order 8 at 3.5 spacings, ripples by "
            f"about 3e-9)"
        )
    if kernel.truncation > TRUNCATION_WARNING:
        warnings.append(
            f"kernel {sc.kernel.type} is cut where it is still {kernel.truncation:.2g} of its "
            f"peak: the cut-off changes the physics and leaves an error floor that more "
            f"particles do not remove"
            + (
                " (cut the gaussian at 4 widths or more: kernel.width = support/4)"
                if sc.kernel.type == "gaussian" and kernel.order == 2
                else f" (cut the gaussian of order {kernel.order} at 5 widths or more: kernel.width"
                " = support/5, or use periodic_gaussian, which has no cut)"
                if sc.kernel.type == "gaussian"
                else ""
            )
        )
    if any(kind == core.TRACER for kind, _ in loops) and ripple > RIPPLE_WARNING:
        warnings.append(
            f"tracer loops feel the kernel's lattice ripple: max |grad h| * spacing / H = "
            f"{ripple:.2g} between the particles of a {p.lattice} lattice with "
            f"{sc.kernel.type} at {support_spacings:g} spacings; the tracers will be "
            "shaken by it (kernel.type gaussian with kernel.support 4 gives about 1e-4)"
        )
    if tolerance is not None and 0 < variation < SPECTRAL_SIGNAL_MARGIN * tolerance:
        warnings.append(
            f"kernel.tolerance={tolerance:g}: the spectral sums are accurate to "
            f"{tolerance:g} of the mean depth, and the initial depth varies by only "
            f"{variation:.2g} of it: tighten kernel.tolerance to {variation / 1e4:.1g} or "
            "less (or use direct sums) to resolve the anomaly"
        )
    if masses == "interpolate" and conditioning < MASS_CONDITIONING_MIN:
        warnings.append(
            f"particles.masses 'interpolate' with {_kernel_keys(sc, support_spacings)}: "
            f"the kernel matrix's conditioning on the "
            f"{p.lattice} lattice is {conditioning:.2g}, below {MASS_CONDITIONING_MIN:g}: "
            "the masses carry round-off amplified by its inverse (masses 'auto' takes "
            "'lattice' here, whose smoothing bias is of the kernel's order)"
        )
    if sc.kernel.type == "periodic_imq" and masses != "interpolate" and variation > 0:
        longest = 2.0 * math.pi / max(Lx, Ly)
        shortest = 2.0 * math.pi / (4.0 * spacing)  # a wave of four spacings
        w_long, w_short = (
            float(core.spectral.transform(kernel, np.array([k]))[0]) for k in (longest, shortest)
        )
        warnings.append(
            f"particles.masses '{masses}' with kernel periodic_imq: this kernel's transform is "
            f"{w_long:.3g} at the box's longest wave and {w_short:.2g} at four spacings, not "
            "1, so the SPH depth is the initial depth's anomaly scaled by it, wave by wave: "
            "use masses 'interpolate' (the default for this kernel), whose SPH depth is the "
            "initial depth at every particle"
        )
    if (
        spectral is not None
        and not kernel.periodic
        and spectral.count > core.spectral.MODES_PER_PARTICLE_WARNING * n
    ):
        # (a periodic kernel has no direct sums to compare with)
        warnings.append(
            f"kernel {sc.kernel.type} is narrow for kernel.tolerance={tolerance:g}: "
            f"its transform needs {spectral.shape[0]} x {spectral.shape[1]} Fourier modes, "
            f"{spectral.count / n:.3g} per particle, so the spectral sums cost more than "
            "the direct ones would; widen the kernel or loosen the tolerance"
        )
    ck = sc.checkpoint
    return RunPlan(
        left_out=_left_out(sc, masses, loops),
        lattice=p.lattice,
        masses=masses,
        lattice_shape=(nx, ny),
        particles=n,
        spacing=spacing,
        kernel=sc.kernel.type,
        support_spacings=support_spacings,
        support=support,
        kernel_params=kernel_params,
        neighbours=neighbours,
        dt=dt,
        dt_from=dt_from,
        dt_fitted=dt_fitted,
        steps=int(steps),
        t_end=int(steps) * dt,
        output_every=int(out_every),
        diagnostics_every=sc.diagnostics.every_steps,
        checkpoint_every_steps=ck.every_steps,
        checkpoint_every_minutes=ck.every_minutes,
        checkpoint_keep=ck.keep,
        grid_shape=(int(gnx), int(gny)),
        depth_min0=depth_min,
        depth_max0=depth_max,
        speed_max0=speed,
        stability=Stability(
            omega_max=float(modes.omega_max),
            omega_max_dt=float(est.omega_max_dt),
            f0_dt=float(est.f0_dt),
            growth_per_step=float(est.growth),
            stable=bool(est.stable),
            lattice_growth_rate=lattice_rate,
            lattice_efoldings=efoldings,
        ),
        accuracy=Accuracy(
            lattice_ripple=ripple,
            depth_ripple=depth_ripple,
            depth_bias=depth_bias,
            depth_variation=variation,
            truncation=float(kernel.truncation),
            mass_conditioning=conditioning,
            time_error=time_error,
            predicted_error=predicted,
        ),
        loops=loops,
        warnings=tuple(warnings),
        memory_bytes=memory_bytes,
        output_bytes=output_bytes,
        evaluation=evaluation,
        tolerance=tolerance,
        modes=None if spectral is None else tuple(spectral.shape),
        nufft_tolerance=None if spectral is None else spectral.eps,
        remesh_every=remesh_every,
        remesh_masses=remesh_masses,
        scales=scales,
    )

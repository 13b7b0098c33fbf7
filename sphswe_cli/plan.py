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

import dataclasses
import json
import math
import os
from dataclasses import dataclass

import numpy as np

from . import core, initial, loopbuild
from .errors import InputError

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
#: not remove, cut at 3.5 widths (4.8e-6) or 4 (1.1e-7) it converges (README, "Choosing
#: speed or accuracy")
TRUNCATION_WARNING = 1e-5
#: warn when the kernel's depth ripple on the lattice exceeds this fraction of the initial
#: depth's relative variation: on the balanced vortex (a 1% anomaly) every setting with a
#: ripple above 1e-5 scored worse than doing nothing, every one below it better (README,
#: "Choosing speed or accuracy")
DEPTH_RIPPLE_WARNING = 1e-3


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
    relative to its peak (0 for compact kernels).
    """

    lattice_ripple: float
    depth_ripple: float
    depth_bias: float
    depth_variation: float
    truncation: float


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

    def to_dict(self):
        return dataclasses.asdict(self)

    def to_json(self):
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d):
        d = dict(d)
        d["stability"] = Stability(**d["stability"])
        d["accuracy"] = Accuracy(**d["accuracy"])
        for key in ("lattice_shape", "grid_shape", "warnings"):
            d[key] = tuple(d[key])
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
        return core.Model(Lx=scenario.domain.Lx, Ly=scenario.domain.Ly, kernel=kernel,
                          c0=scenario.physics.c0, f0=scenario.physics.f0,
                          momentum=scenario.momentum, evaluation=self.evaluation,
                          tolerance=self.tolerance)

    def lines(self):
        """The plan as ``key: value`` lines, for people."""
        out = []
        for key, value in self.to_dict().items():
            if isinstance(value, dict) and key != "kernel_params":
                out += [f"{key}.{k}: {_show(v)}" for k, v in value.items()]
            elif key == "warnings":
                out += [f"warning: {w}" for w in value]
            else:
                out.append(f"{key}: {_show(value)}")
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
        raise InputError(f"{key}={value!r} is not a whole number of steps of dt={dt!r} "
                         f"({n:.6g} steps); the step is never shortened to land on it")
    return k


def _kernel(sc, spacing, support):
    k = sc.kernel
    params = {}
    if k.width is not None:
        params["width"] = k.width * spacing
    if k.R is not None:
        params["R"] = k.R * spacing
    if "c" in core.KERNEL_PARAMETERS[k.type]:
        params["c"] = k.c
    try:
        return core.make_kernel(k.type, support, **params), params
    except ValueError as exc:
        raise InputError(f"kernel: {exc}") from None


def _sample_fields(sc, params):
    depth, velocity = initial.initial_fields(sc, params)
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    n = FIELD_SAMPLES
    X, Y = np.meshgrid((np.arange(n) + 0.5) * Lx / n, (np.arange(n) + 0.5) * Ly / n)
    with np.errstate(all="ignore"):
        h = np.asarray(depth(X, Y), dtype=float) * np.ones_like(X)
        u, v = velocity(X, Y)
        speed = np.hypot(u * np.ones_like(X), v * np.ones_like(X))
    if not np.all(np.isfinite(h)):
        raise InputError("initial depth is not finite everywhere in the box")
    if not np.all(np.isfinite(speed)):
        raise InputError("initial velocity is not finite everywhere in the box")
    if not np.min(h) > 0:
        k = np.unravel_index(int(np.argmin(h)), h.shape)
        raise InputError(f"initial depth must be positive; it is {h[k]:.3g} at (x, y) = "
                         f"({X[k]:.4g}, {Y[k]:.4g})")
    return (float(np.min(h)), float(np.max(h)), float(np.max(speed)),
            float(np.ptp(h) / np.mean(h)))


def _instability_message(sc, dt, est, modes):
    # no composition is stable past omega_max dt = 4: the search need not go further
    limit = modes.largest_stable_dt(sc.physics.f0, sc.time.scheme,
                                    dt_max=min(dt, 4.0 / modes.omega_max))
    where = ""
    if sc.physics.f0 and est.omega_max_dt < 2.0:
        n_pi = round(est.f0_dt / math.pi)
        where = (f" (f0*dt = {est.f0_dt:.4g}: inside the rotation resonance band just "
                 f"below f0*dt = {n_pi}*pi)" if n_pi >= 1 and
                 abs(est.f0_dt - n_pi * math.pi) < 0.5 else
                 f" (f0*dt = {est.f0_dt:.4g}: rotation lowers the stable range there)")
    return (f"time step dt={dt:.6g} is unstable for scheme {sc.time.scheme!r}: omega_max*dt "
            f"= {est.omega_max_dt:.4g}, growth {est.growth:.6g} per step{where}; the largest "
            f"stable dt for this scene is {limit:.6g}"
            + (" (set time.dt or lower time.cfl)" if sc.time.dt is None else ""))


def _loops(sc):
    """The loops' ``(kind, name)`` and the lengths of their curves at t = 0."""
    specs, lengths = [], []
    if sc.loops and not core.get_scheme(sc.time.scheme).splitting:
        raise InputError(f"loops: circulation loops move under the split flows, so they need a "
                         f"splitting scheme; time.scheme {sc.time.scheme!r} has none")
    for i, lp in enumerate(sc.loops):
        where = f"loops[{i}]" + (f" ({lp.name})" if lp.name else "")
        if lp.kind == core.LOOP_KINDS[0] and sc.momentum != core.MOMENTUM_FORMS[0]:
            raise InputError(
                f"{where}: a tracer loop needs momentum '3.6', not '{sc.momentum}': tracers "
                "move in the field U whose acceleration is -c0 grad h, which is the "
                "particles' acceleration only under (3.6); under (3.7) the loop would not "
                "follow the fluid. Use kind 'particles' to see (3.7)'s circulation")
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
    if lp.center is not None and not max(abs(c) for c in lp.center) <= \
            LOOP_CENTER_LIMIT * box:
        raise InputError(f"{where}: center {lp.center} lies more than "
                         f"{LOOP_CENTER_LIMIT:g} box sides away; the box is periodic, so put "
                         "it inside")
    x, y = loopbuild.curve(lp, Lx, Ly, 1024)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float(np.hypot(np.ptp(x), np.ptp(y)))
        length = float(np.sum(np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)))
    if not extent <= LOOP_EXTENT_LIMIT * box:
        size = f"{extent:.3g}" if math.isfinite(extent) else "beyond floating point"
        raise InputError(f"{where}: the curve spans {size}, more than "
                         f"{LOOP_EXTENT_LIMIT:g} box sides ({LOOP_EXTENT_LIMIT * box:g}); "
                         "a loop is a curve in the fluid: make it smaller")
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
    raise InputError(f"{key}: {what} need about {_gib(b)} of memory"
                     + (f" (the run about {_gib(total)} in all)" if total > 1.05 * b else "")
                     + f", more than this machine's {_gib(memory)}; make it smaller")


def _loop_points(lp, length, spacing, n):
    """The most points a loop can hold: a tracer loop's max_points; a particle loop's
    particles along its curve of ``length`` (never more than all of them)."""
    if lp.kind == core.LOOP_KINDS[0]:
        return lp.max_points
    return int(min(n, 4 * length / spacing + 64))


def _sizes(sc, n, grid_shape, spacing, steps, out_every, loop_lengths):
    """``(memory, output)`` bytes of the whole run; refuses sizes beyond memory, naming the
    key. Output: every frame of every file, and the checkpoints kept."""
    out = sc.output
    size = 4 if out.dtype == "float32" else 8
    grid_points = grid_shape[0] * grid_shape[1] if out.grid else 0
    loop_points = [_loop_points(lp, length, spacing, n)
                   for lp, length in zip(sc.loops, loop_lengths)]
    parts = {("particles.count" if sc.particles.count is not None else "particles.spacing"):
             (n * BYTES_PER_PARTICLE, f"{n:,} particles"),
             "output.grid_size": (grid_points * BYTES_PER_GRID_POINT,
                                  f"{grid_shape[0]} x {grid_shape[1]} grid points")}
    for i, pts in enumerate(loop_points):
        key = f"loops[{i}].max_points" if sc.loops[i].kind == core.LOOP_KINDS[0] else \
            f"loops[{i}]"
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


def make_plan(scenario, params, force=False):
    """The :class:`RunPlan` of a validated scenario; raises :class:`InputError`.

    ``force``: plan a step the stability estimate says is unstable (a warning instead of
    the refusal), to see it fail (``sphswe run --force``)."""
    try:
        return _make_plan(scenario, params, force)
    except (OverflowError, FloatingPointError, ZeroDivisionError) as exc:
        sc = scenario
        raise InputError(
            f"the scenario's numbers overflow while the run is planned ({exc}): physics.f0="
            f"{sc.physics.f0:g}, physics.c0={sc.physics.c0:g}, time.dt={sc.time.dt}, "
            f"domain {sc.domain.Lx:g} x {sc.domain.Ly:g}; bring them to a physical range") \
            from None


def _make_plan(scenario, params, force=False):
    sc = scenario
    p = sc.particles
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    nx, ny = initial.lattice_shape(p.lattice, Lx, Ly, p.count, p.spacing)
    n = nx * ny
    key = "particles.count" if p.count is not None else "particles.spacing"
    _check_memory({key: (n * BYTES_PER_PARTICLE, f"{n:,} particles")})
    spacing = core.mean_spacing(n, Lx, Ly)
    support_spacings = sc.kernel.support if sc.kernel.support is not None else \
        core.DEFAULT_SUPPORT[sc.kernel.type]
    support = support_spacings * spacing
    evaluation = sc.kernel.resolved_evaluation
    if evaluation == "direct" and not support < 0.5 * min(Lx, Ly):
        raise InputError(f"kernel.support={support_spacings:g} mean spacings is "
                         f"{support:.4g} long, not below half the shorter box side "
                         f"({0.5 * min(Lx, Ly):.4g}); use fewer spacings or more particles")
    neighbours = math.pi * support_spacings**2 - 1.0
    if neighbours < sc.kernel.min_neighbours:
        raise InputError(f"kernel.support={support_spacings:g} mean spacings holds about "
                         f"{neighbours:.1f} neighbours, fewer than kernel.min_neighbours="
                         f"{sc.kernel.min_neighbours:g}; the SPH sums would be meaningless")
    masses = p.masses
    if masses == "auto":
        masses = "equal" if p.placement == "equal_mass" else \
            "lattice" if p.jitter else "interpolate"
    if masses == "alternating" and ny % 2:
        raise InputError(f"particles.masses 'alternating' needs an even number of lattice "
                         f"rows, and this {p.lattice} lattice has {ny}; change "
                         "particles.count or particles.spacing")
    kernel, kernel_params = _kernel(sc, spacing, support)
    tolerance = sc.kernel.resolved_tolerance
    spectral = None
    if evaluation == "spectral":
        try:
            spectral = core.spectral.Modes(kernel, Lx, Ly, tolerance, n)
        except ValueError as exc:
            raise InputError(f"kernel.tolerance={tolerance:g}: {exc}") from None
    depth_min, depth_max, speed, variation = _sample_fields(sc, params)
    loops, loop_lengths = _loops(sc)

    if sc.time.dt is not None:
        dt, dt_from = float(sc.time.dt), "time.dt"
    else:
        dt = sc.time.cfl * support / (math.sqrt(sc.physics.c0 * depth_max) + speed)
        dt_from = "time.cfl"
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"time step dt={dt!r} is not a positive finite number")
    if sc.time.steps is not None:
        steps = sc.time.steps
    else:
        steps = int(math.ceil(sc.time.t_end / dt - WHOLE_STEP_TOL))
    out_every = sc.output.every_steps if sc.output.every_steps is not None else \
        whole_steps(sc.output.every_time, dt, "output.every_time")

    a1, a2 = core.lattice_vectors(p.lattice, Lx, Ly, nx, ny)
    scale = (sc.physics.c0 * depth_max * dt**2 / spacing**2, sc.physics.f0 * dt)
    if not all(math.isfinite(v) for v in scale):  # the step matrices would hold inf/NaN
        raise OverflowError(f"c0 H dt^2 / spacing^2 = {scale[0]:g}, f0 dt = {scale[1]:g}")
    try:
        modes = core.LatticeModes(kernel, a1, a2, sc.physics.c0, depth_max)
        est = modes.estimate(dt, sc.physics.f0, sc.time.scheme)
        forced = []
        if not est.stable:
            if not force:
                raise InputError(_instability_message(sc, dt, est, modes))
            forced.append("--force: " + _instability_message(sc, dt, est, modes))
        lattice_rate = float(modes.growth_rate(sc.physics.f0))
    except (np.linalg.LinAlgError, ValueError) as exc:  # inf/NaN in the matrices, math domain
        raise OverflowError(str(exc)) from None

    if sc.output.grid_size is not None:
        gnx, gny = sc.output.grid_size
    else:
        # one point per two particles: the grid spacing is 1.4 mean spacings, finer than the
        # kernel (2.5 spacings by default), which is all the SPH fields resolve
        gnx = max(2, int(round(math.sqrt(0.5 * n * Lx / Ly))))
        gny = max(2, int(round(0.5 * n / gnx)))
    memory_bytes, output_bytes = _sizes(sc, n, (gnx, gny), spacing, int(steps),
                                        int(out_every), loop_lengths)

    summing = dict(evaluation=evaluation, tolerance=tolerance)
    ripple = initial.lattice_ripple(kernel, p.lattice, spacing, **summing)
    depth_ripple, depth_bias = initial.lattice_depth_ripple(kernel, p.lattice, spacing,
                                                            **summing)
    efoldings = lattice_rate * int(steps) * dt
    warnings = forced
    if efoldings > LATTICE_EFOLDINGS_WARNING:
        warnings.append(
            f"the {p.lattice} lattice with {sc.kernel.type} at {support_spacings:g} spacings is "
            f"linearly unstable: its fastest lattice mode grows at {lattice_rate:.3g} per unit "
            f"time, {efoldings:.3g} e-foldings over the run, so the particles will pair or "
            f"cluster; choose another support or kernel (the default, gaussian at "
            f"{core.DEFAULT_SUPPORT['gaussian']:g} spacings, is stable)")
    if variation > 0 and depth_ripple > DEPTH_RIPPLE_WARNING * variation:
        warnings.append(
            f"kernel {sc.kernel.type} at {support_spacings:g} spacings ripples the depth by "
            f"{depth_ripple:.2g} of its mean between the particles of a {p.lattice} lattice, "
            f"{depth_ripple / variation:.2g} of the initial depth's variation "
            f"({variation:.2g}): moving particles will turn that ripple into noise on the "
            f"flow (the default gaussian at {core.DEFAULT_SUPPORT['gaussian']:g} spacings "
            f"ripples by about 4e-8)")
    if kernel.truncation > TRUNCATION_WARNING:
        warnings.append(
            f"kernel {sc.kernel.type} is cut where it is still {kernel.truncation:.2g} of its "
            f"peak: the cut-off changes the physics and leaves an error floor that more "
            f"particles do not remove"
            + (" (cut the gaussian at 4 widths or more: kernel.width = support/4)"
               if sc.kernel.type == "gaussian" else ""))
    if any(kind == core.LOOP_KINDS[0] for kind, _ in loops) and ripple > RIPPLE_WARNING:
        warnings.append(
            f"tracer loops feel the kernel's lattice ripple: max |grad h| * spacing / H = "
            f"{ripple:.2g} between the particles of a {p.lattice} lattice with "
            f"{sc.kernel.type} at {support_spacings:g} spacings; the tracers will be "
            "shaken by it (kernel.type gaussian with kernel.support 4 gives about 1e-4)")
    if spectral is not None and spectral.count > core.spectral.MODES_PER_PARTICLE_WARNING * n:
        warnings.append(
            f"kernel {sc.kernel.type} is narrow for kernel.tolerance={tolerance:g}: "
            f"its transform needs {spectral.shape[0]} x {spectral.shape[1]} Fourier modes, "
            f"{spectral.count / n:.3g} per particle, so the spectral sums cost more than "
            "the direct ones would; widen the kernel or loosen the tolerance")
    ck = sc.checkpoint
    return RunPlan(
        lattice=p.lattice, masses=masses, lattice_shape=(nx, ny), particles=n, spacing=spacing,
        kernel=sc.kernel.type, support_spacings=support_spacings, support=support,
        kernel_params=kernel_params, neighbours=neighbours, dt=dt, dt_from=dt_from,
        steps=int(steps), t_end=int(steps) * dt, output_every=int(out_every),
        diagnostics_every=sc.diagnostics.every_steps,
        checkpoint_every_steps=ck.every_steps, checkpoint_every_minutes=ck.every_minutes,
        checkpoint_keep=ck.keep, grid_shape=(int(gnx), int(gny)), depth_min0=depth_min,
        depth_max0=depth_max, speed_max0=speed,
        stability=Stability(omega_max=float(modes.omega_max),
                            omega_max_dt=float(est.omega_max_dt), f0_dt=float(est.f0_dt),
                            growth_per_step=float(est.growth), stable=bool(est.stable),
                            lattice_growth_rate=lattice_rate, lattice_efoldings=efoldings),
        accuracy=Accuracy(lattice_ripple=ripple, depth_ripple=depth_ripple,
                          depth_bias=depth_bias, depth_variation=variation,
                          truncation=float(kernel.truncation)),
        loops=loops, warnings=tuple(warnings), memory_bytes=memory_bytes,
        output_bytes=output_bytes, evaluation=evaluation, tolerance=tolerance,
        modes=None if spectral is None else tuple(spectral.shape),
        nufft_tolerance=None if spectral is None else spectral.eps)

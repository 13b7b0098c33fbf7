"""The scenario schema: every key a scenario file may hold, its type, default and meaning.

The reference page ``docs/scenario.md`` is generated from these models
(:mod:`.reference`); descriptions here are the documentation. Models forbid unknown keys and
are strict about types (an integer is accepted where a float is expected, nothing else is
converted), so a typo or a quoted number is an error, not a silent default.
"""

import math
import re
from typing import Literal

import cf_units
from pydantic import Field, PrivateAttr, field_validator, model_validator

from ..core import (
    DEFAULT_ORDER,
    DEFAULT_PERIODIC_WIDTH,
    DEFAULT_SUPPORT,
    EVALUATIONS,
    KERNEL_PARAMETERS,
    LOOP_KINDS,
    MOMENTUM_FORMS,
    MOMENTUM_MASS,
    PERIODIC,
    PRECISIONS,
    TRACER,
)
from ..core import KERNELS as _KERNEL_REGISTRY
from ..core import ORDERS as _ORDERS
from ..core import SCHEMES as _SCHEME_REGISTRY
from ..core import spectral as _spectral
from ..layout import GRID_FIELDS, PARTICLE_FIELDS
from ..section import Section

# the choices are the core's registries (the first entry of each is the default)
KERNEL_TYPES = tuple(_KERNEL_REGISTRY)
SCHEMES = tuple(_SCHEME_REGISTRY)
ORDERS = tuple(_ORDERS)


#: the default diagnostics.quality_tolerance
QUALITY_TOLERANCE = 0.01

#: the smallest particles.interpolate_tolerance: float64's machine epsilon (the solve's
#: relative residual is computed in float64 and cannot be measured below it)
INTERPOLATE_TOLERANCE_MIN = float(2.0**-52)


def _finite(v, name):
    if v is not None and not math.isfinite(v):
        raise ValueError(f"{name} must be finite")
    return v


class Domain(Section):
    """The doubly periodic rectangle ``[0, Lx) x [0, Ly)``."""

    Lx: float = Field(1.0, gt=0, description="Side of the box along x (length unit).")
    Ly: float = Field(1.0, gt=0, description="Side of the box along y (length unit).")
    length_unit: str = Field(
        "m",
        description="Length unit written to the files: one UDUNITS "
        "symbol or name convertible to metres (m, km, ft), or '1' for a "
        "dimensionless model.",
    )
    time_unit: str = Field(
        "s",
        description="Time unit written to the files: one UDUNITS "
        "symbol or name convertible to seconds (s, min, hours, day), or "
        "'1' for a dimensionless model (the time coordinate then has no "
        "reference date).",
    )

    @field_validator("Lx", "Ly")
    @classmethod
    def _fin(cls, v, info):
        return _finite(v, info.field_name)

    @field_validator("length_unit", "time_unit")
    @classmethod
    def _unit(cls, v, info):
        return check_unit(v, "m" if info.field_name == "length_unit" else "s")


_UNIT_TOKEN = re.compile(r"[A-Za-z][A-Za-z_]{0,31}")


def check_unit(text, base):
    """``text`` if it is ``"1"`` or a single UDUNITS unit convertible to ``base``.

    One token only: the files build compound units (``m2 s-1``) by appending powers, which a
    product such as ``10 m`` would corrupt.
    """
    if text == "1":
        return text
    if not _UNIT_TOKEN.fullmatch(text):
        raise ValueError(
            f"{text!r} is not a single unit symbol or name (letters only, e.g. "
            f"{'km' if base == 'm' else 'hours'}), nor '1' for dimensionless"
        )

    try:
        unit = cf_units.Unit(text)
    except ValueError:
        raise ValueError(f"{text!r} is not a UDUNITS unit") from None
    if not unit.is_convertible(base):
        what = "a length (convertible to m)" if base == "m" else "a time (convertible to s)"
        raise ValueError(f"{text!r} is not {what}")
    return text


class Physics(Section):
    """Constants of the rotating shallow water equations (docs/model.md §1)."""

    c0: float = Field(1.0, gt=0, description="Gravity-like constant: wave speed is sqrt(c0 H).")
    f0: float = Field(
        0.0, description="Coriolis parameter; 0 means not rotating (no rotation code runs)."
    )

    @field_validator("c0", "f0")
    @classmethod
    def _fin(cls, v, info):
        return _finite(v, info.field_name)


class Particles(Section):
    """Initial particle placement and masses (docs/model.md §6)."""

    lattice: Literal["hex", "square"] = Field(
        "hex",
        description="Lattice the particles start on (hex avoids the square "
        "lattice's shear instability).",
    )
    count: int | None = Field(
        4096,
        gt=3,
        description="Approximate number of particles "
        "(the lattice is fitted to the box); null if spacing is given.",
    )
    spacing: float | None = Field(
        None,
        gt=0,
        description="Mean spacing sqrt(area/N) instead of a count; null if count is given.",
    )
    jitter: float = Field(
        0.0,
        ge=0,
        lt=0.5,
        description="Seeded random displacement of "
        "each particle, as a fraction of the mean spacing.",
    )
    placement: Literal["lattice", "equal_mass"] = Field(
        "lattice",
        description="'lattice': uniform lattice; 'equal_mass': lattice mapped so "
        "that the particle density follows the initial depth (transport map).",
    )
    masses: Literal["auto", "lattice", "equal", "interpolate", "alternating"] = Field(
        "auto",
        description="'auto': 'interpolate' on an unjittered lattice (the accurate "
        "choice, measured), 'lattice' on a jittered one, 'equal' with placement "
        "'equal_mass'; 'lattice': m = h0(X) times the area per particle; 'equal': "
        "all equal, total mass = integral of h0; 'interpolate': solve sum_j m_j W_kj = "
        "h0(X_k) by MINRES (the matrix may be indefinite); 'alternating': the lattice "
        "masses times a factor that alternates from row to row, in the ratio mass_ratio "
        "(the kernel averages it out: the depth stays h0, the masses are unequal).",
    )
    mass_ratio: float = Field(
        4.0,
        ge=1,
        description="'alternating' only: ratio of the masses of odd and even lattice rows.",
    )
    interpolate_tolerance: float = Field(
        1e-10, gt=0, lt=1, description="Relative residual at which the 'interpolate' solve stops."
    )

    @field_validator("interpolate_tolerance")
    @classmethod
    def _reachable(cls, v):
        # the residual is measured in float64: below its rounding, no solve can reach it
        if v < INTERPOLATE_TOLERANCE_MIN:
            raise ValueError(
                f"particles.interpolate_tolerance={v:g} is below float64's "
                f"rounding ({INTERPOLATE_TOLERANCE_MIN:.3g}), which no solve can "
                "reach; use 1e-15 or more (the default is 1e-10)"
            )
        return v

    @model_validator(mode="after")
    def _count_or_spacing(self):
        # (both null is allowed here: accuracy.target_error then chooses the count)
        if self.count is not None and self.spacing is not None:
            raise ValueError(
                "give exactly one of particles.count and particles.spacing (set the other to null)"
            )
        if self.masses != "alternating" and self.mass_ratio != 4.0:
            raise ValueError("particles.mass_ratio applies to masses 'alternating' only")
        if self.placement == "equal_mass" and self.masses not in ("equal", "auto"):
            raise ValueError("particles.placement 'equal_mass' needs particles.masses 'equal'")
        return self


class Kernel(Section):
    """The smoothing kernel (docs/model.md §2); lengths in mean particle spacings."""

    # the default is the measured point of the joint accuracy-fidelity front (docs/accuracy.md)
    type: Literal[KERNEL_TYPES] = Field(
        "periodic_gaussian",
        description="Kernel: " + ", ".join(KERNEL_TYPES) + " (default "
        "periodic_gaussian, of order 8).",
    )
    support: float | None = Field(
        None,
        gt=0,
        description="Support (cut-off for gaussian and "
        "imq) in mean spacings; below half the shorter box side. "
        "Default per kernel: " + ", ".join(f"{k} {v:g}" for k, v in DEFAULT_SUPPORT.items()) + ".",
    )
    width: float | None = Field(
        None,
        gt=0,
        description="gaussian and periodic_gaussian "
        "only: width l of exp(-(r/l)^2) in mean spacings. Default: "
        "support/4 for gaussian (a cut at four widths); for "
        "periodic_gaussian the measured width of its order ("
        + ", ".join(f"order {o}: {w:g}" for o, w in DEFAULT_PERIODIC_WIDTH.items() if w)
        + ", order 2: support/4).",
    )
    order: Literal[ORDERS] | None = Field(
        None,
        description="gaussian and periodic_gaussian only: the order of the kernel's "
        "smoothing bias, 1 - What(k) = O((k l)^order): 2 (the Gaussian), 4, 6 or 8 (the "
        "Gaussian times a Laguerre polynomial, What = exp(-a) sum_{n<order/2} a^n/n!, a = "
        "(k l)^2/4: positive, with negative lobes in r; docs/model.md §9). Default: "
        + ", ".join(f"{k} {v}" for k, v in DEFAULT_ORDER.items())
        + ".",
    )
    R: float | None = Field(
        None,
        gt=0,
        description="imq and periodic_imq only: length R of "
        "((r/R)^2 + c^2)^(-1/2) in mean spacings (default support/2.5).",
    )
    c: float = Field(1.0, gt=0, description="imq and periodic_imq only: the dimensionless c.")
    evaluation: Literal[EVALUATIONS] | None = Field(
        None,
        description="How the sums are evaluated: 'direct' over the neighbours in "
        "cells, or 'spectral', the kernel's Fourier series on the periodic box by "
        "non-uniform FFTs (docs/spectral.md). Default: spectral for periodic_gaussian and "
        "periodic_imq (which have no other), direct for the rest.",
    )
    tolerance: float | None = Field(
        None,
        gt=0,
        description="spectral only: the accuracy "
        "target of the sums (depth within tolerance * mean "
        "depth, acceleration within tolerance * c0 * mean depth "
        "* max_k k What(k)), from 1e-14 to 1e-2 (default "
        f"{_spectral.DEFAULT_TOLERANCE:g}); the Fourier modes "
        "and the NUFFT tolerance follow from it.",
    )
    min_neighbours: float = Field(
        6.0,
        ge=0,
        description="Refuse a support that holds fewer neighbours than this (pi support^2 - 1).",
    )

    @model_validator(mode="after")
    def _params_match(self):
        for key in ("width", "R", "order"):
            if getattr(self, key) is not None and key not in KERNEL_PARAMETERS[self.type]:
                owners = [k for k, p in KERNEL_PARAMETERS.items() if key in p]
                raise ValueError(f"kernel.{key} applies to {' and '.join(owners)} only")
        if self.type in PERIODIC and self.evaluation == "direct":
            raise ValueError(
                f"kernel.type {self.type} is a Fourier series on the periodic "
                "box: it needs kernel.evaluation 'spectral'"
            )
        if self.tolerance is not None:
            if self.resolved_evaluation != "spectral":
                raise ValueError("kernel.tolerance applies to kernel.evaluation 'spectral' only")
            lo, hi = _spectral.TOLERANCE_RANGE
            if not lo <= self.tolerance <= hi:
                raise ValueError(f"kernel.tolerance={self.tolerance:g} is outside [{lo:g}, {hi:g}]")
        return self

    @property
    def resolved_order(self):
        """``order``, or the kernel's default; None for a kernel without one."""
        if self.order is not None:
            return self.order
        return DEFAULT_ORDER.get(self.type)

    @property
    def resolved_width(self):
        """``width`` in mean spacings, or the default given the support (in spacings);
        None for a kernel without one."""
        if "width" not in KERNEL_PARAMETERS[self.type]:
            return None
        if self.width is not None:
            return self.width
        support = self.support if self.support is not None else DEFAULT_SUPPORT[self.type]
        if self.type == "periodic_gaussian":
            width = DEFAULT_PERIODIC_WIDTH[self.resolved_order]
            if width is not None:
                return width
        return support / 4.0

    @property
    def resolved_tolerance(self):
        """``tolerance``, or the default; None for direct sums."""
        if self.resolved_evaluation != "spectral":
            return None
        return self.tolerance if self.tolerance is not None else _spectral.DEFAULT_TOLERANCE

    @property
    def resolved_evaluation(self):
        """``evaluation``, or the kernel's default."""
        if self.evaluation is not None:
            return self.evaluation
        return "spectral" if self.type in PERIODIC else "direct"


class Time(Section):
    """Time stepping: a fixed step for the whole run (docs/model.md §3)."""

    scheme: Literal[SCHEMES] = Field(
        "blanes_moan4",
        description="Composition: " + ", ".join(SCHEMES) + " (default blanes_moan4: order 4, "
        "time-converged at the default step where Verlet's "
        "error is 30 times the kernel's; docs/model.md §3).",
    )
    dt: float | None = Field(None, gt=0, description="Time step; null to derive it from cfl.")
    cfl: float | None = Field(
        0.25, gt=0, description="dt = cfl * support / (sqrt(c0 max h) + max|U|) when dt is null."
    )
    steps: int | None = Field(
        100,
        gt=0,
        description="Number of steps; null if t_end given "
        "(giving t_end in a layer clears the steps of the layers below).",
    )
    t_end: float | None = Field(
        None,
        gt=0,
        description="End time (steps = ceil(t_end/dt); "
        "the step is never shortened); null if steps given (giving "
        "steps clears it likewise).",
    )

    @model_validator(mode="after")
    def _one_of(self):
        if self.dt is None and self.cfl is None:
            raise ValueError("give time.dt or time.cfl")
        if (self.steps is None) == (self.t_end is None):
            raise ValueError(
                "give exactly one of time.steps and time.t_end (set the other to null)"
            )
        return self


class Output(Section):
    """What the run writes, and how often (a whole number of steps)."""

    trajectories: bool = Field(
        True, description="Write trajectories.nc (CF trajectory file of the particles)."
    )
    grid: bool = Field(
        True, description="Write grid.nc (SPH-interpolated fields on a regular grid)."
    )
    grid_size: list[int] | None = Field(
        None, description="[nx, ny] of the grid; default about one point per two particles."
    )
    particle_fields: list[Literal[PARTICLE_FIELDS]] = Field(
        list(PARTICLE_FIELDS),
        description="Per-particle fields in trajectories.nc: "
        + ", ".join(PARTICLE_FIELDS)
        + " (mass and pv are always written).",
    )
    grid_fields: list[Literal[GRID_FIELDS]] = Field(
        list(GRID_FIELDS), description="Fields in grid.nc: " + ", ".join(GRID_FIELDS) + "."
    )
    every_steps: int | None = Field(
        50,
        gt=0,
        description="Output cadence in steps (giving "
        "every_time in a layer clears it in the layers below).",
    )
    every_time: float | None = Field(
        None,
        gt=0,
        description="Output cadence in model time "
        "(giving every_steps clears it likewise): under "
        "time.cfl the step is shortened to divide it (the plan "
        "says by how much); with time.dt it must be a whole "
        "number of steps.",
    )
    dtype: Literal["float32", "float64"] = Field(
        "float64",
        description="Storage precision of output fields. float32 halves the "
        "files, but its 24 bits round a depth of order H to 6e-8 H, which is 1e-5 of a 1 % "
        "anomaly: more than the default kernel's error at 65,536 particles.",
    )
    time_coordinate: Literal["plain", "calendar"] = Field(
        "plain",
        description="'plain': the time coordinate is model time in "
        "domain.time_unit, numbers that xarray leaves as they are (ds.sel(time=3.7) works). "
        "'calendar': a CF time counted from 2000-01-01 00:00:00, which CF tools and xarray "
        "decode to dates (the CF checker's name rule for a 'time' coordinate is then met; "
        "see docs/running.md, 'Time').",
    )
    compress: Literal["none", "zlib"] = Field(
        "none",
        description="'zlib': when the run completes, rewrite its files as netCDF-4, "
        "deflated with shuffle and chunked per frame (a run is written as netCDF-3, which a "
        "crash cannot corrupt; a stopped run stays so). docs/running.md has the sizes.",
    )

    @model_validator(mode="after")
    def _cadence(self):
        if (self.every_steps is None) == (self.every_time is None):
            raise ValueError("give exactly one of output.every_steps and output.every_time")
        if self.grid_size is not None and (len(self.grid_size) != 2 or min(self.grid_size) < 2):
            raise ValueError("output.grid_size must be [nx, ny] with both at least 2")
        return self


class Diagnostics(Section):
    """Conservation diagnostics, written to diagnostics.nc."""

    every_steps: int = Field(10, gt=0, description="Diagnostic cadence in steps.")
    enstrophy: bool = Field(
        True,
        description="Generalised enstrophies Q_f = sum m f(q) for "
        "f(q) = q and q^2 (exactly conserved; a check).",
    )
    quality: bool = Field(
        True,
        description="The paper's quality measures: rms of U_k - "
        "u(X_k) relative to rms U, and rms of hq - (curl u + f0) on the grid "
        "relative to rms curl u (each costs an SPH sum per diagnostic). For a "
        "run without a reference they are the only measure of its "
        "accuracy: they grow when particle noise enters the flow.",
    )
    quality_tolerance: float | None = Field(
        QUALITY_TOLERANCE,
        gt=0,
        description="When u_U_rms_rel or hq_rms_rel has grown by "
        "more than this over its initial value (the kernel's interpolation error of the "
        "initial state), a warning names the step and time on stderr, the run ends "
        "'complete_with_warnings' and analyze reports when (null: no check). The default "
        f"{QUALITY_TOLERANCE:g} is 100 times what the default kernel keeps on the demo's "
        "vortex after 30 inertial times and a fiftieth of what the noisy runs of a narrow "
        "kernel reach (docs/model.md §10).",
    )
    energy_tolerance: float = Field(
        0.05,
        gt=0,
        description="Stop the run (exit 3) when the "
        "relative change of the conserved energy (E for 3.6, H "
        "for 3.7) exceeds this.",
    )


class Remesh(Section):
    """Noise control, off by default: every so often the particles are put back on their
    unjittered lattice, with masses from the SPH depth there and velocities and PV labels
    from the SPH fields (docs/model.md §11). It filters the particle noise that strain
    brings into a long run, and it gives up exact conservation of energy and circulation,
    and time reversibility, to do so."""

    every_time: float | None = Field(
        None,
        gt=0,
        description="Model time between remeshes "
        "(rounded to the nearest whole number of steps); null "
        "with every_steps null: never.",
    )
    every_steps: int | None = Field(
        None, gt=0, description="Steps between remeshes, instead of every_time."
    )
    masses: Literal["auto", "lattice", "corrected", "interpolate"] = Field(
        "auto",
        description="The new masses: 'lattice' (the depth at the site times the "
        "site's area, which smooths the depth once more by the kernel), 'corrected' (that, "
        "and the velocities, improved by one Richardson step towards the interpolation: "
        "the second smoothing's bias squared, and round-off amplified at most twofold), "
        "'interpolate' (the masses whose SPH depth equals the depth at every site, solved "
        "exactly on the lattice), or 'auto' (interpolate where the kernel matrix is well "
        "conditioned, as for particles.masses, else corrected). The total mass and momentum "
        "are kept exactly.",
    )

    @model_validator(mode="after")
    def _cadence(self):
        if self.every_steps is not None and self.every_time is not None:
            raise ValueError("give at most one of remesh.every_steps and remesh.every_time")
        return self

    @field_validator("every_time")
    @classmethod
    def _fin(cls, v, info):
        return _finite(v, info.field_name)

    @property
    def on(self):
        return self.every_steps is not None or self.every_time is not None


class Checkpoint(Section):
    """Checkpoints of the full state, from which ``sphswe run --resume`` continues exactly."""

    every_steps: int | None = Field(
        None, gt=0, description="Checkpoint cadence in steps (null: by wall-clock time only)."
    )
    every_minutes: float | None = Field(
        30.0,
        gt=0,
        description="Checkpoint cadence in "
        "wall-clock minutes (null: by steps only). A run "
        "also checkpoints when it ends or is stopped.",
    )
    keep: int = Field(2, ge=1, description="How many of the latest checkpoints to keep.")

    @field_validator("every_minutes")
    @classmethod
    def _fin(cls, v, info):
        return _finite(v, info.field_name)


class Loop(Section):
    """A closed loop whose circulation is followed (docs/model.md §4). Lengths in box units."""

    name: str = Field("", description="A label for the loop.")
    kind: Literal[LOOP_KINDS] = Field(
        TRACER,
        description="'tracer': massless points moving in the field U of (3.6) "
        "(needs momentum '3.6'); 'particles': the SPH particles nearest the curve at t = 0.",
    )
    shape: Literal["circle", "ellipse", "rectangle", "points"] = Field(
        "circle", description="Curve at t = 0."
    )
    center: list[float] | None = Field(
        None, description="[x, y] of the centre (default: the box centre)."
    )
    radius: float | None = Field(
        None, gt=0, description="circle: radius (default a quarter of the shorter box side)."
    )
    semi_axes: list[float] | None = Field(None, description="ellipse: [a, b].")
    size: list[float] | None = Field(None, description="rectangle: [width, height].")
    angle: float = Field(0.0, description="ellipse, rectangle: rotation in radians.")
    points: list[list[float]] | None = Field(
        None, description="points: the vertices [[x, y], ...] of a closed polygon."
    )
    n_points: int = Field(
        256, ge=8, description="tracer: points on the curve at t = 0 (equal arc length)."
    )
    refine: bool = Field(True, description="tracer: split segments that grow past refine_length.")
    refine_length: float = Field(
        0.5, gt=0, description="tracer: longest segment, in mean particle spacings."
    )
    max_points: int = Field(
        4096,
        ge=8,
        description="tracer: most points refinement may "
        "reach (also the size of the loop dimension in loops.nc); a loop "
        "that reaches it is flagged.",
    )
    area_tolerance: float = Field(
        0.5,
        gt=0,
        description="Flag the loop (loop_status, "
        "stderr, analyze) when its enclosed area differs from the "
        "initial one by more than this fraction (a material loop's "
        "area changes only as the mean depth inside it does).",
    )

    @model_validator(mode="after")
    def _shape_fields(self):
        need = {"ellipse": "semi_axes", "rectangle": "size", "points": "points"}.get(self.shape)
        if need and getattr(self, need) is None:
            raise ValueError(f"a loop of shape '{self.shape}' needs '{need}'")
        for key, n in (("center", 2), ("semi_axes", 2), ("size", 2)):
            val = getattr(self, key)
            if val is not None and (len(val) != n or not all(math.isfinite(v) for v in val)):
                raise ValueError(f"loop {key} must be a list of {n} finite numbers")
        if self.semi_axes is not None and min(self.semi_axes) <= 0:
            raise ValueError("loop semi_axes must be positive")
        if self.size is not None and min(self.size) <= 0:
            raise ValueError("loop size must be positive")
        if self.points is not None and (
            len(self.points) < 3 or any(len(p) != 2 for p in self.points)
        ):
            raise ValueError("loop points must be at least three [x, y] pairs")
        if self.n_points > self.max_points:
            raise ValueError("loop n_points cannot exceed max_points")
        return self


#: what ``initial.balance`` may derive the velocity by (docs/model.md §6)
BALANCES = ("geostrophic", "gradient_wind")


class Superposed(Section):
    """One preset added to the initial state as an anomaly."""

    preset: str = Field(description="A named preset (sphswe presets).")
    params: dict = Field(
        default_factory=dict,
        description="Its parameters (the preset "
        "tables below; numbers may be expressions of initial.constants).",
    )


class Initial(Section):
    """The initial state: a named preset with parameters, or expressions in x and y; presets
    superposed on it as anomalies; the velocity balanced to the depth if asked."""

    constants: dict[str, float | str] = Field(
        default_factory=dict,
        description="Named numbers that every expression and every "
        "preset parameter may use, e.g. {A: 0.1, R: 0.08 * Lx}; each may use the ones "
        "before it and Lx, Ly, c0, f0, pi, e.",
    )
    preset: str | None = Field(
        "rest",
        description="Named initial state (sphswe presets); "
        "null when depth/u/v expressions are given.",
    )
    params: dict = Field(
        default_factory=dict,
        description="Parameters of the preset (see "
        "the preset tables below); a number may be an expression of "
        "initial.constants, such as '-A'.",
    )
    depth: str | float | None = Field(
        None,
        description="Expression for h0(x, y); names x, "
        "y, Lx, Ly, c0, f0, pi, e, initial.constants and numpy "
        "functions.",
    )
    u: str | float | None = Field(None, description="Expression for the initial u(x, y).")
    v: str | float | None = Field(None, description="Expression for the initial v(x, y).")
    superpose: list[Superposed] = Field(
        default_factory=list,
        description="Presets added to the state above as anomalies: "
        "each adds its depth minus its background params.H, and its velocity. Their "
        "scenario defaults are not applied (only initial.preset's are).",
    )
    balance: Literal[BALANCES] | None = Field(
        None,
        description="Derive u and v from the total depth, spectrally on the periodic "
        "box, replacing every other velocity: 'geostrophic' (f0 u = -c0 dh/dy, "
        "f0 v = c0 dh/dx) or 'gradient_wind' (the nonlinear balance f0 lap(psi) + "
        "2 (psi_xx psi_yy - psi_xy^2) = c0 lap(h), exact gradient-wind balance for a "
        "round vortex); needs physics.f0 != 0; null: the velocities as given.",
    )

    @model_validator(mode="after")
    def _preset_or_expressions(self):
        exprs = [self.depth, self.u, self.v]
        if self.preset is not None and any(e is not None for e in exprs):
            raise ValueError(
                "initial: give a preset or depth/u/v expressions, not both "
                "(set initial.preset to null to use expressions)"
            )
        if self.preset is None and self.depth is None:
            raise ValueError("initial: give a preset or at least a depth expression")
        if self.preset is None and self.params:
            raise ValueError("initial.params needs a preset")
        if self.balance is not None and (self.u is not None or self.v is not None):
            which = "initial.u" if self.u is not None else "initial.v"
            raise ValueError(
                f"initial.balance={self.balance!r} derives u and v from the "
                f"depth, so {which} cannot be given too; drop one of them"
            )
        for name in self.constants:
            if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
                raise ValueError(
                    f"initial.constants: {name!r} is not a name (letters, "
                    "digits and _, not starting with a digit)"
                )
        return self


class Accuracy(Section):
    """Ask for an accuracy instead of settings (docs/accuracy.md, "Asking for an accuracy")."""

    target_error: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="The depth anomaly's relative L2 error wanted at the end: the plan then "
        "chooses the particle count, the kernel, the composition and its step, the "
        "precision, and for a flow that mixes its particles within the run a remesh cadence "
        "(keys --set gives, and those the file sets to other than their defaults, stay "
        "fixed) for the cheapest predicted run that reaches "
        "it; null to run the settings as given.",
    )
    max_memory_gib: float | None = Field(
        None,
        gt=0,
        description="target_error only: the most memory a chosen run may take, in GiB "
        "(default: the machine's physical memory).",
    )
    choice: dict | None = Field(
        None,
        description="Written by sphswe: what target_error chose (the settings, their "
        "predicted error and cost, the runner-up). Leave it unset.",
    )


class Scenario(Section):
    """A complete run description."""

    #: the dotted keys ``--set`` gave (``accuracy.target_error`` keeps them fixed at any
    #: value, a default included; a key the file writes at its default stays free)
    _overridden: frozenset = PrivateAttr(default_factory=frozenset)

    name: str = Field("", description="A title for the run (written to the files).")
    domain: Domain = Field(default_factory=Domain, description="The periodic box.")
    physics: Physics = Field(default_factory=Physics, description="Physical constants.")
    particles: Particles = Field(default_factory=Particles, description="Particles.")
    kernel: Kernel = Field(default_factory=Kernel, description="Smoothing kernel.")
    momentum: Literal[MOMENTUM_FORMS] = Field(
        MOMENTUM_MASS,
        description="Momentum equation of the paper: '3.6' conserves E and "
        "Kelvin circulation, '3.7' conserves H.",
    )
    precision: Literal[PRECISIONS] = Field(
        PRECISIONS[0],
        description="Arithmetic and storage of the particles and their sums: "
        "'float64', or 'float32' (faster, less accurate: see docs/performance.md). "
        "Diagnostics, grids and loops are summed in float64 either way.",
    )
    initial: Initial = Field(default_factory=Initial, description="Initial state.")
    accuracy: Accuracy = Field(
        default_factory=Accuracy, description="An accuracy to reach instead of settings."
    )
    time: Time = Field(default_factory=Time, description="Time stepping.")
    output: Output = Field(default_factory=Output, description="Output files.")
    diagnostics: Diagnostics = Field(default_factory=Diagnostics, description="Diagnostics.")
    checkpoint: Checkpoint = Field(
        default_factory=Checkpoint, description="Checkpoints for resuming a run."
    )
    remesh: Remesh = Field(
        default_factory=Remesh, description="Noise control by remeshing (off by default)."
    )
    loops: list[Loop] = Field(
        default_factory=list,
        description="Circulation loops (a scene without loops pays nothing for them).",
    )
    seed: int = Field(
        0, ge=0, description="Seed of every random choice (jitter, random presets, perturbations)."
    )

    @model_validator(mode="after")
    def _particle_count(self):
        p = self.particles
        if p.count is None and p.spacing is None and self.accuracy.target_error is None:
            raise ValueError(
                "give exactly one of particles.count and particles.spacing (set the other to "
                "null), or accuracy.target_error to have the count chosen"
            )
        return self

    @field_validator("momentum", mode="before")
    @classmethod
    def _momentum_as_text(cls, v):
        # an unquoted 3.6 in YAML is a float; the paper's names are what is meant
        if isinstance(v, float) and str(v) in MOMENTUM_FORMS:
            return str(v)
        return v

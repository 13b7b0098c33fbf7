"""The numerical core: numpy, numba and math only (no YAML, netCDF or click).

The library API in brief::

    from sphswe_cli import core
    kernel = core.make_kernel("wendland_c2", support=2.5 * spacing)
    model = core.Model(Lx=1.0, Ly=1.0, kernel=kernel, c0=1.0, f0=0.0, momentum="3.6")
    state = core.State.from_arrays(pos, vel, mass, box=(1.0, 1.0))
    stepper = core.Stepper(model, state, dt=1e-3, scheme="verlet")
    stepper.step(100)
    core.diagnostics(stepper)          # E, H, momenta, mass, depth range
    core.fields_at(x, y, model=model, state=state)   # SPH fields at points (keyword-only)

Everything a caller outside the core needs is in ``__all__``; the numba gathers and the
cell list behind them are private.

Modules: :mod:`.kernels` (W), :mod:`.neighbours` (cell lists), :mod:`.forces` ((3.2),
(3.6), (3.7)), :mod:`.flows` (exact sub-flows A and B), :mod:`.integrators`
(compositions), :mod:`.diagnostics` (energies, momenta), :mod:`.stability` (dispersion,
step stability), :mod:`.lattice` (initial lattices), :mod:`.interpolate` (SPH fields at
points), :mod:`.loops` (circulation loops: tracers and particle chains), :mod:`.evaluate` (the
public keyword-only API over the gathers).
"""

from . import loops, spectral
from .diagnostics import (
    all_finite,
    energy_E,
    energy_H,
    enstrophy,
    momentum_mass,
    momentum_plain,
    quality,
    summary,
)
from .evaluate import Sums, acceleration, depth_at, fields_at, grad_depth_at, make_sums
from .integrators import SCHEMES, Stepper, get_scheme
from .kernels import (
    DEFAULT_ORDER,
    DEFAULT_PERIODIC_WIDTH,
    DEFAULT_SUPPORT,
    GAUSSIAN_KINDS,
    KERNEL_PARAMETERS,
    KERNELS,
    ORDERS,
    PERIODIC,
    Kernel,
    make_kernel,
)
from .lattice import hex_box, hex_lattice, lattice_vectors, mean_spacing, square_lattice
from .loops import LOOP_KINDS, LoopSet, ParticleChains, TracerLoop, Tracers, circulation
from .model import EVALUATIONS, MOMENTUM_FORMS, PRECISIONS, Model, State
from .neighbours import check_support
from .stability import LatticeModes, StabilityEstimate, fourier_reach, step_error


def _compiled_functions(kernel_kind, momentum, rotating, precision, evaluation="direct"):
    """The numba functions a run of this kernel, momentum form, precision and evaluation
    compiles, each with the float types its compiled signatures must name (the particles'
    precision; the points' float64)."""
    from .diagnostics import _sums
    from .flows import drift, drift_rotating, kick
    from .forces import DEPTH, FORCE_36, FORCE_37, particle_gather
    from .interpolate import FIELDS, GRAD, _point_cells, point_gather
    from .kernels import PERIODIC_GAUSSIAN, PERIODIC_IMQ
    from .neighbours import _counting_sort, _permute_into
    from .spectral import _chebyshev_panels

    form = FORCE_36 if momentum == "3.6" else FORCE_37
    particles = (precision,)
    if evaluation == "spectral":  # the sums are finufft's; the flows and sums are ours
        ours = [(drift_rotating if rotating else drift, particles), (kick, particles),
                (_sums, particles)]
        if kernel_kind not in (PERIODIC_GAUSSIAN, PERIODIC_IMQ):  # a tabulated transform
            ours.append((_chebyshev_panels, ("float64",)))
        return ours
    return [(particle_gather(kernel_kind, form, precision), particles),
            (particle_gather(kernel_kind, DEPTH, precision), particles),
            (point_gather(kernel_kind, FIELDS), particles),
            (point_gather(kernel_kind, GRAD), particles),
            (drift_rotating if rotating else drift, particles), (kick, particles),
            (_permute_into, particles), (_sums, particles),
            (_counting_sort, (precision, "float64")),  # particles, and points
            (_point_cells, ("float64",))]


def compiled_cache_found(kernel_kind, momentum, rotating=False, precision="float64",
                         evaluation="direct"):
    """Whether numba's on-disk cache already holds the compiled core for this kernel,
    momentum form and precision, its sums, flows and sorts (so a run starts at once, and
    compiles nothing inside its timed steps); ``True`` when that cannot be told (the
    question is only for a notice and a warm-up)."""
    try:
        for f, types in _compiled_functions(kernel_kind, momentum, rotating, precision,
                                            evaluation):
            cache = f._cache
            ours = cache._index_key(None, f.targetctx.codegen())[2]  # code and closure
            sigs = [str(key[0]) for key in cache._cache_file._load_index()
                    if key[2] == ours]
            if not all(any(t in sig for sig in sigs) for t in types):
                return False
        return True
    except Exception:  # numba's cache internals moved: no notice rather than a wrong one
        return True


def warm_up(stepper, scheme):
    """Compile (or load from numba's cache) what a step of ``stepper`` uses, by stepping a
    copy of it once: ``stepper`` itself is untouched, so its run stays bit for bit the same,
    and the time of compilation falls before, not inside, the run's core time."""
    import numpy as np

    data = {k: np.array(v, copy=True) for k, v in stepper.checkpoint().items()}
    twin = Stepper.restore(stepper.model, data, scheme=scheme)
    twin.prime()
    twin.step(2)  # the second step's kicks compute their own force, without the depth
    twin.step(1, depth_at_end=True)
    x, y = twin.state.x[:4].copy(), twin.state.y[:4].copy()
    twin.fields_at(x, y, shepard=True)  # the grid's and the quality measures' sums
    twin.grad_depth_at(x, y)  # the tracers' forces
    diagnostics(twin)


def diagnostics(stepper):
    """Energies, momenta, mass and depth range of a stepper's current state."""
    return summary(stepper.model, stepper.state, stepper.depth())


__all__ = [
    "DEFAULT_ORDER", "DEFAULT_PERIODIC_WIDTH", "DEFAULT_SUPPORT", "EVALUATIONS",
    "KERNEL_PARAMETERS", "KERNELS", "LOOP_KINDS",
    "GAUSSIAN_KINDS", "MOMENTUM_FORMS", "ORDERS", "PERIODIC", "PRECISIONS", "SCHEMES",
    "Kernel", "step_error",
    "LatticeModes", "LoopSet",
    "Model", "ParticleChains", "StabilityEstimate", "State", "Stepper", "Sums", "TracerLoop",
    "Tracers", "acceleration", "all_finite", "check_support", "circulation",
    "compiled_cache_found", "depth_at",
    "diagnostics",
    "energy_E", "energy_H", "enstrophy", "fields_at", "fourier_reach", "get_scheme",
    "grad_depth_at", "hex_box",
    "hex_lattice", "lattice_vectors", "loops", "make_kernel", "make_sums", "mean_spacing",
    "momentum_mass", "momentum_plain", "quality", "spectral", "square_lattice", "summary",
    "warm_up",
]

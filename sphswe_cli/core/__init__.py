"""The numerical core: numpy, numba, scipy.special and math only (no YAML, netCDF or click;
finufft only when a scene asks for spectral sums).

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

Modules: :mod:`.kernels` (W), :mod:`.transforms` (the kernels' Fourier transforms),
:mod:`.neighbours` (cell lists), :mod:`.forces` ((3.2), (3.6), (3.7)), :mod:`.flows` (exact
sub-flows A and B), :mod:`.integrators` (compositions), :mod:`.diagnostics` (energies,
momenta), :mod:`.stability` (dispersion, step stability), :mod:`.lattice` (initial
lattices), :mod:`.interpolate` (SPH fields at points), :mod:`.loops` (circulation loops:
tracers and particle chains), :mod:`.sums` (the interface of the sums), :mod:`.evaluate`
(the direct sums and the public keyword-only API over the gathers), :mod:`.spectral` (the
sums by NUFFTs), :mod:`.model` (model and state), :mod:`.compiled` (numba's cache and the
warm-up).
"""

from . import loops, spectral, transforms
from .compiled import compiled_cache_found, warm_up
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
from .loops import (
    LOOP_KINDS,
    PARTICLES,
    TRACER,
    LoopSet,
    ParticleChains,
    TracerLoop,
    Tracers,
    circulation,
)
from .model import (
    EVALUATIONS,
    MOMENTUM_DEPTH,
    MOMENTUM_FORMS,
    MOMENTUM_MASS,
    PRECISIONS,
    Model,
    State,
)
from .neighbours import check_support
from .stability import (
    LatticeModes,
    StabilityEstimate,
    balance_error,
    dynamical_matrix,
    step_error,
)
from .sums import ParticleSums
from .transforms import fourier_reach


def diagnostics(stepper):
    """Energies, momenta, mass and depth range of a stepper's current state.

    Parameters
    ----------
    stepper : Stepper
        The stepper; its depth comes from the last kick when that computed it.

    Returns
    -------
    dict
        :func:`~.diagnostics.summary` of its model, state and depth.
    """
    return summary(stepper.model, stepper.state, stepper.depth())


__all__ = [
    "DEFAULT_ORDER",
    "DEFAULT_PERIODIC_WIDTH",
    "DEFAULT_SUPPORT",
    "EVALUATIONS",
    "KERNEL_PARAMETERS",
    "KERNELS",
    "LOOP_KINDS",
    "PARTICLES",
    "TRACER",
    "GAUSSIAN_KINDS",
    "MOMENTUM_DEPTH",
    "MOMENTUM_FORMS",
    "MOMENTUM_MASS",
    "ORDERS",
    "PERIODIC",
    "PRECISIONS",
    "SCHEMES",
    "Kernel",
    "step_error",
    "balance_error",
    "dynamical_matrix",
    "LatticeModes",
    "LoopSet",
    "Model",
    "ParticleChains",
    "ParticleSums",
    "StabilityEstimate",
    "State",
    "Stepper",
    "Sums",
    "TracerLoop",
    "Tracers",
    "acceleration",
    "all_finite",
    "check_support",
    "circulation",
    "compiled_cache_found",
    "depth_at",
    "diagnostics",
    "energy_E",
    "energy_H",
    "enstrophy",
    "fields_at",
    "fourier_reach",
    "get_scheme",
    "grad_depth_at",
    "hex_box",
    "hex_lattice",
    "lattice_vectors",
    "loops",
    "make_kernel",
    "make_sums",
    "mean_spacing",
    "momentum_mass",
    "momentum_plain",
    "quality",
    "spectral",
    "square_lattice",
    "summary",
    "transforms",
    "warm_up",
]

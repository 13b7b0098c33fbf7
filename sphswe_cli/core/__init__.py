"""The numerical core: numpy, numba and math only (no YAML, netCDF or click).

The library API in brief::

    from sphswe_cli import core
    kernel = core.make_kernel("wendland_c2", support=2.5 * spacing)
    model = core.Model(Lx=1.0, Ly=1.0, kernel=kernel, c0=1.0, f0=0.0, momentum="3.6")
    state = core.State.from_arrays(pos, vel, mass, box=(1.0, 1.0))
    stepper = core.Stepper(model, state, dt=1e-3, scheme="verlet")
    stepper.step(100)
    core.diagnostics(stepper)          # E, H, momenta, mass, depth range

Modules: :mod:`.kernels` (W), :mod:`.neighbours` (cell lists), :mod:`.forces` ((3.2),
(3.6), (3.7)), :mod:`.flows` (exact sub-flows A and B), :mod:`.integrators`
(compositions), :mod:`.diagnostics` (energies, momenta), :mod:`.stability` (dispersion,
step stability), :mod:`.lattice` (initial lattices), :mod:`.interpolate` (SPH fields at
points), :mod:`.loops` (circulation loops: tracers and particle chains).
"""

from . import loops
from .diagnostics import energy_E, energy_H, momentum_mass, momentum_plain, summary
from .integrators import SCHEMES, Stepper, get_scheme
from .kernels import KERNELS, Kernel, make_kernel
from .lattice import hex_box, hex_lattice, lattice_vectors, mean_spacing, square_lattice
from .model import MOMENTUM_FORMS, Model, State
from .stability import LatticeModes, StabilityEstimate


def diagnostics(stepper):
    """Energies, momenta, mass and depth range of a stepper's current state."""
    return summary(stepper.model, stepper.state, stepper.depth())


__all__ = [
    "KERNELS", "MOMENTUM_FORMS", "SCHEMES", "loops", "Kernel", "LatticeModes", "Model",
    "StabilityEstimate", "State", "Stepper", "diagnostics", "energy_E", "energy_H",
    "get_scheme", "hex_box", "hex_lattice", "lattice_vectors", "make_kernel", "mean_spacing",
    "momentum_mass", "momentum_plain", "square_lattice", "summary",
]

"""What numba compiles for a run: whether its on-disk cache holds it already, and a warm-up
that compiles (or loads) it before the run's timed steps.

The runner asks :func:`compiled_cache_found` to decide whether to print a compile notice,
and calls :func:`warm_up` so that compilation falls before, not inside, the run's core time.
"""

import numpy as np

from .diagnostics import _sums, summary
from .flows import drift, drift_rotating, kick
from .forces import DEPTH, FORCE_36, FORCE_37, particle_gather
from .integrators import Stepper
from .interpolate import FIELDS, GRAD, _point_cells, point_gather
from .kernels import PERIODIC_GAUSSIAN, PERIODIC_IMQ
from .neighbours import _counting_sort, _permute_into
from .transforms import _chebyshev_panels


def compiled_functions(kernel_kind, momentum, rotating, precision, evaluation="direct"):
    """The numba functions a run compiles, each with the float types its compiled
    signatures must name (the particles' precision; the points' float64).

    Parameters
    ----------
    kernel_kind : int
        The kernel's kind (:attr:`~.kernels.Kernel.kind`).
    momentum : {"3.6", "3.7"}
        The momentum form.
    rotating : bool
        Whether ``f0`` is nonzero (the rotating drift).
    precision : {"float64", "float32"}
        The particles' float type.
    evaluation : {"direct", "spectral"}
        How the sums are evaluated (the spectral sums are finufft's, but the flows and
        diagnostics are ours, and a compact kernel's transform is tabulated).

    Returns
    -------
    list of (function, tuple of str)
        Each numba dispatcher, and the type names its cached signatures must contain.
    """
    form = FORCE_36 if momentum == "3.6" else FORCE_37
    particles = (precision,)
    if evaluation == "spectral":  # the sums are finufft's; the flows and sums are ours
        ours = [
            (drift_rotating if rotating else drift, particles),
            (kick, particles),
            (_sums, particles),
        ]
        if kernel_kind not in (PERIODIC_GAUSSIAN, PERIODIC_IMQ):  # a tabulated transform
            ours.append((_chebyshev_panels, ("float64",)))
        return ours
    return [
        (particle_gather(kernel_kind, form, precision), particles),
        (particle_gather(kernel_kind, DEPTH, precision), particles),
        (point_gather(kernel_kind, FIELDS), particles),
        (point_gather(kernel_kind, GRAD), particles),
        (drift_rotating if rotating else drift, particles),
        (kick, particles),
        (_permute_into, particles),
        (_sums, particles),
        (_counting_sort, (precision, "float64")),  # particles, and points
        (_point_cells, ("float64",)),
    ]


def compiled_cache_found(
    kernel_kind, momentum, rotating=False, precision="float64", evaluation="direct"
):
    """Whether numba's on-disk cache already holds the compiled core for a run.

    The core for this kernel, momentum form and precision: its sums, flows and sorts (so a
    run starts at once, and compiles nothing inside its timed steps).

    Parameters
    ----------
    kernel_kind : int
        The kernel's kind (:attr:`~.kernels.Kernel.kind`).
    momentum : {"3.6", "3.7"}
        The momentum form.
    rotating : bool
        Whether ``f0`` is nonzero.
    precision : {"float64", "float32"}
        The particles' float type.
    evaluation : {"direct", "spectral"}
        How the sums are evaluated.

    Returns
    -------
    bool
        Whether every function of :func:`compiled_functions` has its signatures cached;
        ``True`` when that cannot be told (the question is only for a notice and a
        warm-up).
    """
    try:
        for f, types in compiled_functions(kernel_kind, momentum, rotating, precision, evaluation):
            cache = f._cache
            ours = cache._index_key(None, f.targetctx.codegen())[2]  # code and closure
            sigs = [str(key[0]) for key in cache._cache_file._load_index() if key[2] == ours]
            if not all(any(t in sig for sig in sigs) for t in types):
                return False
        return True
    except Exception:  # numba's cache internals moved: no notice rather than a wrong one
        return True


def warm_up(stepper, scheme):
    """Compile (or load from numba's cache) what a step of ``stepper`` uses.

    By stepping a copy of it once: ``stepper`` itself is untouched, so its run stays bit for
    bit the same, and the time of compilation falls before, not inside, the run's core time.

    Parameters
    ----------
    stepper : Stepper
        The stepper of the run (not advanced).
    scheme : str
        Its scheme's name (a key of :data:`~.integrators.SCHEMES`).

    Returns
    -------
    None
    """
    data = {k: np.array(v, copy=True) for k, v in stepper.checkpoint().items()}
    twin = Stepper.restore(stepper.model, data, scheme=scheme)
    twin.prime()
    twin.step(2)  # the second step's kicks compute their own force, without the depth
    twin.step(1, depth_at_end=True)
    x, y = twin.state.x[:4].copy(), twin.state.y[:4].copy()
    twin.fields_at(x, y, shepard=True)  # the grid's and the quality measures' sums
    twin.grad_depth_at(x, y)  # the tracers' forces
    summary(twin.model, twin.state, twin.depth())

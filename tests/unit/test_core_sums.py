"""Both engines of the SPH sums provide the interface :class:`sphswe_cli.core.ParticleSums`,
and :func:`sphswe_cli.core.make_sums` picks the one the model names."""

import inspect

import numpy as np

from sphswe_cli import core
from sphswe_cli.core import spectral, sums

L = 6.0


def _state(n=64, seed=3):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, L, (n, 2))
    return core.State.from_arrays(pos, np.zeros((n, 2)), np.full(n, L * L / n), box=(L, L))


def _methods(cls):
    return {name for name, _ in inspect.getmembers(cls) if not name.startswith("_")}


def test_make_sums_picks_the_engine_of_the_model():
    state = _state()
    direct = core.Model(Lx=L, Ly=L, kernel=core.make_kernel("wendland_c2", 2.0), c0=1.0)
    periodic = core.Model(
        Lx=L,
        Ly=L,
        kernel=core.make_kernel("periodic_gaussian", 2.0),
        c0=1.0,
        evaluation="spectral",
        tolerance=1e-6,
    )
    a = core.make_sums(model=direct, state=state)
    b = core.make_sums(model=periodic, state=state)
    assert type(a) is core.Sums and type(b) is spectral.SpectralSums
    for engine in (a, b):
        assert isinstance(engine, core.ParticleSums)
        assert engine.cell_sorted is True


def test_both_engines_have_every_method_of_the_interface_with_its_signature():
    wanted = _methods(sums.ParticleSums) - {"model", "state", "cell_sorted"}
    assert wanted >= {
        "acceleration",
        "cell_ids",
        "cell_order",
        "depth_at",
        "depth_at_particles",
        "fields_at",
        "grad_depth_at",
        "invalidate",
        "number_density",
    }
    for engine in (core.Sums, spectral.SpectralSums):
        assert wanted <= _methods(engine), (engine, wanted - _methods(engine))
        for name in wanted:
            proto = getattr(sums.ParticleSums, name)
            impl = getattr(engine, name)
            if isinstance(proto, property):
                assert isinstance(impl, property), (engine, name)
                continue
            want = [
                (p.name, p.kind, p.default) for p in inspect.signature(proto).parameters.values()
            ]
            got = [(p.name, p.kind, p.default) for p in inspect.signature(impl).parameters.values()]
            assert got == want, (engine.__name__, name)

"""The benchmark's (3.6) step in PySPH, for ``make bench`` with ``PYSPH_PY`` set.

Run by an interpreter that has PySPH (1.0b2 was measured):
``PYTHON pysph_rate.py N THREADS SECONDS [CHECK.npz]`` prints one JSON line with the median
particle-steps per second. The same work as the core's step: Wendland C2 (PySPH's
``WendlandQuintic``, support 2 h) at a support of 2.5 mean spacings on the benchmark's
jittered hexagonal lattice, the (3.6) acceleration ``-c0 sum_j m_j grad W`` as one equation,
PySPH's linked-list neighbour search (cached, fixed h: the fastest of its searches here,
1.6e6 particle-steps/s at 1e5 on one thread against 0.66e6 to 1.2e6 for the box-sort,
spatial-hash, cell-indexing, Z-order and octree ones) with its periodic domain manager
rebuilt every step, and
a kick-drift-kick step in NumPy; OpenMP threads: ``THREADS``. With ``CHECK.npz`` it also saves
the positions, masses and first accelerations, which ``bench_core`` compares with the core's
(3.6) sum. It imports nothing of sphswe, so it runs in PySPH's own environment.
"""

import json
import math
import os
import sys
import time

import numpy as np


def lattice(n_target, seed=0):
    """The benchmark's scene (``bench_core.scene``): a jittered hexagonal lattice."""
    nx = int(round(math.sqrt(n_target / (math.sqrt(3) / 2))))
    nx += nx % 2
    ny = int(round(n_target / nx))
    ny += ny % 2
    dx = 1.0
    dy = dx * math.sqrt(3) / 2
    Lx, Ly = nx * dx, ny * dy
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    x = (i + 0.5 * (j % 2)) * dx
    y = j * dy
    pos = np.column_stack([x.ravel(), y.ravel()])
    rng = np.random.default_rng(seed)
    pos = pos + 0.05 * rng.standard_normal(pos.shape)
    pos[:, 0] %= Lx
    pos[:, 1] %= Ly
    vel = 0.05 * rng.standard_normal(pos.shape)
    n = pos.shape[0]
    mass = np.full(n, Lx * Ly / n) * (1.0 + 0.1 * rng.uniform(-1, 1, n))
    return pos, vel, mass, Lx, Ly


def main():
    n_target, threads, seconds = int(float(sys.argv[1])), int(sys.argv[2]), float(sys.argv[3])
    os.environ["OMP_NUM_THREADS"] = str(threads)
    from compyle.config import get_config

    get_config().use_openmp = threads > 1
    from pysph.base.kernels import WendlandQuintic
    from pysph.base.nnps import DomainManager, LinkedListNNPS
    from pysph.base.utils import get_particle_array
    from pysph.sph.acceleration_eval import AccelerationEval
    from pysph.sph.equation import Equation, Group
    from pysph.sph.sph_compiler import SPHCompiler

    class Gravity36(Equation):
        """(3.6): ``dU/dt = -c0 sum_j m_j grad W``."""

        def __init__(self, dest, sources, c0=1.0):
            self.c0 = c0
            super().__init__(dest, sources)

        def initialize(self, d_idx, d_au, d_av):
            d_au[d_idx] = 0.0
            d_av[d_idx] = 0.0

        def loop(self, d_idx, d_au, d_av, s_idx, s_m, DWIJ):
            d_au[d_idx] += -self.c0 * s_m[s_idx] * DWIJ[0]
            d_av[d_idx] += -self.c0 * s_m[s_idx] * DWIJ[1]

    pos, vel, mass, Lx, Ly = lattice(n_target)
    n = pos.shape[0]
    spacing = math.sqrt(Lx * Ly / n)
    kernel = WendlandQuintic(dim=2)
    h = 2.5 * spacing / kernel.radius_scale
    pa = get_particle_array(
        name="fluid", x=pos[:, 0], y=pos[:, 1], u=vel[:, 0], v=vel[:, 1], m=mass, h=np.full(n, h)
    )
    eqs = [Group(equations=[Gravity36(dest="fluid", sources=["fluid"])])]
    a_eval = AccelerationEval([pa], eqs, kernel=kernel)
    SPHCompiler(a_eval, integrator=None).compile()
    domain = DomainManager(
        xmin=0.0, xmax=Lx, ymin=0.0, ymax=Ly, periodic_in_x=True, periodic_in_y=True
    )
    nnps = LinkedListNNPS(
        dim=2,
        particles=[pa],
        radius_scale=kernel.radius_scale,
        domain=domain,
        cache=True,
        fixed_h=True,
    )
    a_eval.set_nnps(nnps)
    dt = 0.1 * spacing

    def forces():
        nnps.update_domain()
        nnps.update()
        a_eval.compute(0.0, dt)

    def step():
        real = slice(0, pa.get_number_of_particles(real=True))
        pa.u[real] += 0.5 * dt * pa.au[real]
        pa.v[real] += 0.5 * dt * pa.av[real]
        pa.x[real] += dt * pa.u[real]
        pa.y[real] += dt * pa.v[real]
        forces()
        real = slice(0, pa.get_number_of_particles(real=True))
        pa.u[real] += 0.5 * dt * pa.au[real]
        pa.v[real] += 0.5 * dt * pa.av[real]

    forces()
    if len(sys.argv) > 4:  # a check: the first acceleration, for bench_core to compare
        real = pa.get_number_of_particles(real=True)
        np.savez(
            sys.argv[4],
            x=pa.x[:real],
            y=pa.y[:real],
            m=pa.m[:real],
            Lx=Lx,
            Ly=Ly,
            support=2.5 * spacing,
            au=pa.au[:real],
            av=pa.av[:real],
        )
    step()
    t0 = time.perf_counter()
    step()
    per_step = time.perf_counter() - t0
    block = max(1, int(0.3 / per_step))
    rates = []
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end or len(rates) < 5:
        t0 = time.perf_counter()
        for _ in range(block):
            step()
        rates.append(block * n / (time.perf_counter() - t0))
    print(
        json.dumps(
            {
                "n": n,
                "threads": threads,
                "median": float(np.median(rates)),
                "blocks": len(rates),
                "steps_per_block": block,
            }
        )
    )


if __name__ == "__main__":
    main()

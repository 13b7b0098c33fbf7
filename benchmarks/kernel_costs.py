"""What one candidate of the pair loop costs, kernel by kernel (``python
benchmarks/kernel_costs.py``).

The pair loop's inner loop, alone: one thread, one buffer of 57 candidates (a particle's
3x3 block of cells at 19 neighbours), every particle of 200,000 run over it, the force sum
``sum m f(q) (dx, dy)`` with each kernel's ``kernel_f`` exactly as the gathers inline it
(fastmath flags of the gathers, float64, positions in units of the support), for Wendland
C2 and the cubic spline; besides them Wendland C2 with ``1 - q2`` in place of
``1 - sqrt(q2)`` (what the square root costs) and the cubic spline with a division in place
of its division-free reciprocal. Prints nanoseconds per candidate, the fastest of seven
repeats.

It explains the cubic spline's pair throughput in ``make bench``: its derivative has a
``1/q`` term beyond ``q = 1/2``, so a candidate needs a square root *and* a reciprocal where
Wendland C2 needs only the square root. (This isolated loop is only a guide for other
kernels: the gathers' own figures are ``make bench``'s.)
"""

import math
import time

import numba as nb
import numpy as np

from sphswe_cli import core
from sphswe_cli.core.kernels import FAST, kernel_f

F = np.float64
N_CANDIDATES = 57
N_PARTICLES = 200_000


def _loop(f):
    @nb.njit(fastmath=FAST)
    def run(bx, by, bm, xs, ys, kp, out):
        for p in range(xs.size):
            xi = xs[p]
            yi = ys[p]
            fx = 0.0
            fy = 0.0
            for k in range(bx.size):
                dx = xi - bx[k]
                dy = yi - by[k]
                g = bm[k] * f(min(dx * dx + dy * dy, 1.0), kp)
                fx += g * dx
                fy += g * dy
            out[p] = fx + fy

    return run


def _kernel(kind):
    @nb.njit(inline="always", fastmath=FAST)
    def f(q2, kp):
        return kernel_f(kind, q2, kp, F)

    return f


@nb.njit(inline="always", fastmath=FAST)
def _wendland_c2_without_sqrt(q2, kp):
    t = 1.0 - q2
    f = -20.0 * kp[0] * t * t * t
    return f if q2 < 1.0 else 0.0


@nb.njit(inline="always", fastmath=FAST)
def _cubic_spline_dividing(q2, kp):
    q = math.sqrt(min(q2, 1.0))
    t = kp[1] - kp[1] * q
    inner = -12.0 * kp[0] + 18.0 * kp[0] * q
    return inner if q < 0.5 else -t * t / max(q, 0.5)


def main():
    rng = np.random.default_rng(0)
    bx, by = rng.uniform(-1.5, 1.5, (2, N_CANDIDATES))
    bm = rng.uniform(0.5, 1.0, N_CANDIDATES)
    xs, ys = rng.uniform(-0.5, 0.5, (2, N_PARTICLES))
    out = np.empty(N_PARTICLES)
    nb.set_num_threads(1)
    cases = [
        (name, _kernel(core.make_kernel(name, 1.0).kind), name)
        for name in ("wendland_c2", "cubic_spline")
    ]
    cases += [
        ("wendland_c2 with 1 - q2 (no square root)", _wendland_c2_without_sqrt, "wendland_c2"),
        ("cubic_spline with a division", _cubic_spline_dividing, "cubic_spline"),
    ]
    for label, f, name in cases:
        kp = core.make_kernel(name, 1.0).params
        run = _loop(f)
        run(bx, by, bm, xs, ys, kp, out)
        best = math.inf
        for _ in range(7):
            t0 = time.perf_counter()
            run(bx, by, bm, xs, ys, kp, out)
            best = min(best, time.perf_counter() - t0)
        print(f"{label:42s} {1e9 * best / (N_PARTICLES * N_CANDIDATES):.2f} ns per candidate")


if __name__ == "__main__":
    main()

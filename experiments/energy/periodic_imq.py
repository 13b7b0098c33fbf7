"""The energy a spectral run conserves, beside the truncated kernel's (docs/spectral.md).

    python experiments/energy/periodic_imq.py [--steps 10000] [--dt 0.05]

The scene of ``tests/integration/test_long_time.py``: 144 particles on a 12 x 12 hexagonal
lattice of unit spacing, masses varying smoothly from 1 to 2, a divergent and rotational
swirl of amplitude 0.05, c0 = 1, f0 = 0.3, Verlet. For the periodic IMQ (R = 2 spacings,
summed spectrally at tolerances 1e-6, 1e-8, 1e-10) and the truncated ``imq`` at support 5,
under (3.6) and (3.7), it prints the largest relative error of the conserved energy (E under
(3.6), H under (3.7)) and its linear trend over the run's last three quarters, as a fraction
of that largest error.
"""

import argparse
import math
import time

import numpy as np

from sphswe_cli import core


def scene(kernel, momentum, tolerance=None, support=5.0):
    Lx, Ly = core.hex_box(12, 12, 1.0)
    pos = core.hex_lattice(12, 12, Lx, Ly)
    n = pos.shape[0]
    x, y = pos[:, 0], pos[:, 1]
    mass = (Lx * Ly / n) * (1.5 + 0.5 * np.sin(2 * math.pi * x / Lx) * np.cos(2 * math.pi * y / Ly))
    u = 0.05 * (np.sin(2 * math.pi * y / Ly) + 0.5 * np.cos(2 * math.pi * x / Lx))
    v = 0.05 * (np.cos(2 * math.pi * x / Lx) + 0.3 * np.sin(4 * math.pi * y / Ly))
    k = core.make_kernel(kernel, support * core.mean_spacing(n, Lx, Ly))
    model = core.Model(
        Lx=Lx,
        Ly=Ly,
        kernel=k,
        c0=1.0,
        f0=0.3,
        momentum=momentum,
        evaluation="spectral" if k.periodic else "direct",
        tolerance=tolerance,
    )
    return model, core.State.from_arrays(pos, np.column_stack([u, v]), mass, box=(Lx, Ly))


def energy_error(model, state, key, steps, dt, records=100):
    stepper = core.Stepper(model, state, dt=dt)
    e0 = core.diagnostics(stepper)[key]
    values, times = [], []
    for _ in range(records):
        stepper.step(steps // records)
        values.append(core.diagnostics(stepper)[key])
        times.append(state.t)
    return np.array(values) / e0 - 1.0, np.array(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--dt", type=float, default=0.05)
    args = ap.parse_args(argv)
    print(f"{args.steps} steps of dt = {args.dt:g}")
    print("| kernel | tolerance | form | max abs error | trend / max (last 3/4) | wall s |")
    print("|---|---|---|---|---|---|")
    for momentum, key in (("3.6", "E"), ("3.7", "H")):
        for kernel, tol in (
            ("imq", None),
            ("periodic_imq", 1e-6),
            ("periodic_imq", 1e-8),
            ("periodic_imq", 1e-10),
        ):
            model, state = scene(kernel, momentum, tol)
            t0 = time.perf_counter()
            err, t = energy_error(model, state, key, args.steps, args.dt)
            wall = time.perf_counter() - t0
            size = float(np.max(np.abs(err)))
            late, tl = err[len(err) // 4 :], t[len(t) // 4 :]
            trend = np.polyfit(tl, late, 1)[0] * (tl[-1] - tl[0]) / size
            print(
                f"| {kernel} | {tol if tol else 'direct'} | ({momentum}) {key} | {size:.3g} | "
                f"{trend:+.3f} | {wall:.1f} |"
            )


if __name__ == "__main__":
    main()

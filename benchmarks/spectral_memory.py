"""Peak memory per particle of the spectral engine at a million particles (the scaling note
of docs/sweeps.md): ``python benchmarks/spectral_memory.py`` (about a minute, 1 thread).

The same measure as bench_core.py's for the direct engine: the resident-set high-water
mark of 10 steps and a diagnostic, less the resident set before the scene was built, over
the particle count. The kernel is the periodic Gaussian of width 3 mean spacings at
tolerance 1e-6 (about 0.8 modes per particle), under (3.6) with rotation.
"""

import gc
import json

import numba
import numpy as np

from sphswe_cli import core


def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1])


def scene(nx):
    Lx, Ly = core.hex_box(nx, nx, 1.0)
    pos = core.hex_lattice(nx, nx, Lx, Ly)
    n = pos.shape[0]
    kernel = core.make_kernel("periodic_gaussian", 12.0 * core.mean_spacing(n, Lx, Ly))
    model = core.Model(
        Lx=Lx,
        Ly=Ly,
        kernel=kernel,
        c0=1.0,
        f0=1.0,
        momentum="3.6",
        evaluation="spectral",
        tolerance=1e-6,
    )
    state = core.State.from_arrays(pos, np.zeros((n, 2)), np.full(n, Lx * Ly / n), box=(Lx, Ly))
    return model, state


def main():
    numba.set_num_threads(1)
    model, state = scene(40)  # compile or load everything first
    stepper = core.Stepper(model, state, dt=0.01)
    stepper.step(2)
    core.diagnostics(stepper)
    del model, state, stepper
    gc.collect()
    base = status("VmRSS")
    model, state = scene(1000)
    stepper = core.Stepper(model, state, dt=0.01)
    gc.collect()
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # the high-water mark from here
    stepper.step(10)
    core.diagnostics(stepper)
    peak = status("VmHWM")
    print(
        json.dumps(
            {
                "n": state.n,
                "modes": list(stepper.sums.modes.shape),
                "bytes_per_particle": round((peak - base) * 1024 / state.n),
            }
        )
    )


if __name__ == "__main__":
    main()

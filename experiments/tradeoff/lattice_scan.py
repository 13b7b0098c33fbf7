"""A kernel's lattice growth rate and depth ripple against its support, on both lattices.

    python experiments/tradeoff/lattice_scan.py KERNEL [KERNEL ...] [--n 64]

prints, for supports of 2 to 6 mean spacings in quarters, the growth rate of the fastest
unstable lattice mode (``LatticeModes.growth_rate``, per unit of ``sqrt(c0 H)``/box side
at n x n particles; round-off, 1e-14, where the lattice is stable) and the depth ripple
between the particles of a perfect lattice (``initial.lattice_depth_ripple``), which the
plan's warnings compare with the initial depth's variation (docs/model.md §8).
"""

import argparse

import numpy as np

from sphswe_cli import core, initial


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kernels", nargs="+")
    ap.add_argument("--n", type=int, default=64)
    a = ap.parse_args(argv)
    for kern in a.kernels:
        for s in np.arange(2.0, 6.01, 0.25):
            row = []
            for lat in ("hex", "square"):
                nx, ny = initial.lattice_shape(lat, 1.0, 1.0, a.n * a.n)
                spacing = core.mean_spacing(nx * ny, 1.0, 1.0)
                k = core.make_kernel(kern, s * spacing)
                modes = core.LatticeModes(k, *core.lattice_vectors(lat, 1.0, 1.0, nx, ny), 1.0, 1.0)
                ripple, _ = initial.lattice_depth_ripple(k, lat, spacing)
                row.append(f"{lat}: rate {modes.growth_rate(0.0):.2g} ripple {ripple:.2g}")
            print(kern, f"{s:.2f}", *row, flush=True)


if __name__ == "__main__":
    main()

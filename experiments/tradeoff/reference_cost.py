"""The pseudo-spectral solver's own work-precision: its error and wall time on a case.

    python experiments/tradeoff/reference_cost.py RUN -o OUT.csv [--n 16 24 32 48 64]
                                                    [--finest 192]

solves the scenario of the run directory ``RUN`` (its initial fields, box and constants) to
the run's last grid time with ``spectral.py`` at each ``n x n`` grid, times each solve, and
measures the relative L2 error of its depth anomaly against the ``--finest`` solve (the
coarse solution interpolated spectrally onto the finest grid: zero-padding, with the
half-cell shift between cell-centred grids). Writes ``n,depth_err,wall_s`` rows: the
reference solver's side of the README's work-precision figure.
"""

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import spectral  # noqa: E402


def upsample(field, n_fine):
    """``field`` on an ``n x n`` cell-centred grid, evaluated on the ``n_fine`` one."""
    n = field.shape[0]
    fh = np.fft.fft2(field)
    k = np.fft.fftfreq(n, 1.0 / n)
    # cell centres at (i + 1/2) L / n: shift to the fine grid's centres, (j + 1/2) L / N
    shift = 0.5 * (1.0 / n_fine - 1.0 / n)
    phase = np.exp(2j * math.pi * shift * k)
    fh = fh * phase[None, :] * phase[:, None]
    out = np.zeros((n_fine, n_fine), dtype=complex)
    h = n // 2
    idx = np.r_[0:h, n_fine - (n - h) : n_fine]
    src = np.r_[0:h, h:n]
    if n % 2 == 0:  # the Nyquist mode is dropped (the 2/3 rule zeroes it anyway)
        src, idx = src[src != h], idx[src != h]
    out[np.ix_(idx, idx)] = fh[np.ix_(src, src)]
    return np.real(np.fft.ifft2(out)) * (n_fine / n) ** 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a sphswe run directory (its scenario and last grid time)")
    ap.add_argument("-o", "--output", required=True, help="the CSV to write")
    ap.add_argument("--n", type=int, nargs="+", default=[16, 24, 32, 48, 64])
    ap.add_argument("--finest", type=int, default=192)
    args = ap.parse_args(argv)

    import netCDF4

    from sphswe_cli.initial import initial_fields
    from sphswe_cli.scenario.resolve import load

    sc, params, _ = load(args.run)
    with netCDF4.Dataset(Path(args.run) / "grid.nc") as ds:
        T = float(ds["time"][-1])
    depth, velocity = initial_fields(sc, params)
    kw = dict(Lx=sc.domain.Lx, Ly=sc.domain.Ly, c0=sc.physics.c0, f0=sc.physics.f0, times=[0.0, T])
    _, ref = spectral.solve(depth, velocity, n=args.finest, **kw)
    h_ref = ref[-1]["depth"]
    anomaly = h_ref - h_ref.mean()
    rows = []
    for n in args.n:
        t0 = time.perf_counter()
        _, out = spectral.solve(depth, velocity, n=n, **kw)
        wall = time.perf_counter() - t0
        h = upsample(out[-1]["depth"], args.finest)
        err = float(np.sqrt(np.mean((h - h_ref) ** 2)) / np.sqrt(np.mean(anomaly**2)))
        rows.append({"n": n, "depth_err": err, "wall_s": wall})
        print(f"n={n}: depth error {err:.3g} in {wall:.3g} s", file=sys.stderr)
    with open(args.output, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["n", "depth_err", "wall_s"])
        w.writeheader()
        w.writerows(rows)
    print(args.output)


if __name__ == "__main__":
    sys.exit(main())

"""A pseudo-spectral reference for the rotating shallow water equations on a periodic box.

    python experiments/tradeoff/spectral.py RUN -o REF.nc [--n 128] [--all-times]

reads the run's stored scenario (its preset or expressions give the initial depth and
velocity, sampled on an n x n grid), integrates

    u_t = -u.grad u + f0 v - c0 h_x,   v_t = -u.grad v - f0 u - c0 h_y,   h_t = -div(h u)

with Fourier derivatives, the 2/3 rule against aliasing and classical RK4 at a fixed step
(at most ``cfl`` grid spacings per gravity-wave speed, and landing on every output time), and
writes ``depth``, ``u``, ``v`` and ``vorticity`` on the grid at the run's first and last grid
times (``--all-times``: every one) in the layout ``sphswe analyze --reference`` reads.

It shares nothing with sphswe's numerics (no particles, no kernel): an independent method,
spectrally accurate for smooth flows; ``tests/integration/test_spectral_reference.py``
checks it against the exact linear wave and the steady gradient-wind vortex.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np


class Spectral:
    """State ``(u, v, h)`` on an ``n x n`` grid of the box ``Lx x Ly`` (cell centres)."""

    def __init__(self, Lx, Ly, n, c0, f0):
        self.Lx, self.Ly, self.n, self.c0, self.f0 = Lx, Ly, n, c0, f0
        self.x = (np.arange(n) + 0.5) * Lx / n
        self.y = (np.arange(n) + 0.5) * Ly / n
        self.X, self.Y = np.meshgrid(self.x, self.y)
        kx = 2 * math.pi * np.fft.fftfreq(n, Lx / n)
        ky = 2 * math.pi * np.fft.fftfreq(n, Ly / n)
        self.KX, self.KY = np.meshgrid(kx, ky)
        cut = (2.0 / 3.0) * (n // 2)
        ix = np.abs(np.fft.fftfreq(n, 1.0 / n))
        self.mask = ((ix[None, :] < cut) & (ix[:, None] < cut)).astype(float)

    def dx(self, fh):
        return np.real(np.fft.ifft2(1j * self.KX * fh))

    def dy(self, fh):
        return np.real(np.fft.ifft2(1j * self.KY * fh))

    def rhs(self, uh, vh, hh):
        u, v, h = (np.real(np.fft.ifft2(a)) for a in (uh, vh, hh))
        ux, uy, vx, vy = self.dx(uh), self.dy(uh), self.dx(vh), self.dy(vh)
        du = -(u * ux + v * uy) + self.f0 * v
        dv = -(u * vx + v * vy) - self.f0 * u
        dh = -(self.dx(np.fft.fft2(h * u)) + self.dy(np.fft.fft2(h * v)))
        m = self.mask
        return (
            m * (np.fft.fft2(du) - self.c0 * 1j * self.KX * hh),
            m * (np.fft.fft2(dv) - self.c0 * 1j * self.KY * hh),
            m * np.fft.fft2(dh),
        )

    def advance(self, state, T, dt_max):
        """RK4 over time ``T`` in equal steps no longer than ``dt_max``."""
        steps = max(1, int(math.ceil(T / dt_max - 1e-12)))
        dt = T / steps
        for _ in range(steps):
            k1 = self.rhs(*state)
            k2 = self.rhs(*(s + 0.5 * dt * k for s, k in zip(state, k1)))
            k3 = self.rhs(*(s + 0.5 * dt * k for s, k in zip(state, k2)))
            k4 = self.rhs(*(s + dt * k for s, k in zip(state, k3)))
            state = tuple(
                s + dt / 6 * (a + 2 * b + 2 * c + d) for s, a, b, c, d in zip(state, k1, k2, k3, k4)
            )
        return state

    def fields(self, state):
        uh, vh, hh = state
        u, v, h = (np.real(np.fft.ifft2(a)) for a in state)
        return {"depth": h, "u": u, "v": v, "vorticity": self.dx(vh) - self.dy(uh)}


def solve(depth, velocity, *, Lx, Ly, c0, f0, times, n=128, cfl=0.2):
    """The reference at ``times`` (sorted, from 0) as a list of field dicts."""
    sp = Spectral(Lx, Ly, n, c0, f0)
    u, v = velocity(sp.X, sp.Y)
    h = depth(sp.X, sp.Y) * np.ones_like(sp.X)
    state = tuple(
        sp.mask * np.fft.fft2(np.asarray(a, float) * np.ones_like(sp.X)) for a in (u, v, h)
    )
    speed = math.sqrt(c0 * float(np.max(h))) + float(np.max(np.hypot(u, v)))
    dt_max = cfl * min(Lx, Ly) / n / speed
    out, t = [], 0.0
    for target in times:
        if target > t:
            state = sp.advance(state, target - t, dt_max)
            t = target
        out.append(sp.fields(state))
    return sp, out


def write(path, sp, times, fields, attrs):
    import netCDF4

    tmp = Path(str(path) + ".tmp")
    with netCDF4.Dataset(tmp, "w", format="NETCDF3_64BIT_OFFSET") as ds:
        ds.setncatts(attrs)
        ds.createDimension("time", None)
        ds.createDimension("y", sp.n)
        ds.createDimension("x", sp.n)
        for name, dims in (("time", ("time",)), ("x", ("x",)), ("y", ("y",))):
            ds.createVariable(name, "f8", dims)
        ds["x"][:], ds["y"][:], ds["time"][:] = sp.x, sp.y, times
        for name in ("depth", "u", "v", "vorticity"):
            ds.createVariable(name, "f8", ("time", "y", "x"))
            for i, f in enumerate(fields):
                ds[name][i] = f[name]
    tmp.replace(path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a sphswe run directory (its scenario and grid times)")
    ap.add_argument("-o", "--output", required=True, help="the reference file to write")
    ap.add_argument("--n", type=int, default=128, help="grid points per side (default 128)")
    ap.add_argument("--all-times", action="store_true", help="every grid time of the run")
    args = ap.parse_args(argv)

    import netCDF4

    from sphswe_cli.initial import initial_fields
    from sphswe_cli.scenario.resolve import load

    sc, params, _ = load(args.run)
    grid = Path(args.run) / "grid.nc"
    with netCDF4.Dataset(grid) as ds:
        times = np.asarray(ds["time"][:], float)
    if not args.all_times:
        times = np.array([times[0], times[-1]])
    depth, velocity = initial_fields(sc, params)
    sp, fields = solve(
        depth,
        velocity,
        Lx=sc.domain.Lx,
        Ly=sc.domain.Ly,
        c0=sc.physics.c0,
        f0=sc.physics.f0,
        times=times,
        n=args.n,
    )
    write(
        args.output,
        sp,
        times,
        fields,
        {
            "title": f"pseudo-spectral reference for {args.run}",
            "grid_points": args.n,
            "source": "experiments/tradeoff/spectral.py (RK4, 2/3 dealiasing)",
            "physics.c0": sc.physics.c0,
            "physics.f0": sc.physics.f0,
        },
    )
    print(args.output)


if __name__ == "__main__":
    sys.exit(main())

"""Solution errors against a reference: another run, a gridded file, or an exact solution.

``sphswe analyze RUN --reference REF`` compares the run's fields (at the particles, and on
``grid.nc``: depth, velocity, vorticity) with a reference at every output time of the run,
where REF is

* another run directory (a finer run, another kernel or scheme): its ``grid.nc``;
* a netCDF file with ``depth`` (and optionally ``u``, ``v``, ``vorticity``) on a regular
  periodic grid, coordinates ``x``, ``y`` and ``time`` (a spectral model's output, say);
* ``analytic``: the exact solution of the run's preset, where it has one (``rest``; the
  gradient-wind ``balanced_vortex``, a steady state; the ``inertia_gravity_wave`` in its
  small-amplitude limit).

A gridded reference is evaluated at the run's grid points by its Fourier series (exact for
band-limited fields); a missing vorticity is its spectral curl. In time, a run's time that is
one of the reference's records (to ``TIME_TOL``) takes that record as it is; any other is
interpolated between the reference's records by the Lagrange cubic through the four nearest
(two before, two after; the four at the end nearest it next to the first or last record; the
quadratic or the line where the reference has only three or two records): fourth order in
the reference's record spacing, which the report gives (``reference_times``). A time outside
the reference's span is refused. Errors, per time:

* depth, at the particles: the SPH depth (3.2) of each particle against the reference at its
  position, anomalies (mean removed), ``rel_l2 = ||e|| / ||a_ref||`` and
  ``max = max|e| / max|a_ref|``; relative to the mean depth where the reference has no
  anomaly (rest; ``scale: "mean depth"``);
* velocity, at the particles: ``U_k`` against the reference velocity, relative to its rms
  and top speed (absolute when the reference is at rest);
* vorticity, and the gridded (Shepard-normalised) depth ``grid_depth``, on the output grid;
* against another run, everything on the grids (the two runs share no particles).

Beside each the *persistence* error: the reference's own initial state against the reference
at the same time and points, the error of a run in which nothing happened. Reads files only;
never imports the core.
"""

import math
import types
from pathlib import Path

import numpy as np

from . import layout, rundir
from .errors import InputError
from .io import netcdf
from .presets import PRESETS
from .presets._common import curl
from .scenario import yaml12

FIELDS = ("depth", "velocity", "vorticity")
TIME_TOL = 1e-9
#: points of the interpolation in time between a reference's records (a cubic)
TIME_ORDER = 4
TIME_METHOD = (
    "the record itself at a shared time, else the Lagrange cubic through the four nearest records"
)
#: physics constants of a run and its reference agree to this relative difference
PHYSICS_TOL = 1e-12


class Gridded:
    """Fields on a regular periodic grid: ``x`` (nx), ``y`` (ny), ``time`` (nt) and arrays
    ``(nt, ny, nx)`` under ``depth``, ``u``, ``v`` and optionally ``vorticity``."""

    def __init__(self, x, y, time, fields, where):
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.time = np.asarray(time, float)
        self.fields = fields
        self.where = where
        self.dx = _uniform(self.x, f"{where}: x")
        self.dy = _uniform(self.y, f"{where}: y")
        self.Lx, self.Ly = self.x.size * self.dx, self.y.size * self.dy

    def record(self, key):
        """The fields at the time ``key``: a record's index, or ``((index, weight), ...)``
        (the weights of an interpolation in time, :func:`time_weights`)."""
        if isinstance(key, (int, np.integer)):
            key = ((int(key), 1.0),)
        if len(key) == 1 and key[0][1] == 1.0:
            return {k: np.asarray(v[key[0][0]], float) for k, v in self.fields.items()}
        return {k: sum(w * np.asarray(v[i], float) for i, w in key) for k, v in self.fields.items()}

    def at(self, key, x, y):
        """The fields at the time ``key`` (see :meth:`record`) at the grid ``x`` (nx'),
        ``y`` (ny'): a dict of ``(ny', nx')`` arrays with ``depth``, ``u``, ``v``,
        ``vorticity``."""
        f = self.record(key)
        if "vorticity" not in f and "u" in f:
            f["vorticity"] = spectral_curl(f["u"], f["v"], self.dx, self.dy)
        same = (
            x.size == self.x.size
            and y.size == self.y.size
            and np.array_equal(x, self.x)
            and np.array_equal(y, self.y)
        )
        if same:
            return f
        return {
            k: fourier_interpolate(v, self.x[0], self.dx, self.y[0], self.dy, x, y)
            for k, v in f.items()
        }


def time_weights(times, t, tol):
    """How to take the reference at the time ``t`` from its records at ``times``
    (increasing): ``((index, 1.0),)`` where a record lies within ``tol`` of ``t``, else the
    Lagrange cubic's ``((index, weight), ...)`` through the four records nearest ``t`` (two
    either side where there are; fewer where the reference has fewer than four), or None
    where ``t`` lies outside the records' span."""
    times = np.asarray(times, float)
    near = np.flatnonzero(np.abs(times - t) <= tol)
    if near.size:
        return ((int(near[0]), 1.0),)
    if times.size < 2 or t < times[0] or t > times[-1]:
        return None
    k = int(np.searchsorted(times, t))  # times[k - 1] < t < times[k]
    order = min(TIME_ORDER, times.size)
    lo = min(max(k - order // 2, 0), times.size - order)
    idx = range(lo, lo + order)
    return tuple(
        (i, float(math.prod((t - times[m]) / (times[i] - times[m]) for m in idx if m != i)))
        for i in idx
    )


def _uniform(c, what):
    if c.size < 2:
        raise InputError(f"{what}: a reference grid needs at least two points per side")
    d = np.diff(c)
    if not np.allclose(d, d[0], rtol=1e-9, atol=0):
        raise InputError(f"{what} is not a uniform grid coordinate")
    return float(d[0])


def _modes(n, d, x0, xt):
    """``(len(xt), n)`` matrix of the real trigonometric interpolant's basis on a periodic
    grid of ``n`` points ``x0 + j d``, evaluated at ``xt``: ``e^{i k (x - x0)}``, with the
    Nyquist mode of an even ``n`` as ``cos`` (so the interpolant of real data is real)."""
    k = 2 * math.pi * np.fft.fftfreq(n, d)
    E = np.exp(1j * np.outer(np.asarray(xt, float) - x0, k))
    if n % 2 == 0:
        E[:, n // 2] = np.cos(k[n // 2] * (np.asarray(xt, float) - x0))
    return E


def fourier_interpolate(f, x0, dx, y0, dy, xt, yt):
    """The trigonometric interpolant of the periodic samples ``f`` (ny, nx) at
    ``x0 + i dx``, ``y0 + j dy``, evaluated on the grid ``xt`` x ``yt``: ``(len(yt),
    len(xt))``. Exact for fields whose modes lie below the grid's Nyquist frequency."""
    ny, nx = f.shape
    F = np.fft.fft2(f) / (nx * ny)
    return np.real(_modes(ny, dy, y0, yt) @ F @ _modes(nx, dx, x0, xt).T)


def spectral_curl(u, v, dx, dy):
    """``dv/dx - du/dy`` of periodic grid fields by their Fourier series."""
    ny, nx = u.shape
    kx = 2j * math.pi * np.fft.fftfreq(nx, dx)
    ky = 2j * math.pi * np.fft.fftfreq(ny, dy)
    if nx % 2 == 0:
        kx[nx // 2] = 0.0  # the Nyquist mode's derivative is not real: drop it
    if ny % 2 == 0:
        ky[ny // 2] = 0.0
    return np.real(np.fft.ifft2(kx[None, :] * np.fft.fft2(v) - ky[:, None] * np.fft.fft2(u)))


# -- sources of references -------------------------------------------------------------------


def _open(path):
    return netcdf.open_dataset(path)


def read_gridded(path):
    """A :class:`Gridded` from a run directory's grid file or a netCDF file."""
    p = Path(path)
    if p.is_dir():
        files = rundir.find_run(p)
        rundir.verify_once(files)  # a damaged file is named, never read
        p = files / layout.GRID
        if not p.exists():
            raise InputError(
                f"reference {path}: the run has no {layout.GRID} (output.grid was off)"
            )
    ds = _open(p)
    try:
        for name in ("x", "y", "time", "depth"):
            if name not in ds.variables:
                raise InputError(
                    f"reference {path}: no variable {name!r} (a reference needs "
                    "depth on a regular periodic grid with x, y and time)"
                )
        fields = {}
        for name in ("depth", "u", "v", "vorticity"):
            if name in ds.variables:
                fields[name] = np.asarray(ds[name].transpose("time", "y", "x").values, float)
        if ("u" in fields) != ("v" in fields):
            raise InputError(f"reference {path}: give both u and v, or neither")
        return Gridded(ds["x"].values, ds["y"].values, ds["time"].values, fields, str(path))
    finally:
        ds.close()


def _namespace(d):
    return types.SimpleNamespace(
        **{k: _namespace(v) if isinstance(v, dict) else v for k, v in d.items()}
    )


def analytic_solution(scenario):
    """``solution(t) -> (depth(x, y), velocity(x, y))`` of the run's preset, or an
    InputError saying why there is none."""
    init = scenario.get("initial", {})
    name = init.get("preset")
    module = PRESETS.get(name) if name else None
    if module is None or not hasattr(module, "solution"):
        have = ", ".join(n for n, m in PRESETS.items() if hasattr(m, "solution"))
        raise InputError(
            f"--reference analytic: the run's initial state "
            f"({name or 'expressions'}) has no exact solution; presets with one: "
            f"{have}; give a run or a gridded file instead"
        )
    extra = [k for k in ("superpose", "balance") if init.get(k)]
    if extra:
        raise InputError(
            f"--reference analytic: the run's initial state is {name} with "
            f"initial.{extra[0]}, whose exact solution is not the preset's; "
            "give a run or a gridded file instead"
        )
    params = module.Params.model_validate(init.get("params", {}))
    try:
        return module.solution(params, _namespace(scenario))
    except ValueError as exc:
        raise InputError(f"--reference analytic: {exc}") from None


def analytic_fields(solution, t, x, y, box):
    X, Y = np.meshgrid(x, y)
    depth, velocity = solution(t)
    u, v = velocity(X, Y)
    shape = X.shape
    return {
        "depth": np.broadcast_to(depth(X, Y), shape).astype(float),
        "u": np.broadcast_to(u, shape).astype(float),
        "v": np.broadcast_to(v, shape).astype(float),
        "vorticity": np.broadcast_to(curl(velocity, X, Y, 1e-5 * min(box)), shape).astype(float),
    }


# -- errors ------------------------------------------------------------------------------------


def _norms(diff, ref):
    rms = float(np.sqrt(np.mean(ref**2)))
    top = float(np.max(np.abs(ref)))
    e_rms = float(np.sqrt(np.mean(diff**2)))
    e_max = float(np.max(np.abs(diff)))
    return e_rms, e_max, rms, top


def depth_error(run, ref):
    """Relative L2 and max error of the depth anomaly (mean removed); relative to the mean
    depth where the reference has no anomaly."""
    a = run - np.mean(run)
    b = ref - np.mean(ref)
    e_rms, e_max, rms, top = _norms(a - b, b)
    mean = float(np.mean(ref))
    if rms > 1e-12 * abs(mean):
        return {"rel_l2": e_rms / rms, "max": e_max / top, "scale": "anomaly"}
    return {"rel_l2": e_rms / abs(mean), "max": e_max / abs(mean), "scale": "mean depth"}


def vector_error(u, v, ur, vr):
    diff = np.hypot(u - ur, v - vr)
    e_rms, e_max, rms, top = _norms(diff, np.hypot(ur, vr))
    if rms > 0:
        return {"rel_l2": e_rms / rms, "max": e_max / top, "scale": "reference"}
    return {"rel_l2": e_rms, "max": e_max, "scale": "absolute"}


def scalar_error(a, b):
    e_rms, e_max, rms, top = _norms(a - b, b)
    if rms > 0:
        return {"rel_l2": e_rms / rms, "max": e_max / top, "scale": "reference"}
    return {"rel_l2": e_rms, "max": e_max, "scale": "absolute"}


def at_points(f, x0, dx, y0, dy, px, py, chunk=2048):
    """The trigonometric interpolant of periodic grid samples ``f`` at scattered points."""
    ny, nx = f.shape
    F = np.fft.fft2(f) / (nx * ny)
    px, py = np.ravel(px), np.ravel(py)
    out = np.empty(px.size)
    for s in range(0, px.size, chunk):
        G = F @ _modes(nx, dx, x0, px[s : s + chunk]).T  # (ny, m)
        out[s : s + chunk] = np.real(np.sum(_modes(ny, dy, y0, py[s : s + chunk]) * G.T, axis=1))
    return out


class _Analytic:
    def __init__(self, scenario):
        self.solution = analytic_solution(scenario)
        d = scenario["domain"]
        self.box = (d["Lx"], d["Ly"])

    def match(self, times):
        return {i: float(t) for i, t in enumerate(times)}

    def timing(self, times, index):
        return {
            "method": "exact (the solution evaluated at each time)",
            "records": None,
            "first": None,
            "last": None,
            "spacing": None,
            "spacing_min": None,
            "interpolated": 0,
        }

    def grid(self, key, x, y):
        return analytic_fields(self.solution, key, x, y, self.box)

    def points(self, key, px, py):
        depth, velocity = self.solution(key)
        u, v = velocity(px, py)
        n = np.shape(px)
        return {
            "depth": np.broadcast_to(depth(px, py), n).astype(float),
            "u": np.broadcast_to(u, n).astype(float),
            "v": np.broadcast_to(v, n).astype(float),
        }

    first = 0.0


class _Grid:
    def __init__(self, reference, scenario):
        self.ref = read_gridded(reference)
        self.name = str(reference)
        Lx, Ly = scenario["domain"]["Lx"], scenario["domain"]["Ly"]
        if abs(self.ref.Lx - Lx) > 1e-9 * Lx or abs(self.ref.Ly - Ly) > 1e-9 * Ly:
            raise InputError(
                f"reference {reference}: its periodic box is {self.ref.Lx:.6g} x "
                f"{self.ref.Ly:.6g}, the run's {Lx:.6g} x {Ly:.6g}; they must "
                "agree"
            )
        self.first = ((0, 1.0),)
        self._check_physics(reference, scenario)

    def _check_physics(self, reference, scenario):
        """Refuse a reference of other physics (``c0``, ``f0``): a run's, from its stored
        scenario; a file's, from its global attributes ``physics.c0`` and ``physics.f0``
        where it has them (the pseudo-spectral solver writes them)."""
        p = Path(reference)
        ds = _open(rundir.find_run(p) / layout.GRID if p.is_dir() else p)
        try:
            attrs = {k: ds.attrs[k] for k in ds.attrs}
        finally:
            ds.close()
        theirs = (
            (yaml12.load(attrs.get(layout.SCENARIO_ATTR, "")) or {}).get("physics")
            if layout.SCENARIO_ATTR in attrs
            else {k: attrs[f"physics.{k}"] for k in ("c0", "f0") if f"physics.{k}" in attrs}
        )
        ours = scenario.get("physics") or {}
        for key in ("c0", "f0"):
            if key not in (theirs or {}) or key not in ours:
                continue
            a, b = float(ours[key]), float(theirs[key])
            if abs(a - b) > PHYSICS_TOL * max(abs(a), abs(b)):
                raise InputError(
                    f"reference {reference}: its physics.{key} is {b:g}, the "
                    f"run's {a:g}; a reference of other physics is no reference "
                    "for this run"
                )

    def match(self, times):
        """Per run time (its index in ``times``) how to take the reference there
        (:func:`time_weights`); a time outside the reference's span is an InputError."""
        times = np.asarray(times, float)
        rt = self.ref.time
        scale = max(1.0, float(np.max(np.abs(times))), float(np.max(np.abs(rt))))
        tol = TIME_TOL * scale
        if rt.size > 1 and not np.all(np.diff(rt) > 0):
            raise InputError(
                f"reference {self.name}: its times are not increasing; a "
                "reference needs its records in time order"
            )
        if abs(rt[0]) > tol:
            raise InputError(
                f"reference {self.name} does not start at t = 0 (its first time "
                f"is {rt[0]:.6g}); the persistence error needs it"
            )
        out = {i: time_weights(rt, t, tol) for i, t in enumerate(times)}
        outside = [float(times[i]) for i, w in out.items() if w is None]
        if outside:
            shown = ", ".join(f"{t:.6g}" for t in outside[:6]) + (
                ", ..." if len(outside) > 6 else ""
            )
            many = len(outside) > 1
            raise InputError(
                f"--reference {self.name}: the run's time{'s' if many else ''} t = {shown} "
                f"lie{'' if many else 's'} outside the reference's span, t = {rt[0]:.6g} "
                f"to {rt[-1]:.6g} ({rt.size} record{'s' if rt.size != 1 else ''}); a reference is "
                "interpolated between its records, never extrapolated: give one that "
                "covers the run (to its last time)"
            )
        return out

    def timing(self, times, index):
        """What the report says of the reference's times: its records' span and spacing,
        the method, and how many of the run's times were interpolated."""
        rt = self.ref.time
        gaps = np.diff(rt)
        return {
            "method": TIME_METHOD,
            "records": int(rt.size),
            "first": float(rt[0]),
            "last": float(rt[-1]),
            "spacing": float(gaps.max()) if gaps.size else None,
            "spacing_min": float(gaps.min()) if gaps.size else None,
            "interpolated": sum(1 for w in index.values() if len(w) > 1),
        }

    def grid(self, key, x, y):
        return self.ref.at(key, x, y)

    def points(self, key, px, py):
        r = self.ref
        f = r.record(key)
        return {
            k: at_points(f[k], r.x[0], r.dx, r.y[0], r.dy, px, py)
            for k in ("depth", "u", "v")
            if k in f
        }


def _read(path, names):
    ds = _open(path)
    try:
        return {n: np.asarray(ds[n].values, float) for n in names if n in ds.variables}
    finally:
        ds.close()


def grid_reference(run_dir, scenario, reference):
    """``(time, fields)``: the reference's fields (``depth``, and ``vorticity`` where it
    has a velocity) on the run's output grid at the run's last grid time (interpolated in
    time where the reference has no record there), for the difference panels and figure of
    ``sphswe analyze --plot``."""
    grid = _read(Path(run_dir) / layout.GRID, ("x", "y", "time"))
    source = _Analytic(scenario) if str(reference) == "analytic" else _Grid(reference, scenario)
    index = source.match(grid["time"][-1:])
    return float(grid["time"][-1]), source.grid(index[0], grid["x"], grid["y"])


def run_errors(run_dir, scenario, reference):
    """The ``error`` report of one run (the layout is in :mod:`.analyze`).

    Depth and velocity are compared at the particles (``trajectories.nc``: the SPH depth
    (3.2) and the velocity of each particle against the reference at its position), the
    method's own solution with no output interpolation; vorticity, and the gridded depth
    (``grid_depth``), on the output grid. Against another run, or without particle data,
    the depth and velocity are compared on the grid too (``where`` says which)."""
    run_dir = Path(run_dir)
    grid = (
        _read(run_dir / layout.GRID, ("x", "y", "time", "depth", "u", "v", "vorticity"))
        if (run_dir / layout.GRID).exists()
        else {}
    )
    traj = (
        _read(run_dir / layout.TRAJECTORIES, ("time", "x", "y", "u", "v", "depth"))
        if (run_dir / layout.TRAJECTORIES).exists()
        else {}
    )
    # another run shares only the grid with this one: compare grids then
    ref_is_run = str(reference) != "analytic" and Path(reference).is_dir()
    on_particles = not ref_is_run and all(k in traj for k in ("x", "y", "u", "v", "depth"))
    has_grid = all(k in grid for k in ("x", "y", "time", "depth", "u", "v", "vorticity"))
    if not on_particles and not has_grid:
        raise InputError(
            f"{run_dir}: neither trajectories with x, y, u, v, depth nor a grid "
            "with depth, u, v, vorticity to compare with a reference"
        )
    times = traj["time"] if on_particles else grid["time"]
    if times.size == 0:
        raise InputError(f"{run_dir}: the run has written no records yet")
    source = _Analytic(scenario) if str(reference) == "analytic" else _Grid(reference, scenario)
    index = source.match(times)
    gindex = {}
    if has_grid:
        for i, t in enumerate(grid["time"]):
            j = np.flatnonzero(np.abs(times - t) <= TIME_TOL * max(1.0, abs(t)))
            if j.size and int(j[0]) in index:
                gindex[int(j[0])] = i
    names = ("depth", "velocity", "vorticity", "grid_depth")
    series = {n: [] for n in names}
    persist = {n: [] for n in names}
    common = sorted(index)
    for i in common:
        key = index[i]
        if on_particles:
            px, py = traj["x"][i], traj["y"][i]
            r, r0 = source.points(key, px, py), source.points(source.first, px, py)
            if "u" not in r:
                raise InputError(f"reference {reference}: no velocity (u, v) to compare")
            series["depth"].append(depth_error(traj["depth"][i], r["depth"]))
            series["velocity"].append(vector_error(traj["u"][i], traj["v"][i], r["u"], r["v"]))
            persist["depth"].append(depth_error(r0["depth"], r["depth"]))
            persist["velocity"].append(vector_error(r0["u"], r0["v"], r["u"], r["v"]))
        if i in gindex:
            g = gindex[i]
            rg, rg0 = (
                source.grid(key, grid["x"], grid["y"]),
                source.grid(source.first, grid["x"], grid["y"]),
            )
            if "vorticity" not in rg:
                raise InputError(f"reference {reference}: no velocity (u, v) to compare")
            series["grid_depth"].append(depth_error(grid["depth"][g], rg["depth"]))
            persist["grid_depth"].append(depth_error(rg0["depth"], rg["depth"]))
            series["vorticity"].append(scalar_error(grid["vorticity"][g], rg["vorticity"]))
            persist["vorticity"].append(scalar_error(rg0["vorticity"], rg["vorticity"]))
            if not on_particles:
                series["depth"].append(series["grid_depth"][-1])
                persist["depth"].append(persist["grid_depth"][-1])
                series["velocity"].append(
                    vector_error(grid["u"][g], grid["v"][g], rg["u"], rg["v"])
                )
                persist["velocity"].append(vector_error(rg0["u"], rg0["v"], rg["u"], rg["v"]))
    out = {
        "reference": str(reference),
        "times": [float(times[i]) for i in common],
        "reference_times": source.timing(times, index),
        "persistence": {},
    }
    for n in names:
        if not series[n]:
            out[n] = None
            out["persistence"][n] = None
            continue
        where = "grid" if n in ("vorticity", "grid_depth") or not on_particles else "particles"
        out[n] = {
            "rel_l2": series[n][-1]["rel_l2"],
            "max": series[n][-1]["max"],
            "scale": series[n][-1]["scale"],
            "where": where,
            "rel_l2_series": [e["rel_l2"] for e in series[n]],
            "max_series": [e["max"] for e in series[n]],
        }
        out["persistence"][n] = {
            "rel_l2": persist[n][-1]["rel_l2"],
            "max": persist[n][-1]["max"],
            "rel_l2_series": [e["rel_l2"] for e in persist[n]],
        }
    return out

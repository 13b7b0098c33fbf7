"""Solution errors against a reference: another run, a gridded file, or an exact solution.

``sphswe analyze RUN --reference REF`` compares the run's gridded fields (``grid.nc``:
depth, velocity, vorticity) with a reference at every time both have, where REF is

* another run directory (a finer run, another kernel or scheme): its ``grid.nc``;
* a netCDF file with ``depth`` (and optionally ``u``, ``v``, ``vorticity``) on a regular
  periodic grid, coordinates ``x``, ``y`` and ``time`` (a spectral model's output, say);
* ``analytic``: the exact solution of the run's preset, where it has one (``rest``; the
  gradient-wind ``balanced_vortex``, a steady state; the ``inertia_gravity_wave`` in its
  small-amplitude limit).

A gridded reference is evaluated at the run's grid points by its Fourier series (exact for
band-limited fields); a missing vorticity is its spectral curl. Errors, per time:

* depth: the anomaly (mean removed) of run and reference, ``rel_l2 = ||e|| / ||a_ref||``
  and ``max = max|e| / max|a_ref|``; when the reference has no anomaly (rest) both are
  relative to the mean depth instead (``scale: "mean depth"``);
* velocity: the vector difference, relative to the reference's rms speed and top speed
  (absolute when the reference is at rest); vorticity likewise.

Beside each the *persistence* error: the run's first record against the reference at the
same time, the error of "nothing happened". Reads files only; never imports the core.
"""

import math
import types
from pathlib import Path

import numpy as np

from . import layout
from .errors import InputError

FIELDS = ("depth", "velocity", "vorticity")
TIME_TOL = 1e-9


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

    def at(self, i, x, y):
        """The fields of record ``i`` at the grid ``x`` (nx'), ``y`` (ny'): a dict of
        ``(ny', nx')`` arrays with ``depth``, ``u``, ``v``, ``vorticity``."""
        f = {k: np.asarray(v[i], float) for k, v in self.fields.items()}
        if "vorticity" not in f and "u" in f:
            f["vorticity"] = spectral_curl(f["u"], f["v"], self.dx, self.dy)
        same = x.size == self.x.size and y.size == self.y.size and \
            np.array_equal(x, self.x) and np.array_equal(y, self.y)
        if same:
            return f
        return {k: fourier_interpolate(v, self.x[0], self.dx, self.y[0], self.dy, x, y)
                for k, v in f.items()}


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
    import xarray as xr

    try:
        return xr.open_dataset(path, decode_times=False)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None


def read_gridded(path):
    """A :class:`Gridded` from a run directory's grid file or a netCDF file."""
    p = Path(path)
    if p.is_dir():
        from .analyze import find_run

        p = find_run(p) / layout.GRID
        if not p.exists():
            raise InputError(f"reference {path}: the run has no {layout.GRID} (output.grid "
                             "was off)")
    ds = _open(p)
    try:
        for name in ("x", "y", "time", "depth"):
            if name not in ds.variables:
                raise InputError(f"reference {path}: no variable {name!r} (a reference needs "
                                 "depth on a regular periodic grid with x, y and time)")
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
    return types.SimpleNamespace(**{k: _namespace(v) if isinstance(v, dict) else v
                                    for k, v in d.items()})


def analytic_solution(scenario):
    """``solution(t) -> (depth(x, y), velocity(x, y))`` of the run's preset, or an
    InputError saying why there is none."""
    from .presets import PRESETS

    init = scenario.get("initial", {})
    name = init.get("preset")
    module = PRESETS.get(name) if name else None
    if module is None or not hasattr(module, "solution"):
        have = ", ".join(n for n, m in PRESETS.items() if hasattr(m, "solution"))
        raise InputError(f"--reference analytic: the run's initial state "
                         f"({name or 'expressions'}) has no exact solution; presets with one: "
                         f"{have}; give a run or a gridded file instead")
    params = module.Params.model_validate(init.get("params", {}))
    try:
        return module.solution(params, _namespace(scenario))
    except ValueError as exc:
        raise InputError(f"--reference analytic: {exc}") from None


def _curl_of(velocity, X, Y, step):
    _, v_r = velocity(X + step, Y)
    _, v_l = velocity(X - step, Y)
    u_u, _ = velocity(X, Y + step)
    u_d, _ = velocity(X, Y - step)
    return (v_r - v_l - u_u + u_d) / (2 * step)


def analytic_fields(solution, t, x, y, box):
    X, Y = np.meshgrid(x, y)
    depth, velocity = solution(t)
    u, v = velocity(X, Y)
    shape = X.shape
    return {"depth": np.broadcast_to(depth(X, Y), shape).astype(float),
            "u": np.broadcast_to(u, shape).astype(float),
            "v": np.broadcast_to(v, shape).astype(float),
            "vorticity": np.broadcast_to(_curl_of(velocity, X, Y, 1e-5 * min(box)),
                                         shape).astype(float)}


# -- errors ------------------------------------------------------------------------------------

def _norms(diff, ref):
    rms = float(np.sqrt(np.mean(ref**2)))
    top = float(np.max(np.abs(ref)))
    e_rms = float(np.sqrt(np.mean(diff**2)))
    e_max = float(np.max(np.abs(diff)))
    return e_rms, e_max, rms, top


def field_errors(run, ref):
    """Errors of the fields ``run`` against ``ref`` (dicts of grid arrays)."""
    out = {}
    a = run["depth"] - np.mean(run["depth"])
    b = ref["depth"] - np.mean(ref["depth"])
    e_rms, e_max, rms, top = _norms(a - b, b)
    mean = float(np.mean(ref["depth"]))
    if rms > 1e-12 * abs(mean):
        out["depth"] = {"rel_l2": e_rms / rms, "max": e_max / top, "scale": "anomaly"}
    else:
        out["depth"] = {"rel_l2": e_rms / abs(mean), "max": e_max / abs(mean),
                        "scale": "mean depth"}
    speed = np.hypot(ref["u"], ref["v"])
    diff = np.hypot(run["u"] - ref["u"], run["v"] - ref["v"])
    e_rms, e_max, rms, top = _norms(diff, speed)
    out["velocity"] = ({"rel_l2": e_rms / rms, "max": e_max / top, "scale": "reference"}
                       if rms > 0 else {"rel_l2": e_rms, "max": e_max, "scale": "absolute"})
    e_rms, e_max, rms, top = _norms(run["vorticity"] - ref["vorticity"], ref["vorticity"])
    out["vorticity"] = ({"rel_l2": e_rms / rms, "max": e_max / top, "scale": "reference"}
                        if rms > 0 else {"rel_l2": e_rms, "max": e_max, "scale": "absolute"})
    return out


def run_errors(run_dir, scenario, reference):
    """The ``error`` report of one run (see :mod:`.analyze` for the layout)."""
    grid_path = Path(run_dir) / layout.GRID
    if not grid_path.exists():
        raise InputError(f"{run_dir}: no {layout.GRID} to compare (output.grid was off)")
    ds = _open(grid_path)
    try:
        missing = [n for n in ("depth", "u", "v", "vorticity") if n not in ds.variables]
        if missing:
            raise InputError(f"{run_dir}: {layout.GRID} lacks {', '.join(missing)} (set "
                             "output.grid_fields to include them to compare with a reference)")
        x, y = np.asarray(ds["x"].values, float), np.asarray(ds["y"].values, float)
        times = np.asarray(ds["time"].values, float)
        fields = {k: np.asarray(ds[k].values, float) for k in ("depth", "u", "v", "vorticity")}
    finally:
        ds.close()
    Lx, Ly = scenario["domain"]["Lx"], scenario["domain"]["Ly"]
    if times.size == 0:
        raise InputError(f"{run_dir}: the run has no grid records yet")
    if str(reference) == "analytic":
        solution = analytic_solution(scenario)

        def ref_at(t):
            return analytic_fields(solution, t, x, y, (Lx, Ly))

        common = list(range(times.size))
        ref_index = {i: times[i] for i in common}
    else:
        ref = read_gridded(reference)
        if abs(ref.Lx - Lx) > 1e-9 * Lx or abs(ref.Ly - Ly) > 1e-9 * Ly:
            raise InputError(f"reference {reference}: its periodic box is {ref.Lx:.6g} x "
                             f"{ref.Ly:.6g}, the run's {Lx:.6g} x {Ly:.6g}; they must agree")
        scale = max(1.0, float(np.max(np.abs(times))))
        ref_index = {}
        for i, t in enumerate(times):
            j = np.flatnonzero(np.abs(ref.time - t) <= TIME_TOL * scale)
            if j.size:
                ref_index[i] = int(j[0])
        if times.size - 1 not in ref_index:
            shown = ", ".join(f"{t:.6g}" for t in ref.time[:8])
            raise InputError(f"reference {reference} has no record at the run's last time "
                             f"t = {times[-1]:.6g} (it has t = {shown}"
                             f"{', ...' if ref.time.size > 8 else ''}); write the reference at "
                             "the run's output times")
        common = sorted(ref_index)

        def ref_at(t_index):
            return ref.at(t_index, x, y)

    first = {k: v[0] for k, v in fields.items()}
    series = {f: {"rel_l2": [], "max": []} for f in FIELDS}
    persist = {f: {"rel_l2": [], "max": []} for f in FIELDS}
    scales = {}
    for i in common:
        r = ref_at(ref_index[i])
        e = field_errors({k: v[i] for k, v in fields.items()}, r)
        p = field_errors(first, r)
        for f in FIELDS:
            for key in ("rel_l2", "max"):
                series[f][key].append(e[f][key])
                persist[f][key].append(p[f][key])
            scales[f] = e[f]["scale"]
    out = {"reference": str(reference), "times": [float(times[i]) for i in common]}
    for f in FIELDS:
        out[f] = {"rel_l2": series[f]["rel_l2"][-1], "max": series[f]["max"][-1],
                  "scale": scales[f], "rel_l2_series": series[f]["rel_l2"],
                  "max_series": series[f]["max"]}
    out["persistence"] = {f: {"rel_l2": persist[f]["rel_l2"][-1],
                              "max": persist[f]["max"][-1],
                              "rel_l2_series": persist[f]["rel_l2"]} for f in FIELDS}
    return out

"""Scenario -> model, state and writers; the run loop. The library's entry point.

:func:`prepare` builds everything the run needs and checks it (initial state, time step,
cadences, the stability estimate) before anything is written, so that bad input never
leaves a run directory behind. :func:`execute` then runs the loop: steps in blocks up to the
next diagnostic or output, checks every diagnostic for non-finite values and for an energy
error past ``diagnostics.energy_tolerance``, and writes frames into ``RUN.partial/``, which
becomes ``RUN/`` when the run ends (complete, unstable or interrupted; the files say which in
their ``run_status`` attribute).
"""

import math
import os
import platform
import shutil
import time
from pathlib import Path

import numpy as np

from . import __version__, core, initial, loopbuild
from .core.interpolate import fields_at_points
from .core.stability import LatticeModes
from .errors import InputError, InterruptedRun, SphsweError, UnstableRunError
from .io import netcdf
from .progress import NullProgress
from .scenario import expressions
from .scenario.resolve import to_yaml

WHOLE_STEP_TOL = 1e-9


class Prepared:
    """Everything a run needs, checked; see :func:`prepare`."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def initial_fields(scenario, params):
    """``(depth, velocity)`` functions of the scene's initial state."""
    from .presets import PRESETS

    init = scenario.initial
    if init.preset is not None:
        try:
            return PRESETS[init.preset].fields(params, scenario)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    consts = {"Lx": scenario.domain.Lx, "Ly": scenario.domain.Ly,
              "c0": scenario.physics.c0, "f0": scenario.physics.f0}
    exprs = {}
    for key in ("depth", "u", "v"):
        text = getattr(init, key)
        if text is None:
            text = "0"
        try:
            exprs[key] = expressions.Expression(str(text), consts)
        except expressions.ExpressionError as exc:
            raise InputError(f"initial.{key}: {exc}") from None

    def checked(key, x, y):
        try:
            return exprs[key](x, y)
        except expressions.ExpressionError as exc:
            raise InputError(f"initial.{key}: {exc}") from None

    return (lambda x, y: checked("depth", x, y),
            lambda x, y: (checked("u", x, y), checked("v", x, y)))


def _whole_steps(value, dt, key):
    n = value / dt
    k = int(round(n))
    if k < 1 or abs(n - k) > WHOLE_STEP_TOL * max(1.0, n):
        raise InputError(f"{key}={value!r} is not a whole number of steps of dt={dt!r} "
                         f"({n:.6g} steps); the step is never shortened to land on it")
    return k


def prepare(scenario, params):
    """Build and check the run: raises :class:`InputError` on anything wrong."""
    sc = scenario
    depth, velocity = initial_fields(sc, params)
    p = sc.particles
    L = min(sc.domain.Lx, sc.domain.Ly)
    # support checks before building anything large
    n_est = p.count if p.count is not None else sc.domain.Lx * sc.domain.Ly / p.spacing**2
    spacing_est = math.sqrt(sc.domain.Lx * sc.domain.Ly / n_est)
    support_len = sc.kernel.support * spacing_est
    if not support_len < 0.5 * L:
        raise InputError(f"kernel.support={sc.kernel.support:g} mean spacings is "
                         f"{support_len:.4g} long, not below half the shorter box side "
                         f"({0.5 * L:.4g}); use fewer spacings or more particles")
    neighbours = math.pi * sc.kernel.support**2 - 1.0
    if neighbours < sc.kernel.min_neighbours:
        raise InputError(f"kernel.support={sc.kernel.support:g} mean spacings holds about "
                         f"{neighbours:.1f} neighbours, fewer than kernel.min_neighbours="
                         f"{sc.kernel.min_neighbours:g}; the SPH sums would be meaningless")
    try:
        ini = initial.build(
            Lx=sc.domain.Lx, Ly=sc.domain.Ly, depth=depth, velocity=velocity,
            lattice=p.lattice, count=p.count, spacing=p.spacing, jitter=p.jitter,
            placement=p.placement, masses=p.masses, kernel_name=sc.kernel.type,
            support=sc.kernel.support,
            kernel_params={"width": sc.kernel.width, "R": sc.kernel.R, "c": sc.kernel.c},
            c0=sc.physics.c0, f0=sc.physics.f0, momentum=sc.momentum, seed=sc.seed,
            tol=p.interpolate_tolerance, mass_ratio=p.mass_ratio)
    except initial.InitialStateError as exc:
        raise InputError(str(exc)) from None
    except ValueError as exc:
        raise InputError(f"cannot build the initial state: {exc}") from None
    state, model = ini.state, ini.model

    speed = float(np.max(np.hypot(state.u, state.v)))
    depth_max = float(np.max(ini.sph_depth))
    if sc.time.dt is not None:
        dt = sc.time.dt
    else:
        dt = sc.time.cfl * model.kernel.support / (math.sqrt(sc.physics.c0 * depth_max) + speed)
    steps = sc.time.steps if sc.time.steps is not None else \
        int(math.ceil(sc.time.t_end / dt - WHOLE_STEP_TOL))
    out_every = sc.output.every_steps if sc.output.every_steps is not None else \
        _whole_steps(sc.output.every_time, dt, "output.every_time")

    nx, ny = ini.lattice_shape
    a1, a2 = core.lattice_vectors(p.lattice, sc.domain.Lx, sc.domain.Ly, nx, ny)
    modes = LatticeModes(model.kernel, a1, a2, sc.physics.c0, depth_max)
    est = modes.estimate(dt, sc.physics.f0, sc.time.scheme)
    if not est.stable:
        limit = modes.largest_stable_dt(sc.physics.f0, sc.time.scheme,
                                        dt_max=max(dt, 4.0 / modes.omega_max))
        where = ""
        if sc.physics.f0 and est.omega_max_dt < 2.0:
            n_pi = round(est.f0_dt / math.pi)
            where = (f" (f0*dt = {est.f0_dt:.4g}: inside the rotation resonance band just "
                     f"below f0*dt = {n_pi}*pi)" if n_pi >= 1 and
                     abs(est.f0_dt - n_pi * math.pi) < 0.5 else
                     f" (f0*dt = {est.f0_dt:.4g}: rotation lowers the stable range there)")
        raise InputError(
            f"time step dt={dt:.6g} is unstable for scheme {sc.time.scheme!r}: omega_max*dt "
            f"= {est.omega_max_dt:.4g}, growth {est.growth:.6g} per step{where}; the largest "
            f"stable dt for this scene is {limit:.6g}"
            + (" (set time.dt or lower time.cfl)" if sc.time.dt is None else ""))
    if sc.output.grid_size is not None:
        gnx, gny = sc.output.grid_size
    else:
        # one point per two particles: the grid spacing is 1.4 mean spacings, finer than the
        # kernel (2.5 spacings by default), which is all the SPH fields resolve
        gnx = max(2, int(round(math.sqrt(0.5 * state.n * sc.domain.Lx / sc.domain.Ly))))
        gny = max(2, int(round(0.5 * state.n / gnx)))
    if sc.loops and sc.time.scheme == "rk4":
        raise InputError("loops: circulation loops move under the split flows, so they need a "
                         "splitting scheme; time.scheme 'rk4' has none")
    tracers, chains, loop_specs = loopbuild.build(sc, state, ini.spacing, velocity)
    warnings = []
    if tracers is not None:
        ripple = loopbuild.lattice_ripple(model.kernel, p.lattice, ini.spacing)
        if ripple > loopbuild.RIPPLE_WARNING:
            warnings.append(
                f"tracer loops feel the kernel's lattice ripple: max |grad h| * spacing / H = "
                f"{ripple:.2g} between the particles of a {p.lattice} lattice with "
                f"{sc.kernel.type} at {sc.kernel.support:g} spacings; the tracers will be "
                "shaken by it (kernel.type gaussian with kernel.support 4 gives about 1e-4)")
    return Prepared(scenario=sc, params=params, initial=ini, model=model, state=state, dt=dt,
                    tracers=tracers, chains=chains, loop_specs=loop_specs, warnings=warnings,
                    steps=steps, out_every=out_every, diag_every=sc.diagnostics.every_steps,
                    modes=modes, estimate=est, depth_ref=depth_max, grid_shape=(gnx, gny))


def check_destination(run_dir, overwrite):
    """Refuse to touch an existing run without ``overwrite``; the parent must be writable."""
    run_dir = Path(run_dir)
    partial = run_dir.with_name(run_dir.name + ".partial")
    if run_dir.exists() and not overwrite:
        raise InputError(f"output {run_dir} already exists; pass --overwrite to replace it")
    if run_dir.exists() and not run_dir.is_dir():
        raise InputError(f"output {run_dir} exists and is not a directory")
    if partial.exists() and not overwrite:
        raise InputError(f"{partial} exists (an interrupted or running run); pass "
                         "--overwrite to replace it")
    parent = run_dir.resolve().parent
    if not parent.is_dir():
        raise InputError(f"cannot write {run_dir}: the directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {run_dir}: the directory {parent} is not writable")
    return run_dir, partial


def _library_versions():
    import netCDF4
    import numba

    return (f"python {platform.python_version()}, numpy {np.__version__}, "
            f"numba {numba.__version__}, netCDF4 {netCDF4.__version__}, "
            f"netcdf-c {netCDF4.__netcdf4libversion__}")


def grid_centres(scenario, shape):
    """Cell-centre coordinates ``(x, y)`` of the output grid (also the quality grid)."""
    gnx, gny = shape
    return ((np.arange(gnx) + 0.5) * scenario.domain.Lx / gnx,
            (np.arange(gny) + 0.5) * scenario.domain.Ly / gny)


class Timers:
    def __init__(self):
        self.core = 0.0
        self.diagnostics = 0.0
        self.output = 0.0
        self.start = time.perf_counter()

    def breakdown(self):
        total = time.perf_counter() - self.start
        return {"total_s": total, "core_s": self.core, "diagnostics_s": self.diagnostics,
                "output_s": self.output,
                "other_s": total - self.core - self.diagnostics - self.output}


class Run:
    """The run loop over a :class:`Prepared` scene; writers into ``partial``."""

    def __init__(self, prep, partial, command_line, progress):
        self.prep = prep
        self.partial = partial
        self.progress = progress
        sc = prep.scenario
        self.stepper = core.Stepper(prep.model, prep.state, dt=prep.dt, scheme=sc.time.scheme,
                                    tracers=prep.tracers, chains=prep.chains)
        self.timers = Timers()
        u = netcdf.units(sc.domain.length_unit, sc.domain.time_unit)
        self.units = u
        self.dtype = "f4" if sc.output.dtype == "float32" else "f8"
        self.attrs = {
            "Conventions": "CF-1.11",
            "title": sc.name or f"sphswe run ({sc.initial.preset or 'expressions'})",
            "institution": "sphswe",
            "source": f"sphswe {__version__}: SPH for the rotating shallow water equations "
                      f"(momentum {sc.momentum}, kernel {sc.kernel.type}, scheme "
                      f"{sc.time.scheme})",
            "history": f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {command_line}",
            "references": "J. Frank and S. Reich, Conservation properties of smoothed particle "
                          "hydrodynamics applied to the shallow water equations, CWI "
                          "MAS-R0111 (2001)",
            "comment": "Doubly periodic box; the time origin 2000-01-01 is nominal (model "
                       "time starts at 0).",
            "sphswe_version": __version__,
            "command_line": command_line,
            "library_versions": _library_versions(),
            "scenario": to_yaml(sc),
            "dt": prep.dt,
            "steps_planned": prep.steps,
            "particles": prep.state.n,
            "run_status": "running",
        }
        self.files = []
        self.E0 = self.H0 = None
        self.energy_key = "E" if sc.momentum == "3.6" else "H"
        self.steps_done = 0

    # -- files -----------------------------------------------------------------------------

    def open_files(self):
        prep, sc, st = self.prep, self.prep.scenario, self.prep.state
        self.partial.mkdir(parents=True)
        optional = [g for g in ("enstrophy", "quality") if getattr(sc.diagnostics, g)]
        loops = [(kind, lp.name) for (kind, _), lp in zip(prep.loop_specs, sc.loops)]
        self.diag = netcdf.diagnostics_file(self.partial / "diagnostics.nc", attrs=self.attrs,
                                            u=self.units, optional=optional, loops=loops)
        self.files.append(self.diag)
        self.traj = self.grid = self.loops = None
        if loops:
            cap = max(lp.max_points if kind == "tracer" else
                      prep.chains.chains[j].size
                      for (kind, j), lp in zip(prep.loop_specs, sc.loops))
            self.loop_capacity = cap
            self.loops = netcdf.loops_file(self.partial / "loops.nc", loops=loops, capacity=cap,
                                           attrs=self.attrs, u=self.units, dtype=self.dtype)
            self.files.append(self.loops)
        self.xg, self.yg = grid_centres(sc, prep.grid_shape)
        self.gx, self.gy = np.meshgrid(self.xg, self.yg)
        if sc.output.trajectories:
            self.traj = netcdf.trajectory_file(
                self.partial / "trajectories.nc", ids=np.arange(st.n), mass=st.masses(),
                pv=st.pv_labels(), fields=sc.output.particle_fields, attrs=self.attrs,
                u=self.units, dtype=self.dtype)
            self.files.append(self.traj)
        if sc.output.grid:
            self.grid = netcdf.grid_file(self.partial / "grid.nc", xg=self.xg, yg=self.yg,
                                         fields=sc.output.grid_fields, attrs=self.attrs,
                                         u=self.units, dtype=self.dtype)
            self.files.append(self.grid)

    def write_diagnostics(self, depth):
        t0 = time.perf_counter()
        d = core.summary(self.prep.model, self.prep.state, depth)
        if self.E0 is None:
            self.E0, self.H0 = d["E"], d["H"]
        scale = math.sqrt(d["depth_max"] / self.prep.depth_ref) if d["depth_max"] > 0 else 1.0
        row = {
            "step": d["step"], "E": d["E"], "H": d["H"],
            "E_rel_change": d["E"] / self.E0 - 1.0, "H_rel_change": d["H"] / self.H0 - 1.0,
            "momentum_mass_x": d["momentum_mass"][0], "momentum_mass_y": d["momentum_mass"][1],
            "momentum_x": d["momentum"][0], "momentum_y": d["momentum"][1], "mass": d["mass"],
            "depth_min": d["depth_min"], "depth_max": d["depth_max"],
            "omega_max_dt": self.prep.estimate.omega_max_dt * scale,
        }
        row.update(self.optional_diagnostics())
        finite = all(np.all(np.isfinite(v)) for v in row.values())
        if finite:
            self.diag.append(d["t"], row)
        self.timers.diagnostics += time.perf_counter() - t0
        return row, finite

    def loop_points(self):
        """Per loop in scenario order: (x, y, u, v) on unwrapped coordinates."""
        prep = self.prep
        out = []
        for kind, j in prep.loop_specs:
            if kind == "tracer":
                lp = prep.tracers.loops[j]
                out.append((lp.x, lp.y, lp.u, lp.v))
            else:
                out.append(prep.chains.chain(j, prep.state))
        return out

    def optional_diagnostics(self):
        prep, sc, st = self.prep, self.prep.scenario, self.prep.state
        row = {}
        if sc.diagnostics.enstrophy:
            row["enstrophy_q"] = float(np.sum(st.mass * st.pv))
            row["enstrophy_q2"] = float(np.sum(st.mass * st.pv**2))
        if sc.diagnostics.quality:
            self.stepper._ensure_cells()
            kernel = prep.model.kernel
            at = fields_at_points(self.stepper.cells, st, st.x, st.y, kernel)
            mismatch = np.sqrt(np.mean((st.u - at["u"]) ** 2 + (st.v - at["v"]) ** 2))
            scale = np.sqrt(np.mean(st.u**2 + st.v**2))
            row["u_U_rms_rel"] = float(mismatch / scale) if scale > 0 else float(mismatch)
            g = fields_at_points(self.stepper.cells, st, self.gx, self.gy, kernel)
            diff = np.sqrt(np.mean((g["hq"] - (g["vorticity"] + prep.model.f0)) ** 2))
            hq = np.sqrt(np.mean(g["hq"] ** 2))
            row["hq_rms_rel"] = float(diff / hq) if hq > 0 else float(diff)
        if prep.loop_specs:
            circ = [core.loops.circulation(x, y, u, v, prep.model.f0)
                    for x, y, u, v in self.loop_points()]
            row["circulation_left"] = np.array([c[0] for c in circ])
            row["circulation_trapezoid"] = np.array([c[1] for c in circ])
            row["relative_circulation"] = np.array([c[2] for c in circ])
            row["loop_area"] = np.array([c[3] for c in circ])
            row["loop_npoints"] = np.array([p[0].size for p in self.loop_points()], dtype="i4")
        return row

    def write_frame(self, depth):
        t0 = time.perf_counter()
        st, sc = self.prep.state, self.prep.scenario
        if self.traj is not None:
            values = {}
            fields = set(sc.output.particle_fields) | {"x", "y"}
            arrays = {"x": st.x, "y": st.y, "u": st.u, "v": st.v, "depth": depth}
            for name in fields:
                values[name] = netcdf.as_dtype(st.by_identity(arrays[name]), self.dtype)
            self.traj.append(st.t, values)
        if self.grid is not None:
            self.stepper._ensure_cells()
            f = fields_at_points(self.stepper.cells, st, self.gx, self.gy, self.prep.model.kernel)
            shape = self.gx.shape
            self.grid.append(st.t, {k: netcdf.as_dtype(f[k].reshape(shape), self.dtype)
                                    for k in sc.output.grid_fields})
        if self.loops is not None:
            pts = self.loop_points()
            xs = np.full((len(pts), self.loop_capacity), np.nan)
            ys = np.full((len(pts), self.loop_capacity), np.nan)
            for i, (x, y, _, _) in enumerate(pts):
                xs[i, :x.size] = x
                ys[i, :y.size] = y
            self.loops.append(st.t, {"loop_x": netcdf.as_dtype(xs, self.dtype),
                                     "loop_y": netcdf.as_dtype(ys, self.dtype),
                                     "loop_npoints": np.array([p[0].size for p in pts])})
        self.timers.output += time.perf_counter() - t0

    def finish(self, status, extra=None):
        b = self.timers.breakdown()
        n = self.prep.state.n
        attrs = {"run_status": status, "steps": self.steps_done,
                 "wall_time_s": b["total_s"], "core_time_s": b["core_s"],
                 "particle_steps_per_second":
                     n * self.steps_done / b["core_s"] if b["core_s"] > 0 else 0.0,
                 "force_evaluations": self.stepper.force_evaluations}
        attrs.update(extra or {})
        for f in self.files:
            try:
                f.set_attrs(attrs)
            finally:
                f.close()
        return b

    # -- the loop --------------------------------------------------------------------------

    def _needs_depth_for_frame(self):
        sc = self.prep.scenario
        return self.traj is not None and "depth" in sc.output.particle_fields

    def loop(self):
        prep = self.prep
        st = prep.state
        tol = prep.scenario.diagnostics.energy_tolerance
        depth = self.stepper.depth()
        self.write_diagnostics(depth)
        self.write_frame(depth)
        self.progress.start(prep.steps, prep.dt, st.n)
        while self.steps_done < prep.steps:
            k = self.steps_done
            nxt = min(prep.steps, (k // prep.diag_every + 1) * prep.diag_every,
                      (k // prep.out_every + 1) * prep.out_every)
            is_diag = nxt % prep.diag_every == 0 or nxt == prep.steps
            is_out = nxt % prep.out_every == 0 or nxt == prep.steps
            t0 = time.perf_counter()
            self.stepper.step(nxt - k, depth_at_end=is_diag or
                              (is_out and self._needs_depth_for_frame()))
            self.timers.core += time.perf_counter() - t0
            self.steps_done = nxt
            depth = None
            if is_diag or (is_out and self._needs_depth_for_frame()):
                t0 = time.perf_counter()
                depth = self.stepper.depth()
                self.timers.diagnostics += time.perf_counter() - t0
            if is_diag:
                row, finite = self.write_diagnostics(depth)
                err = abs(row[f"{self.energy_key}_rel_change"])
                if not finite or not np.all(np.isfinite(st.u)) or not np.all(np.isfinite(st.x)):
                    raise _Unstable(f"non-finite values at step {nxt} (t = {st.t:.6g})")
                if err > tol:
                    raise _Unstable(
                        f"the relative change of {self.energy_key} reached {err:.3g} at step "
                        f"{nxt} (t = {st.t:.6g}), past diagnostics.energy_tolerance={tol:g}")
            if is_out:
                if not (np.all(np.isfinite(st.x)) and np.all(np.isfinite(st.u))):
                    raise _Unstable(f"non-finite values at step {nxt} (t = {st.t:.6g})")
                self.write_frame(depth)
            self.progress.update(nxt, st.t, self.timers.core)
        self.progress.close()


class _Unstable(Exception):
    pass


class RunResult:
    def __init__(self, **kw):
        self.__dict__.update(kw)


def execute(prep, run_dir, *, overwrite=False, command_line="", progress=None):
    """Run a prepared scene into ``run_dir``; returns a :class:`RunResult`.

    Raises :class:`UnstableRunError` (files kept up to the last good frame) or
    :class:`InterruptedRun` (Ctrl-C; files kept) after finishing the files.
    """
    run_dir, partial = check_destination(run_dir, overwrite)
    if partial.exists():
        shutil.rmtree(partial)
    progress = progress or NullProgress()
    run = Run(prep, partial, command_line, progress)
    status, error = "complete", None
    try:
        run.open_files()
        run.loop()
    except _Unstable as exc:
        status, error = "unstable", str(exc)
    except KeyboardInterrupt:
        status, error = "interrupted", f"interrupted at step {run.steps_done}"
    except OSError as exc:
        run.finish("failed", {"error": str(exc)})
        raise SphsweError(f"writing {partial} failed: {exc}") from None
    finally:
        progress.close()
    breakdown = run.finish(status, {"error": error} if error else None)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    partial.rename(run_dir)
    result = RunResult(run_dir=run_dir, status=status, steps=run.steps_done,
                       particles=prep.state.n, dt=prep.dt, breakdown=breakdown,
                       force_evaluations=run.stepper.force_evaluations)
    if status == "unstable":
        raise UnstableRunError(f"run stopped: numerically unstable: {error}; the files in "
                               f"{run_dir} hold every frame up to the last good one",
                               run_dir=run_dir)
    if status == "interrupted":
        raise InterruptedRun(f"run {error}; the files in {run_dir} hold every frame written "
                             "before it", run_dir=run_dir)
    return result

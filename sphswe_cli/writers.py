"""Output writers: one per file of a run, each with its schedule, variables and layout.

A writer is one of the :class:`~.simulation.Simulation`'s activities: where its schedule is
due it writes one record from the :class:`~.simulation.Frame` of that step. It is built
whole from the run's :class:`OutputSpec` (units, global attributes, identity, dtype,
compression), and opens its file in a run directory (:meth:`Writer.open`): a new one, or
the one a checkpoint counted records of, which it continues after dropping the records
written since. File and variable names come from :mod:`.layout`, the list ``analyze``
reads. The functions at the end act on all the writers of a run at once.
"""

import time
from dataclasses import dataclass

import numpy as np

from . import core, layout, rundir
from .io import netcdf


@dataclass(frozen=True)
class OutputSpec:
    """What the files of a run share.

    ``attrs``: the global attributes a new file gets; a continued file has them set, its
    own ``history`` kept with the spec's appended. ``units``: of :func:`.io.netcdf.units`.
    ``dtype``: of the particle and grid fields (``f4`` or ``f8``). ``compress``: what the
    files become when the run completes (``none``: netCDF-3 as written)."""

    units: dict
    attrs: dict
    run_id: str
    dtype: str = "f8"
    compress: str = "none"


class Writer:
    """One file of the run: ``filename``, a ``schedule``, the run's ``spec`` and how to
    fill a record."""

    filename = None
    needs_depth = False  # does a record need the SPH depth at the particles?

    def __init__(self, schedule, spec):
        self.schedule = schedule
        self.spec = spec
        self.file = None
        self.seconds = 0.0

    @property
    def records(self):
        return self.file.n if self.file is not None else 0

    def open(self, directory, records=None):
        """Create the file in ``directory``, or (``records``: how many a checkpoint
        counted) continue it from there."""
        path = directory / self.filename
        spec = self.spec
        if records is None:
            self.file = self._create(path, spec.attrs, spec.units, spec.dtype)
            return
        netcdf.truncate_records(path, records)
        self.file = netcdf.Series.reopen(path)
        attrs = dict(spec.attrs)
        if "history" in attrs:
            attrs["history"] = self.file.ds.getncattr("history") + "\n" + attrs["history"]
        self.file.set_attrs(attrs)

    def __call__(self, sim, frame):
        self.write(frame)

    def write(self, frame):
        """Append the record of ``frame``; :attr:`seconds` counts the time spent here but
        not the depth and diagnostics the frame computes for everyone."""
        before = frame.diagnostics_s
        t0 = time.perf_counter()
        self.file.append(frame.state.t, self.record(frame), step=frame.state.nstep)
        self.seconds += time.perf_counter() - t0 - (frame.diagnostics_s - before)

    def last_record_digest(self):
        """The SHA-256 of the last record in the file ("" before the first), as read back:
        a checkpoint keeps it, and a resume checks the file against it."""
        if self.file is None or self.file.n == 0:
            return ""
        return netcdf.record_digest(self.file.ds, self.file.n - 1)

    def set_attrs(self, attrs, sync=True):
        if self.file is not None:
            self.file.set_attrs(attrs, sync=sync)

    def close(self):
        if self.file is not None:
            self.file.close()

    def abandon(self, attrs):
        """Close after a failed write, keeping the frames written before it."""
        if self.file is not None:
            self.file.abandon(attrs)

    # subclasses
    def _create(self, path, attrs, units, dtype):
        raise NotImplementedError

    def record(self, frame):
        raise NotImplementedError


def _as_dtype(a, dtype):
    return netcdf.as_dtype(a, dtype)


class DiagnosticsWriter(Writer):
    """``diagnostics.nc``: one record of :meth:`~.simulation.Frame.diagnostics` per due step."""

    filename = layout.DIAGNOSTICS
    needs_depth = True

    def __init__(self, schedule, spec, *, optional, loops):
        super().__init__(schedule, spec)
        self.optional = tuple(optional)
        self.loops = tuple(loops)

    def _create(self, path, attrs, units, dtype):
        return netcdf.diagnostics_file(
            path,
            attrs=attrs,
            u=units,
            optional=self.optional,
            loops=self.loops,
            kinds=core.LOOP_KINDS,
        )

    def record(self, frame):  # the step number is every file's coordinate
        return {k: v for k, v in frame.diagnostics.items() if k != layout.STEP}


class TrajectoryWriter(Writer):
    """``trajectories.nc``: particle positions and the chosen fields, identity order."""

    filename = layout.TRAJECTORIES

    def __init__(self, schedule, spec, *, fields, ids, mass, pv):
        super().__init__(schedule, spec)
        self.fields = tuple(dict.fromkeys(("x", "y") + tuple(fields)))
        self.needs_depth = "depth" in self.fields
        self.ids, self.mass, self.pv, self.dtype = ids, mass, pv, spec.dtype

    def _create(self, path, attrs, units, dtype):
        return netcdf.trajectory_file(
            path,
            ids=self.ids,
            mass=self.mass,
            pv=self.pv,
            fields=self.fields,
            attrs=attrs,
            u=units,
            dtype=dtype,
        )

    def record(self, frame):
        st = frame.state
        arrays = {"x": st.x, "y": st.y, "u": st.u, "v": st.v}
        out = {}
        for name in self.fields:
            a = frame.depth if name == "depth" else arrays[name]
            out[name] = _as_dtype(st.by_identity(a), self.dtype)
        return out


class GridWriter(Writer):
    """``grid.nc``: SPH fields interpolated on the regular output grid."""

    filename = layout.GRID

    #: file field -> key of :meth:`core.Sums.fields_at`
    SOURCES = {"depth": "depth_shepard", "depth_sph": "depth"}

    def __init__(self, schedule, spec, *, grid, fields):
        super().__init__(schedule, spec)
        self.grid = grid
        self.fields = tuple(fields)
        self.dtype = spec.dtype
        self.shepard = "depth" in self.fields
        self.needs_depth = self.shepard  # the number density comes with the depth

    def _create(self, path, attrs, units, dtype):
        return netcdf.grid_file(
            path,
            xg=self.grid.x,
            yg=self.grid.y,
            fields=self.fields,
            attrs=attrs,
            u=units,
            dtype=dtype,
        )

    def record(self, frame):
        f = frame.grid_fields_shepard if self.shepard else frame.grid_fields
        shape = self.grid.shape
        return {
            k: _as_dtype(f[self.SOURCES.get(k, k)].reshape(shape), self.dtype) for k in self.fields
        }


class LoopsWriter(Writer):
    """``loops.nc``: every loop's points on unwrapped coordinates, padded to a capacity."""

    filename = layout.LOOPS

    def __init__(self, schedule, spec, *, loops, specs):
        super().__init__(schedule, spec)
        self.loopset = loops
        self.specs = tuple(specs)
        self.capacity = loops.capacity()
        self.dtype = spec.dtype

    def _create(self, path, attrs, units, dtype):
        return netcdf.loops_file(
            path,
            loops=self.specs,
            kinds=core.LOOP_KINDS,
            capacity=self.capacity,
            attrs=attrs,
            u=units,
            dtype=dtype,
        )

    def record(self, frame):
        pts = self.loopset.points(frame.state)
        xs = np.full((len(pts), self.capacity), np.nan)
        ys = np.full((len(pts), self.capacity), np.nan)
        for i, (x, y, _, _) in enumerate(pts):
            xs[i, : x.size] = x
            ys[i, : y.size] = y
        return {
            "loop_x": _as_dtype(xs, self.dtype),
            "loop_y": _as_dtype(ys, self.dtype),
            layout.LOOP_NPOINTS: np.array([p[0].size for p in pts]),
        }


# -- all the writers of a run ----------------------------------------------------------------


def close_all(writers, attrs):
    """Close every file, with ``attrs`` set (closing writes them)."""
    for w in writers:
        try:
            w.set_attrs(attrs, sync=False)
        finally:
            w.close()


def abandon_all(writers, directory, attrs):
    """Close every file after a failed write, each with exactly the records written before
    it; ``attrs`` where there is still room for them, and the run's status (if in
    ``attrs``) patched in place where there is not."""
    for w in writers:
        w.abandon(attrs)
        path, status = directory / w.filename, attrs.get(layout.STATUS_ATTR)
        if (
            w.file is not None
            and status is not None
            and rundir.run_attribute(path, layout.STATUS_ATTR) != status
        ):
            netcdf.patch_text_attribute(path, layout.STATUS_ATTR, status)


def compress_all(writers, directory, warn):
    """Compress every closed file in ``directory``; ``warn`` of each that stays as it was
    written (complete, only larger)."""
    for w in writers:
        try:
            netcdf.compress(directory / w.filename)
        except (OSError, RuntimeError) as exc:
            warn(f"{w.filename} was not compressed: {exc}")

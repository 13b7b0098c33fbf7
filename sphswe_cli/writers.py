"""Output writers: one per file of a run, each with its schedule, variables and layout.

A writer is asked by the :class:`~.simulation.Simulation` whether its schedule is due at a
step and, if so, writes one record from the :class:`~.simulation.Frame` of that step. It
creates its file in a run directory (:meth:`Writer.create`) or continues one after a
checkpoint (:meth:`Writer.reopen`, which first drops the records written after the
checkpoint). File and variable names come from :mod:`.layout`, the list ``analyze`` reads.
"""

import time

import numpy as np

from . import core, layout
from .io import netcdf


class Writer:
    """One file of the run: ``filename``, a ``schedule`` and how to fill a record."""

    filename = None
    needs_depth = False  # does a record need the SPH depth at the particles?

    def __init__(self, schedule):
        self.schedule = schedule
        self.file = None
        self.seconds = 0.0

    @property
    def records(self):
        return self.file.n if self.file is not None else 0

    def create(self, directory, attrs, units, dtype):
        self.file = self._create(directory / self.filename, attrs, units, dtype)

    def reopen(self, directory, records):
        path = directory / self.filename
        netcdf.truncate_records(path, records)
        self.file = netcdf.Series.reopen(path)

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

    def __init__(self, schedule, *, optional, loops):
        super().__init__(schedule)
        self.optional = tuple(optional)
        self.loops = tuple(loops)

    def _create(self, path, attrs, units, dtype):
        return netcdf.diagnostics_file(path, attrs=attrs, u=units, optional=self.optional,
                                       loops=self.loops, kinds=core.LOOP_KINDS)

    def record(self, frame):  # the step number is every file's coordinate
        return {k: v for k, v in frame.diagnostics.items() if k != layout.STEP}


class TrajectoryWriter(Writer):
    """``trajectories.nc``: particle positions and the chosen fields, identity order."""

    filename = layout.TRAJECTORIES

    def __init__(self, schedule, *, fields, ids, mass, pv, dtype):
        super().__init__(schedule)
        self.fields = tuple(dict.fromkeys(("x", "y") + tuple(fields)))
        self.needs_depth = "depth" in self.fields
        self.ids, self.mass, self.pv, self.dtype = ids, mass, pv, dtype

    def _create(self, path, attrs, units, dtype):
        return netcdf.trajectory_file(path, ids=self.ids, mass=self.mass, pv=self.pv,
                                      fields=self.fields, attrs=attrs, u=units, dtype=dtype)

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

    def __init__(self, schedule, *, grid, fields, dtype):
        super().__init__(schedule)
        self.grid = grid
        self.fields = tuple(fields)
        self.dtype = dtype
        self.shepard = "depth" in self.fields
        self.needs_depth = self.shepard  # the number density comes with the depth

    def _create(self, path, attrs, units, dtype):
        return netcdf.grid_file(path, xg=self.grid.x, yg=self.grid.y, fields=self.fields,
                                attrs=attrs, u=units, dtype=dtype)

    def record(self, frame):
        f = frame.grid_fields_shepard if self.shepard else frame.grid_fields
        shape = self.grid.shape
        return {k: _as_dtype(f[self.SOURCES.get(k, k)].reshape(shape), self.dtype)
                for k in self.fields}


class LoopsWriter(Writer):
    """``loops.nc``: every loop's points on unwrapped coordinates, padded to a capacity."""

    filename = layout.LOOPS

    def __init__(self, schedule, *, loops, specs, dtype):
        super().__init__(schedule)
        self.loopset = loops
        self.specs = tuple(specs)
        self.capacity = loops.capacity()
        self.dtype = dtype

    def _create(self, path, attrs, units, dtype):
        return netcdf.loops_file(path, loops=self.specs, kinds=core.LOOP_KINDS,
                                 capacity=self.capacity, attrs=attrs, u=units, dtype=dtype)

    def record(self, frame):
        pts = self.loopset.points(frame.state)
        xs = np.full((len(pts), self.capacity), np.nan)
        ys = np.full((len(pts), self.capacity), np.nan)
        for i, (x, y, _, _) in enumerate(pts):
            xs[i, :x.size] = x
            ys[i, :y.size] = y
        return {"loop_x": _as_dtype(xs, self.dtype), "loop_y": _as_dtype(ys, self.dtype),
                layout.LOOP_NPOINTS: np.array([p[0].size for p in pts])}

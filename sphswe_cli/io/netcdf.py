"""CF-1.11 netCDF files of a run, written incrementally.

Three files share a run directory:

* ``trajectories.nc``: a CF discrete-sampling-geometry ``trajectory`` file in the orthogonal
  multidimensional layout ``(time, trajectory)``, unlimited time: x, y, u, v, depth per
  particle and frame; mass and pv per particle;
* ``grid.nc``: SPH-interpolated depth, u, v, relative vorticity and hq on a regular grid;
* ``diagnostics.nc``: the time series of energies, momenta, mass, ``omega_max*dt`` and the
  depth range; enstrophies and the quality measures when asked for; each loop's circulation
  (both forms), relative circulation, enclosed area and point count;
* ``loops.nc`` (scenes with loops): loop point positions per output frame.

The format is netCDF-3 (64-bit offset): a record is appended and the header's record count
synced after every frame, so a crash or Ctrl-C leaves a valid file holding every frame
written before it (HDF5-based netCDF-4 can be left unreadable by a kill).
"""

import functools
import hashlib
import os
import resource
import shutil
import struct

import netCDF4
import numpy as np
import xarray as xr

from .. import layout
from ..errors import InputError

FORMAT = "NETCDF3_64BIT_OFFSET"


#: bytes a file keeps free for its closing header (a frame that would eat into them is
#: refused before it is written)
RESERVE = 1 << 20
_UNCLOSABLE = []


class NoRoom(OSError):
    """A frame that would not fit on the disk or under the file-size limit."""


def room(path):
    """Bytes that may still be appended to ``path``: the free disk space there, and what
    the process's file-size limit (``ulimit -f``) leaves."""
    left = shutil.disk_usage(os.path.dirname(os.path.abspath(path))).free
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft != resource.RLIM_INFINITY:
        left = min(left, soft - os.path.getsize(path))
    return left


def unclosable():
    """How many files a failed write left open: the process should then end with
    ``os._exit`` (netCDF-C crashes if it tries to close them again at exit)."""
    return len(_UNCLOSABLE)


class Series:
    """A netCDF file with an unlimited ``time`` dimension, appended frame by frame.

    ``u`` is the run's :func:`units`.
    :meth:`reopen` continues an existing file (after :func:`truncate_records`).
    """

    def __init__(self, path, *, attrs, u, dims=(), dtype="f4"):
        self.path = path
        # CF standard names imply dimensional canonical units: a model in units "1" has none
        self.standard_names = dimensional(u)
        self.failed = False
        self.ds = netCDF4.Dataset(path, "w", format=FORMAT)
        self.dtype = dtype
        self.ds.setncatts({k: v for k, v in attrs.items() if v is not None})
        self.time = time_name(u)
        self.ds.createDimension(self.time, None)
        for name, size in dims:
            self.ds.createDimension(name, size)
        t = self.ds.createVariable(self.time, "f8", (self.time,))
        t.setncatts(time_attrs(u))
        step = self.ds.createVariable(layout.STEP, "i4", (self.time,))
        step.setncatts(
            {"long_name": "time step number of the record (0: the initial state)", "units": "1"}
        )
        self.n = 0

    @classmethod
    def reopen(cls, path):
        """An existing file opened to append after its last record."""
        self = cls.__new__(cls)
        self.path = path
        self.ds = netCDF4.Dataset(path, "a")
        self.dtype = None
        self.standard_names = True  # only used when creating variables
        self.failed = False
        self.time = _record_dimension(self.ds)
        self.n = len(self.ds.dimensions[self.time])
        return self

    def variable(self, name, dims, attrs, dtype=None, fill_value=None):
        v = self.ds.createVariable(name, dtype or self.dtype, dims, fill_value=fill_value)
        if not self.standard_names:  # CF tools read an axis as latitude/longitude: none
            attrs = {k: a for k, a in attrs.items() if k not in ("standard_name", "axis")}
        if dims[:1] == (self.time,):  # the step number is an auxiliary coordinate
            attrs = dict(
                attrs, coordinates=" ".join(filter(None, (attrs.get("coordinates"), layout.STEP)))
            )
        v.setncatts(attrs)
        return v

    @functools.cached_property
    def record_bytes(self):
        """Bytes one frame adds to the file (asked once the variables exist)."""
        size = 0
        for v in self.ds.variables.values():
            if v.dimensions[:1] == (self.time,):
                size += int(np.prod(v.shape[1:], dtype=np.int64)) * v.dtype.itemsize
        return size

    def append(self, t, values, step=None):
        """Write frame ``self.n`` at model time ``t`` and time step ``step``: ``values``
        maps variable names to arrays; then sync.

        A frame that would not fit (the free disk space, or the process's file-size limit,
        less :data:`RESERVE`) raises :class:`NoRoom` before anything is written; a write that
        fails all the same raises :class:`OSError` naming the file. Either way :attr:`n`
        counts the frames completely written."""
        i = self.n
        need = self.record_bytes + RESERVE
        left = room(self.path)
        if left < need:
            raise NoRoom(
                f"{self.path}: no room for frame {i} ({need - RESERVE:,} bytes, and "
                f"{RESERVE:,} kept in reserve; {max(left, 0):,} bytes left on the "
                "disk or under the file-size limit)"
            )
        try:
            self.ds[self.time][i] = t
            if step is not None and layout.STEP in self.ds.variables:  # older runs have none
                self.ds[layout.STEP][i] = step
            for name, a in values.items():
                self.ds[name][i] = a
            self.ds.sync()
        except RuntimeError as exc:  # netCDF-C's errors
            self.failed = True
            raise OSError(f"{self.path}: {exc}") from None
        self.n += 1

    def set_attrs(self, attrs, sync=True):
        try:
            self.ds.setncatts({k: v for k, v in attrs.items() if v is not None})
            if sync:
                self.ds.sync()
        except RuntimeError as exc:
            raise OSError(f"{self.path}: {exc}") from None

    def abandon(self, attrs):
        """Close after a failed write, the file holding exactly the frames before it.

        ``attrs`` (the run's status) are written only where :data:`RESERVE` bytes are still
        free (a growing header may move the data). netCDF-C cannot close a file whose write
        failed (a second attempt crashes the process), so such a file is left open (see
        :func:`unclosable`) with its header's record count set back, in place, to the frames
        completely written."""
        if not self.failed:
            try:
                if room(self.path) >= RESERVE:
                    self.set_attrs(attrs, sync=False)
                self.ds.close()
            except OSError:
                self.failed = True
        if self.failed:
            _UNCLOSABLE.append(self.ds)
        try:
            with open(self.path, "r+b") as f:
                magic = f.read(4)
                if magic[:3] == b"CDF" and magic[3] in (1, 2):  # 32-bit record count
                    f.write(struct.pack(">i", self.n))
        except OSError:
            pass

    def close(self):
        if self.ds.isopen():
            self.ds.close()


DIMENSIONLESS = "1"

# a quantity's dimensions as (power of length, power of time)
_DIMENSIONS = {
    "length": (1, 0),
    "velocity": (1, -1),
    "area": (2, 0),
    "volume": (3, 0),
    "rate": (0, -1),
    "pv": (-1, -1),
    "energy": (5, -2),
    "energy_H": (2, -2),
    "momentum": (4, -1),
    "momentum_plain": (1, -1),
    "circulation": (2, -1),
    "volume_pv": (2, -1),
    "volume_pv2": (1, -2),
}


def _power(unit, p):
    if unit == DIMENSIONLESS or p == 0:
        return ""
    return unit if p == 1 else f"{unit}{p}"


def units(length, time, calendar=False):
    """CF unit strings of the run's quantities.

    ``length`` and ``time`` are single UDUNITS symbols or names (``m``, ``km``, ``s``,
    ``day``; checked by the scenario), or ``"1"`` for a dimensionless model, in which case
    that unit drops out of every product. The time coordinate is plain model time in the
    time unit; with ``calendar`` a dimensional one is a CF time counted from 2000-01-01 (a
    dimensionless one has no reference date, and is named ``t``).
    """
    out = {}
    for name, (pl, pt) in _DIMENSIONS.items():
        parts = [s for s in (_power(length, pl), _power(time, pt)) if s]
        out[name] = " ".join(parts) or DIMENSIONLESS
    if calendar and time != DIMENSIONLESS:
        out["time_coordinate"] = f"{time} since 2000-01-01 00:00:00"
    else:
        out["time_coordinate"] = time
    out["time_dimension"] = "t" if calendar and time == DIMENSIONLESS else "time"
    return out


def time_name(u):
    """The record dimension's (and time coordinate's) name: ``time``, except for a
    dimensionless model in calendar mode, ``t`` (CF tools take a ``time`` dimension for a
    CF time, which needs a reference date). :func:`open_dataset` names both ``time``."""
    return u["time_dimension"]


def time_attrs(u):
    """The time coordinate's attributes: a CF calendar time counted from 2000-01-01, or a
    plain model time in the run's time unit (which xarray leaves as numbers)."""
    units = u["time_coordinate"]
    if " since " in units:
        return {
            "standard_name": "time",
            "long_name": "model time",
            "units": units,
            "calendar": "standard",
            "units_metadata": "leap_seconds: none",
            "axis": "T",
        }
    return {
        "long_name": "model time" + (" (dimensionless)" if units == DIMENSIONLESS else ""),
        "units": units,
    }


def _record_dimension(ds):
    return next(name for name, d in ds.dimensions.items() if d.isunlimited())


def open_dataset(path, **kwargs):
    """A run file opened with xarray (times not decoded), the time dimension named
    ``time`` whatever the units; :class:`InputError` if it cannot be read."""

    try:
        ds = xr.open_dataset(path, decode_times=False, **kwargs)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    if "t" in ds.dims and "time" not in ds.variables and "time" not in ds.dims:
        ds = ds.rename({"t": "time"})
    return ds


def dimensional(u):
    """Whether the units ``u`` of :func:`units` have both a length and a time."""
    return u["length"] != DIMENSIONLESS and u["rate"] != DIMENSIONLESS


def trajectory_file(path, *, ids, mass, pv, fields, attrs, u, dtype):
    """Open ``trajectories.nc`` and write the per-particle constants."""
    s = Series(
        path,
        attrs=dict(attrs, featureType="trajectory"),
        u=u,
        dims=[("trajectory", ids.size)],
        dtype=dtype,
    )
    tid = s.variable(
        "trajectory",
        ("trajectory",),
        {"cf_role": "trajectory_id", "long_name": "particle identity"},
        dtype="i4",
    )
    tid[:] = ids
    coords = f"{s.time} x y"
    spec = {
        "x": {
            "standard_name": "projection_x_coordinate",
            "long_name": "particle position along x (folded into the periodic box)",
            "units": u["length"],
        },
        "y": {
            "standard_name": "projection_y_coordinate",
            "long_name": "particle position along y (folded into the periodic box)",
            "units": u["length"],
        },
        "u": {
            "standard_name": "sea_water_x_velocity",
            "long_name": "particle velocity U, x",
            "units": u["velocity"],
            "coordinates": coords,
        },
        "v": {
            "standard_name": "sea_water_y_velocity",
            "long_name": "particle velocity U, y",
            "units": u["velocity"],
            "coordinates": coords,
        },
        "depth": {
            "standard_name": "sea_floor_depth_below_sea_surface",
            "long_name": "SPH layer depth h(X_k), equation (3.2)",
            "units": u["length"],
            "coordinates": coords,
        },
    }
    for name in ("x", "y"):  # positions always: they locate every other field
        s.variable(name, (s.time, "trajectory"), spec[name])
    for name in fields:
        if name not in ("x", "y"):
            s.variable(name, (s.time, "trajectory"), spec[name])
    m = s.variable(
        "mass",
        ("trajectory",),
        {"long_name": "particle mass m_k (a fluid volume: depth times area)", "units": u["volume"]},
        dtype="f8",
    )
    m[:] = mass
    q = s.variable(
        "pv",
        ("trajectory",),
        {
            "long_name": "potential vorticity label q_k = (zeta0 + f0) / h at t = 0",
            "units": u["pv"],
        },
        dtype="f8",
    )
    q[:] = pv
    s.ds.sync()
    return s


def grid_file(path, *, xg, yg, fields, attrs, u, dtype):
    """Open ``grid.nc`` with its coordinates."""
    s = Series(path, attrs=attrs, u=u, dims=[("y", yg.size), ("x", xg.size)], dtype=dtype)
    x = s.variable(
        "x",
        ("x",),
        {
            "standard_name": "projection_x_coordinate",
            "long_name": "x coordinate of grid cell centres",
            "units": u["length"],
            "axis": "X",
        },
        dtype="f8",
    )
    x[:] = xg
    y = s.variable(
        "y",
        ("y",),
        {
            "standard_name": "projection_y_coordinate",
            "long_name": "y coordinate of grid cell centres",
            "units": u["length"],
            "axis": "Y",
        },
        dtype="f8",
    )
    y[:] = yg
    spec = {
        "depth": {
            "standard_name": "sea_floor_depth_below_sea_surface",
            "long_name": "Shepard-normalised SPH depth h(x) / sum_j W_j(x)/n_j, n_j the "
            "number density at particle j (free of the kernel's lattice "
            "ripple)",
            "units": u["length"],
        },
        "depth_sph": {
            "long_name": "the model's SPH depth h(x) = sum_j m_j W_j(x), equation (3.2)",
            "units": u["length"],
        },
        "u": {
            "standard_name": "sea_water_x_velocity",
            "long_name": "interpolated velocity u(x), equation (3.4), x",
            "units": u["velocity"],
        },
        "v": {
            "standard_name": "sea_water_y_velocity",
            "long_name": "interpolated velocity u(x), equation (3.4), y",
            "units": u["velocity"],
        },
        "vorticity": {
            "standard_name": "ocean_relative_vorticity",
            "long_name": "relative vorticity of the interpolated velocity, curl u",
            "units": u["rate"],
        },
        "hq": {
            "long_name": "SPH interpolated sum_k q_k m_k W (equals curl u + f0 at t = 0)",
            "units": u["rate"],
        },
    }
    for name in fields:
        s.variable(name, (s.time, "y", "x"), spec[name])
    s.ds.sync()
    return s


def diagnostics_file(path, *, attrs, u, optional=(), loops=(), kinds=()):
    """``loops``: a (kind, name) per loop; adds the ``loop`` dimension and its series."""
    dims = [("loop", len(loops))] if loops else []
    s = Series(path, attrs=attrs, u=u, dims=dims)
    table = dict(layout.DIAGNOSTIC_VARIABLES)
    for group in optional:
        table.update(layout.OPTIONAL_DIAGNOSTICS[group])
    for name, (spec, dtype) in table.items():
        spec = dict(spec)
        spec["units"] = u.get(spec["units"], spec["units"])
        s.variable(name, (s.time,), spec, dtype=dtype)
    if loops:
        _loop_coordinate(s, loops, kinds)
        for name, spec in layout.LOOP_DIAGNOSTICS.items():
            spec = dict(spec, units=u[spec["units"]])
            s.variable(name, (s.time, "loop"), spec, dtype="f8")
        s.variable(
            layout.LOOP_NPOINTS,
            (s.time, "loop"),
            {"long_name": "points on the loop", "units": "1"},
            dtype="i4",
        )
        s.variable(
            layout.LOOP_STATUS,
            (s.time, "loop"),
            {
                "long_name": "health of the loop (0: healthy)",
                "flag_masks": np.array(list(layout.LOOP_FLAGS.values()), dtype="i4"),
                "flag_meanings": " ".join(layout.LOOP_FLAGS),
                "valid_range": np.array([0, sum(layout.LOOP_FLAGS.values())], dtype="i4"),
            },
            dtype="i4",
        )
    s.ds.sync()
    return s


def _loop_coordinate(s, loops, kinds):
    """``loops``: (kind, name) per loop; ``kinds``: every kind, in flag-value order."""
    lp = s.variable(
        "loop", ("loop",), {"long_name": "loop index (scenario order)", "units": "1"}, dtype="i4"
    )
    lp[:] = np.arange(len(loops))
    kind = s.variable(
        layout.LOOP_KIND,
        ("loop",),
        {
            "long_name": "kind of loop",
            "flag_values": np.arange(len(kinds), dtype="i4"),
            "flag_meanings": " ".join(kinds),
        },
        dtype="i4",
    )
    kind[:] = [kinds.index(k) for k, _ in loops]
    s.set_attrs({layout.LOOP_NAMES_ATTR: layout.encode_loop_names([n for _, n in loops])})


def loops_file(path, *, loops, kinds, capacity, attrs, u, dtype):
    """Open ``loops.nc``: loop point positions per output frame, padded to ``capacity``."""
    s = Series(
        path, attrs=attrs, u=u, dims=[("loop", len(loops)), ("loop_point", capacity)], dtype=dtype
    )
    _loop_coordinate(s, loops, kinds)
    fill = np.float32(np.nan) if dtype == "f4" else np.float64(np.nan)
    for name, axis in (("loop_x", "x"), ("loop_y", "y")):
        s.variable(
            name,
            (s.time, "loop", "loop_point"),
            {
                "standard_name": f"projection_{axis}_coordinate",
                "long_name": f"loop point {axis}, unwrapped (not folded into the box)",
                "units": u["length"],
            },
            dtype=dtype,
            fill_value=fill,
        )
    s.variable(
        layout.LOOP_NPOINTS,
        (s.time, "loop"),
        {"long_name": "points on the loop", "units": "1"},
        dtype="i4",
    )
    s.ds.sync()
    return s


def as_dtype(a, dtype):
    return np.asarray(a, dtype=np.float32 if dtype == "f4" else np.float64)


def _copy(src, dst, records=None, options=lambda var, time: {}):
    """Copy the attributes, dimensions and variables of ``src`` into ``dst``: of record
    variables the first ``records`` records (all if ``None``). ``options(var, time)`` gives
    extra ``createVariable`` arguments for each variable (compression, chunks)."""
    dst.setncatts({k: src.getncattr(k) for k in src.ncattrs()})
    for name, dim in src.dimensions.items():
        dst.createDimension(name, None if dim.isunlimited() else len(dim))
    time = _record_dimension(src)
    for name, var in src.variables.items():
        var.set_auto_maskandscale(False)
        attrs = {k: var.getncattr(k) for k in var.ncattrs()}
        fill = attrs.pop("_FillValue", None)
        out = dst.createVariable(
            name, var.dtype, var.dimensions, fill_value=fill, **options(var, time)
        )
        out.set_auto_maskandscale(False)
        out.setncatts(attrs)
        if var.dimensions[:1] == (time,):
            n = var.shape[0] if records is None else records
            if n > 0:
                out[:n] = var[:n]
        else:
            out[...] = var[...]


def truncate_records(path, n):
    """Keep the first ``n`` records of a file (what a checkpoint saw), dropping any written
    after it: the file is copied, up to record ``n``, into a temporary file that replaces
    it (netCDF-3 cannot shrink a record dimension in place), as netCDF-3 even where it was
    compressed to netCDF-4."""
    with netCDF4.Dataset(path) as src:
        time = _record_dimension(src)
        if len(src.dimensions[time]) == n and src.data_model == FORMAT:
            return
        if len(src.dimensions[time]) < n:
            raise ValueError(
                f"{path} holds {len(src.dimensions[time])} records, fewer "
                f"than the {n} its checkpoint saw"
            )
        tmp = f"{path}.truncating"
        # always netCDF-3: a compressed (netCDF-4) file that is extended goes back to the
        # format a crash cannot corrupt, and is compressed again when the run completes
        with netCDF4.Dataset(tmp, "w", format=FORMAT) as dst:
            _copy(src, dst, records=n)
        os.replace(tmp, path)


CHUNK_BYTES = 1 << 20


def compress(path, level=4):
    """Rewrite the file ``path`` as netCDF-4, every variable deflated (zlib ``level``) with
    the shuffle filter, record variables chunked in whole frames of about
    :data:`CHUNK_BYTES`; atomically (a temporary file, then renamed), and only where the
    result is smaller. Returns ``(bytes before, bytes after)``."""

    def options(var, time):
        if not var.dimensions:
            return {}
        chunks = None
        if var.dimensions[:1] == (time,):  # whole frames, about CHUNK_BYTES a chunk
            rest = list(var.shape[1:])
            frame = max(int(np.prod(rest, dtype=np.int64)) * var.dtype.itemsize, 1)
            chunks = [max(1, min(CHUNK_BYTES // frame, max(var.shape[0], 1)))] + rest
        return {"zlib": True, "complevel": level, "shuffle": True, "chunksizes": chunks}

    before = os.path.getsize(path)
    tmp = f"{path}.compressing"
    try:
        with netCDF4.Dataset(path) as src, netCDF4.Dataset(tmp, "w", format="NETCDF4") as dst:
            _copy(src, dst, options=options)
        if os.path.getsize(tmp) < before:  # a small file gains nothing: it stays netCDF-3
            os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return before, os.path.getsize(path)


# -- the classic (netCDF-3) header, read directly ---------------------------------------------

_NC_TYPE_SIZE = {1: 1, 2: 1, 3: 2, 4: 4, 5: 4, 6: 8, 7: 1, 8: 2, 9: 4, 10: 8, 11: 8}


class _Header:
    """What :func:`classic_header` reads of a netCDF-3 file: ``numrecs``, the byte offset
    of every global attribute's element count (``gatt_offsets``: name -> (offset, type,
    count)), where the fixed data end (``fixed_end``), and where the records begin and how
    long each is (``rec_begin``, ``rec_size``)."""

    def __init__(self):
        self.numrecs = 0
        self.gatt_offsets = {}
        self.fixed_end = 0
        self.rec_begin = None
        self.rec_size = 0

    def data_end(self, records=None):
        """The bytes the file must hold for its first ``records`` records (all)."""
        n = self.numrecs if records is None else records
        if self.rec_begin is None or n <= 0:
            return self.fixed_end
        return max(self.fixed_end, self.rec_begin + n * self.rec_size)


def classic_header(buf):
    """Parse a netCDF-3 header (CDF-1, CDF-2 or CDF-5) from ``buf``; ``None`` for any other
    format (netCDF-4 / HDF5). Raises ``ValueError`` where the header itself is malformed."""
    if len(buf) < 4 or buf[:3] != b"CDF" or buf[3] not in (1, 2, 5):
        return None
    version = buf[3]
    wide = version == 5  # 64-bit counts
    pos = 4

    def take(n):
        nonlocal pos
        if pos + n > len(buf):
            raise ValueError("the header is cut short")
        out = buf[pos : pos + n]
        pos += n
        return out

    def count():
        return struct.unpack(">q" if wide else ">i", take(8 if wide else 4))[0]

    def tag():
        return struct.unpack(">i", take(4))[0]

    def name():
        n = count()
        if n < 0 or n > 1 << 16:
            raise ValueError("a name of impossible length")
        text = take(n)
        take((-n) % 4)
        return text.decode("utf-8", "replace")

    def attrs(record=None):
        t = tag()
        n = count()
        if t == 0 and n == 0:
            return
        if t != 0x0C or n < 0:
            raise ValueError("an attribute list without its tag")
        for _ in range(n):
            key = name()
            nc_type = tag()
            if nc_type not in _NC_TYPE_SIZE:
                raise ValueError(f"attribute {key!r} of unknown type {nc_type}")
            at = pos
            nelems = count()
            size = nelems * _NC_TYPE_SIZE[nc_type]
            if nelems < 0 or size > len(buf):
                raise ValueError(f"attribute {key!r} of impossible size")
            take(size + (-size) % 4)
            if record is not None:
                record[key] = (at, nc_type, nelems)

    h = _Header()
    numrecs = count()
    streaming = numrecs == -1
    h.numrecs = max(numrecs, 0)
    t, n = tag(), count()
    dims = []
    if not (t == 0 and n == 0):
        if t != 0x0A or n < 0:
            raise ValueError("a dimension list without its tag")
        for _ in range(n):
            name()
            dims.append(count())
    attrs(h.gatt_offsets)
    t, n = tag(), count()
    fixed_end, rec_begin, rec_size, rec_vars = pos, None, 0, []
    if not (t == 0 and n == 0):
        if t != 0x0B or n < 0:
            raise ValueError("a variable list without its tag")
        for _ in range(n):
            name()
            ndims = count()
            ids = [count() for _ in range(max(ndims, 0))]
            attrs()
            tag()  # type
            vsize = count()
            begin = struct.unpack(
                ">q" if version in (2, 5) else ">i", take(8 if version in (2, 5) else 4)
            )[0]
            if any(i < 0 or i >= len(dims) for i in ids):
                raise ValueError("a variable over an unknown dimension")
            if ids and dims[ids[0]] == 0:  # a record variable
                rec_vars.append(vsize)
                rec_begin = begin if rec_begin is None else min(rec_begin, begin)
                rec_size += vsize
            else:
                fixed_end = max(fixed_end, begin + vsize)
    h.fixed_end = max(fixed_end, pos)
    if rec_vars and not streaming:
        h.rec_begin, h.rec_size = rec_begin, rec_size
    return h


def _read_header(path, limit=1 << 24):
    with open(path, "rb") as f:
        head = f.read(4096)
        h = None
        while True:
            try:
                h = classic_header(head)
                break
            except ValueError as exc:
                if "cut short" not in str(exc) or len(head) >= min(limit, os.path.getsize(path)):
                    raise
                head += f.read(len(head))
    return h


def classic_shortfall(path, records=None):
    """``None`` where ``path`` holds all the data its header promises for its first
    ``records`` records (all of them), or is not netCDF-3; else what is wrong, in words: a
    header cut short or malformed, fewer records than asked for, or data that end before
    the records the header counts."""
    try:
        h = _read_header(path)
    except ValueError as exc:
        return f"its netCDF header is malformed ({exc})"
    except OSError as exc:
        return f"it cannot be read ({exc.strerror})"
    if h is None:
        return None
    if records is not None and h.numrecs < records:
        return f"it holds {h.numrecs} records where {records} were written"
    size = os.path.getsize(path)
    need = h.data_end(records)
    if size < need:
        return (
            f"its header counts {h.numrecs} records, which need {need:,} bytes, "
            f"and it holds {size:,} (truncated)"
        )
    return None


def record_digest(ds, i):
    """SHA-256 (hex) of record ``i`` of an open netCDF dataset ``ds``: every variable along
    the record dimension, by name, values as stored (any byte order, netCDF-3 or -4 alike)."""
    time = _record_dimension(ds)
    h = hashlib.sha256()
    for name in sorted(ds.variables):
        var = ds.variables[name]
        if var.dimensions[:1] != (time,):
            continue
        mask, scale = var.mask, var.scale
        var.set_auto_maskandscale(False)
        try:
            a = np.asarray(var[i])
        finally:
            var.set_auto_mask(mask)
            var.set_auto_scale(scale)
        a = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<"))
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def patch_text_attribute(path, key, value):
    """Rewrite the global text attribute ``key`` of a closed netCDF-3 file in place, where
    the new ``value`` fits in the bytes the old one takes (padded to 4): the run status of
    a file that no room is left to rewrite. Returns whether it was written."""
    try:
        h = _read_header(path)
    except (OSError, ValueError):
        return False
    if h is None or key not in h.gatt_offsets:
        return False
    at, nc_type, nelems = h.gatt_offsets[key]
    raw = value.encode("utf-8")
    wide = False
    with open(path, "rb") as f:
        wide = f.read(4)[3] == 5
    width = 8 if wide else 4
    room = nelems + (-nelems) % 4
    if nc_type != 2 or len(raw) > room:
        return False
    try:
        with open(path, "r+b") as f:
            f.seek(at)
            f.write(struct.pack(">q" if wide else ">i", len(raw)))
            f.seek(at + width)
            f.write(raw + b"\0" * (room - len(raw)))
    except OSError:
        return False
    return True

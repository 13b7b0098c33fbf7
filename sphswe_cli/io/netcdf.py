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

import os

import numpy as np

from .. import layout

FORMAT = "NETCDF3_64BIT_OFFSET"


class Series:
    """A netCDF file with an unlimited ``time`` dimension, appended frame by frame.

    :meth:`reopen` continues an existing file (after :func:`truncate_records`).
    """

    def __init__(self, path, *, attrs, time_units, dims=(), dtype="f4"):
        import netCDF4

        self.path = path
        self.ds = netCDF4.Dataset(path, "w", format=FORMAT)
        self.dtype = dtype
        self.ds.setncatts({k: v for k, v in attrs.items() if v is not None})
        self.ds.createDimension("time", None)
        for name, size in dims:
            self.ds.createDimension(name, size)
        t = self.ds.createVariable("time", "f8", ("time",))
        t.setncatts({"standard_name": "time", "long_name": "model time", "units": time_units,
                     "calendar": "standard", "units_metadata": "leap_seconds: none",
                     "axis": "T"})
        self.n = 0

    @classmethod
    def reopen(cls, path):
        """An existing file opened to append after its last record."""
        import netCDF4

        self = cls.__new__(cls)
        self.path = path
        self.ds = netCDF4.Dataset(path, "a")
        self.dtype = None
        self.n = len(self.ds.dimensions["time"])
        return self

    def variable(self, name, dims, attrs, dtype=None):
        v = self.ds.createVariable(name, dtype or self.dtype, dims)
        v.setncatts(attrs)
        return v

    def append(self, t, values):
        """Write frame ``self.n``: ``values`` maps variable names to arrays; then sync."""
        i = self.n
        self.ds["time"][i] = t
        for name, a in values.items():
            self.ds[name][i] = a
        self.n += 1
        self.ds.sync()

    def set_attrs(self, attrs, sync=True):
        self.ds.setncatts({k: v for k, v in attrs.items() if v is not None})
        if sync:
            self.ds.sync()

    def close(self):
        if self.ds.isopen():
            self.ds.close()


def units(length, time):
    """CF unit strings of the run's quantities."""
    return {
        "length": length,
        "velocity": f"{length} {time}-1",
        "area": f"{length}2",
        "volume": f"{length}3",
        "rate": f"{time}-1",
        "pv": f"{length}-1 {time}-1",
        "energy": f"{length}5 {time}-2",
        "energy_H": f"{length}2 {time}-2",
        "momentum": f"{length}4 {time}-1",
        "momentum_plain": f"{length} {time}-1",
        "time_since": f"{time} since 2000-01-01 00:00:00",
        "circulation": f"{length}2 {time}-1",
        "volume_pv": f"{length}2 {time}-1",
        "volume_pv2": f"{length} {time}-2",
    }


def trajectory_file(path, *, ids, mass, pv, fields, attrs, u, dtype):
    """Open ``trajectories.nc`` and write the per-particle constants."""
    s = Series(path, attrs=dict(attrs, featureType="trajectory"), time_units=u["time_since"],
               dims=[("trajectory", ids.size)], dtype=dtype)
    tid = s.variable("trajectory", ("trajectory",), {
        "cf_role": "trajectory_id", "long_name": "particle identity"}, dtype="i4")
    tid[:] = ids
    coords = "time x y"
    spec = {
        "x": {"standard_name": "projection_x_coordinate",
              "long_name": "particle position along x (folded into the periodic box)",
              "units": u["length"]},
        "y": {"standard_name": "projection_y_coordinate",
              "long_name": "particle position along y (folded into the periodic box)",
              "units": u["length"]},
        "u": {"standard_name": "sea_water_x_velocity", "long_name": "particle velocity U, x",
              "units": u["velocity"], "coordinates": coords},
        "v": {"standard_name": "sea_water_y_velocity", "long_name": "particle velocity U, y",
              "units": u["velocity"], "coordinates": coords},
        "depth": {"standard_name": "sea_floor_depth_below_sea_surface",
                  "long_name": "SPH layer depth h(X_k), equation (3.2)",
                  "units": u["length"], "coordinates": coords},
    }
    for name in ("x", "y"):  # positions always: they locate every other field
        s.variable(name, ("time", "trajectory"), spec[name])
    for name in fields:
        if name not in ("x", "y"):
            s.variable(name, ("time", "trajectory"), spec[name])
    m = s.variable("mass", ("trajectory",), {
        "long_name": "particle mass m_k (a fluid volume: depth times area)",
        "units": u["volume"]}, dtype="f8")
    m[:] = mass
    q = s.variable("pv", ("trajectory",), {
        "long_name": "potential vorticity label q_k = (zeta0 + f0) / h at t = 0",
        "units": u["pv"]}, dtype="f8")
    q[:] = pv
    s.ds.sync()
    return s


def grid_file(path, *, xg, yg, fields, attrs, u, dtype):
    """Open ``grid.nc`` with its coordinates."""
    s = Series(path, attrs=attrs, time_units=u["time_since"],
               dims=[("y", yg.size), ("x", xg.size)], dtype=dtype)
    x = s.variable("x", ("x",), {"standard_name": "projection_x_coordinate",
                                 "long_name": "x coordinate of grid cell centres",
                                 "units": u["length"], "axis": "X"}, dtype="f8")
    x[:] = xg
    y = s.variable("y", ("y",), {"standard_name": "projection_y_coordinate",
                                 "long_name": "y coordinate of grid cell centres",
                                 "units": u["length"], "axis": "Y"}, dtype="f8")
    y[:] = yg
    spec = {
        "depth": {"standard_name": "sea_floor_depth_below_sea_surface",
                  "long_name": "Shepard-normalised SPH depth h(x) / sum_j W_j(x)/n_j, n_j the "
                               "number density at particle j (free of the kernel's lattice "
                               "ripple)", "units": u["length"]},
        "depth_sph": {"long_name": "the model's SPH depth h(x) = sum_j m_j W_j(x), equation "
                                   "(3.2)", "units": u["length"]},
        "u": {"standard_name": "sea_water_x_velocity",
              "long_name": "interpolated velocity u(x), equation (3.4), x",
              "units": u["velocity"]},
        "v": {"standard_name": "sea_water_y_velocity",
              "long_name": "interpolated velocity u(x), equation (3.4), y",
              "units": u["velocity"]},
        "vorticity": {"standard_name": "ocean_relative_vorticity",
                      "long_name": "relative vorticity of the interpolated velocity, curl u",
                      "units": u["rate"]},
        "hq": {"long_name": "SPH interpolated sum_k q_k m_k W (equals curl u + f0 at t = 0)",
               "units": u["rate"]},
    }
    for name in fields:
        s.variable(name, ("time", "y", "x"), spec[name])
    s.ds.sync()
    return s


def diagnostics_file(path, *, attrs, u, optional=(), loops=(), kinds=()):
    """``loops``: a (kind, name) per loop; adds the ``loop`` dimension and its series."""
    dims = [("loop", len(loops))] if loops else []
    s = Series(path, attrs=attrs, time_units=u["time_since"], dims=dims)
    table = dict(layout.DIAGNOSTIC_VARIABLES)
    for group in optional:
        table.update(layout.OPTIONAL_DIAGNOSTICS[group])
    for name, (spec, dtype) in table.items():
        spec = dict(spec)
        spec["units"] = u.get(spec["units"], spec["units"])
        s.variable(name, ("time",), spec, dtype=dtype)
    if loops:
        _loop_coordinate(s, loops, kinds)
        for name, spec in layout.LOOP_DIAGNOSTICS.items():
            spec = dict(spec, units=u[spec["units"]])
            s.variable(name, ("time", "loop"), spec, dtype="f8")
        s.variable(layout.LOOP_NPOINTS, ("time", "loop"), {"long_name": "points on the loop",
                                                           "units": "1"}, dtype="i4")
    s.ds.sync()
    return s


def _loop_coordinate(s, loops, kinds):
    """``loops``: (kind, name) per loop; ``kinds``: every kind, in flag-value order."""
    lp = s.variable("loop", ("loop",), {"long_name": "loop index (scenario order)",
                                        "units": "1"}, dtype="i4")
    lp[:] = np.arange(len(loops))
    kind = s.variable(layout.LOOP_KIND, ("loop",), {
        "long_name": "kind of loop", "flag_values": np.arange(len(kinds), dtype="i4"),
        "flag_meanings": " ".join(kinds)}, dtype="i4")
    kind[:] = [kinds.index(k) for k, _ in loops]
    s.set_attrs({layout.LOOP_NAMES_ATTR: layout.encode_loop_names([n for _, n in loops])})


def loops_file(path, *, loops, kinds, capacity, attrs, u, dtype):
    """Open ``loops.nc``: loop point positions per output frame, padded to ``capacity``."""
    s = Series(path, attrs=attrs, time_units=u["time_since"],
               dims=[("loop", len(loops)), ("loop_point", capacity)], dtype=dtype)
    _loop_coordinate(s, loops, kinds)
    fill = np.float32(np.nan) if dtype == "f4" else np.float64(np.nan)
    for name, axis in (("loop_x", "x"), ("loop_y", "y")):
        v = s.ds.createVariable(name, dtype, ("time", "loop", "loop_point"), fill_value=fill)
        v.setncatts({"standard_name": f"projection_{axis}_coordinate",
                     "long_name": f"loop point {axis}, unwrapped (not folded into the box)",
                     "units": u["length"]})
    s.variable(layout.LOOP_NPOINTS, ("time", "loop"), {"long_name": "points on the loop",
                                                       "units": "1"}, dtype="i4")
    s.ds.sync()
    return s


def as_dtype(a, dtype):
    return np.asarray(a, dtype=np.float32 if dtype == "f4" else np.float64)


def truncate_records(path, n):
    """Keep the first ``n`` records of a file (what a checkpoint saw), dropping any written
    after it: the file is copied, up to record ``n``, into a temporary file that replaces
    it (netCDF-3 cannot shrink a record dimension in place)."""
    import netCDF4

    with netCDF4.Dataset(path) as src:
        if len(src.dimensions["time"]) == n:
            return
        if len(src.dimensions["time"]) < n:
            raise ValueError(f"{path} holds {len(src.dimensions['time'])} records, fewer "
                             f"than the {n} its checkpoint saw")
        tmp = f"{path}.truncating"
        with netCDF4.Dataset(tmp, "w", format=src.data_model) as dst:
            dst.setncatts({k: src.getncattr(k) for k in src.ncattrs()})
            for name, dim in src.dimensions.items():
                dst.createDimension(name, None if dim.isunlimited() else len(dim))
            for name, var in src.variables.items():
                var.set_auto_maskandscale(False)
                attrs = {k: var.getncattr(k) for k in var.ncattrs()}
                fill = attrs.pop("_FillValue", None)
                out = dst.createVariable(name, var.dtype, var.dimensions, fill_value=fill)
                out.set_auto_maskandscale(False)
                out.setncatts(attrs)
                if var.dimensions[:1] != ("time",):
                    out[:] = var[:]
                elif n > 0:
                    out[:n] = var[:n]
        os.replace(tmp, path)

"""Reading a run from Python: :func:`open_run` (exported as ``sphswe_cli.open_run``).

Reads the files alone (never the core), lazily with xarray.
"""

from pathlib import Path

import numpy as np

from . import layout, rundir
from .io import netcdf
from .scenario import yaml12


def _flatten(d, prefix=""):
    out = {}
    for k, v in (d or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _attr_value(v):
    """A value netCDF/xarray attributes can hold (lists of numbers stay arrays)."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, (int, float, str)):
        return v
    if (
        isinstance(v, list)
        and v
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ):
        return np.asarray(v)
    return yaml12.dump(v).strip()


def unwrap(folded, box):
    """Positions followed across the periodic edges: ``folded`` (time first) in ``[0,
    box)``, each step's displacement taken as its minimum image. Valid while no particle
    moves more than half the box between two frames (true at any sensible output
    cadence)."""
    x = np.asarray(folded, float)
    if x.shape[0] < 2:
        return x.copy()
    d = np.diff(x, axis=0)
    d -= box * np.round(d / box)
    return np.concatenate([x[:1], x[:1] + np.cumsum(d, axis=0)])


class Run(dict):
    """The datasets of a run by file (``diagnostics``, ``trajectories``, ``grid``,
    ``loops``: those it has), each with the resolved scenario as ``scenario.*`` attributes.
    ``run.scenario`` is the scenario as a mapping, ``run.path`` the directory read. Close
    with :meth:`close` or use as a context manager."""

    def __init__(self, path, datasets, scenario):
        super().__init__(datasets)
        self.path = path
        self.scenario = scenario

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def close(self):
        for ds in self.values():
            ds.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_run(path):
    """Open the run at ``path`` (``RUN/``, or ``RUN.partial/`` of a run still going or
    stopped) with xarray.

    Returns a :class:`Run`: a mapping from ``"diagnostics"``, ``"trajectories"``,
    ``"grid"``, ``"loops"`` (the files it has) to lazily loaded ``xarray.Dataset``\\ s. Every
    dataset's time dimension is ``time`` (also for a dimensionless run) and carries the
    scenario's values as attributes named by their keys (``ds.attrs["scenario.physics.f0"]``).
    The trajectories gain ``x_unwrapped``, ``y_unwrapped``: the particles followed across the
    periodic edges (see :func:`unwrap`), so that paths can be drawn and displacements taken.
    """
    files = rundir.find_run(path)
    rundir.verify_once(files)  # a damaged file is named, never read
    datasets = {}
    for name in layout.RUN_FILES:
        if (files / name).exists():
            datasets[Path(name).stem] = netcdf.open_dataset(files / name)
    scenario = {}
    first = next(iter(datasets.values()))
    try:
        scenario = yaml12.load(first.attrs.get(layout.SCENARIO_ATTR, "")) or {}
    except Exception:
        scenario = {}
    flat = {f"scenario.{k}": _attr_value(v) for k, v in _flatten(scenario).items()}
    for key, ds in datasets.items():
        ds.attrs.update(flat)
        if key == "trajectories" and "x" in ds:
            domain = scenario.get("domain") or {}
            for axis, side in (("x", domain.get("Lx", 1.0)), ("y", domain.get("Ly", 1.0))):
                values = unwrap(ds[axis].values, float(side))
                datasets[key] = ds = ds.assign(
                    {
                        f"{axis}_unwrapped": (
                            ds[axis].dims,
                            values,
                            {
                                "long_name": f"particle position along {axis}, followed across the "
                                "periodic edges",
                                "units": ds[axis].attrs.get("units", ""),
                            },
                        )
                    }
                )
    return Run(str(files), datasets, scenario)

"""The layout of a run directory: file names, field names and diagnostic variables.

One list of names that the writers (:mod:`.writers`), the scenario schema and ``analyze``
all read, so that they cannot drift apart. Pure Python: ``analyze`` imports it without the
numerical core.

A run directory ``RUN/`` (``RUN.partial/`` while it runs) holds:

* :data:`DIAGNOSTICS` — the time series of energies, momenta, mass and the rest;
* :data:`TRAJECTORIES` — particle positions and fields per output frame;
* :data:`GRID` — SPH fields on a regular grid per output frame;
* :data:`LOOPS` — loop points per output frame (scenes with loops);
* :data:`CHECKPOINTS` — the last checkpoints (``step-NNNNNNNNNN.npz``), from which
  ``sphswe run --resume`` continues;
* :data:`MARKER` — the run's identity, and once its files are closed their sizes and
  SHA-256 digests (:mod:`.rundir`): what shows that sphswe wrote the directory.
"""

import json

DIAGNOSTICS = "diagnostics.nc"
TRAJECTORIES = "trajectories.nc"
GRID = "grid.nc"
LOOPS = "loops.nc"
#: every netCDF file a run may hold, the one every run has first
RUN_FILES = (DIAGNOSTICS, TRAJECTORIES, GRID, LOOPS)
CHECKPOINTS = "checkpoints"
MARKER = "sphswe-run.json"
PARTIAL_SUFFIX = ".partial"

#: per-particle fields of the trajectories file (positions are always written)
PARTICLE_FIELDS = ("x", "y", "u", "v", "depth")
#: fields of the grid file: ``depth`` is Shepard-normalised (shows the flow, not the lattice),
#: ``depth_sph`` the model's own SPH depth (3.2)
GRID_FIELDS = ("depth", "depth_sph", "u", "v", "vorticity", "hq")

#: run_status attribute values ("complete_with_warnings": complete, with a flagged loop or
#: a quality measure past its tolerance)
STATUS = (
    "running",
    "complete",
    "complete_with_warnings",
    "unstable",
    "interrupted",
    "paused",
    "failed",
)

# name: (attributes, netCDF type); "units" names a key of io.netcdf.units()
DIAGNOSTIC_VARIABLES = {
    "E": (
        {"long_name": "mass-weighted energy E = sum m|U|^2/2 + (c0/2) sum m h", "units": "energy"},
        "f8",
    ),
    "H": ({"long_name": "the paper's H = sum |U|^2/2 + (c0/2) sum h", "units": "energy_H"}, "f8"),
    "E_rel_change": ({"long_name": "relative change of E since t = 0", "units": "1"}, "f8"),
    "H_rel_change": ({"long_name": "relative change of H since t = 0", "units": "1"}, "f8"),
    "momentum_mass_x": ({"long_name": "sum m U, x", "units": "momentum"}, "f8"),
    "momentum_mass_y": ({"long_name": "sum m U, y", "units": "momentum"}, "f8"),
    "momentum_x": ({"long_name": "sum U, x", "units": "momentum_plain"}, "f8"),
    "momentum_y": ({"long_name": "sum U, y", "units": "momentum_plain"}, "f8"),
    "mass": (
        {"long_name": "total mass sum m (the integral of the depth)", "units": "volume"},
        "f8",
    ),
    "depth_min": ({"long_name": "smallest SPH depth at the particles", "units": "length"}, "f8"),
    "depth_max": ({"long_name": "largest SPH depth at the particles", "units": "length"}, "f8"),
    "omega_max_dt": (
        {
            "long_name": "highest lattice frequency times dt (stable below about "
            "2 for Verlet without rotation)",
            "units": "1",
        },
        "f8",
    ),
}

# the optional groups, each switched on by the diagnostics section key of the same name
OPTIONAL_DIAGNOSTICS = {
    "enstrophy": {
        "enstrophy_q": (
            {"long_name": "generalised enstrophy Q_f = sum m f(q), f(q) = q", "units": "volume_pv"},
            "f8",
        ),
        "enstrophy_q2": (
            {
                "long_name": "generalised enstrophy Q_f = sum m f(q), f(q) = q^2",
                "units": "volume_pv2",
            },
            "f8",
        ),
    },
    "quality": {
        "u_U_rms_rel": (
            {
                "long_name": "rms of U_k - u(X_k) relative to rms U (the quality of "
                "the SPH simulation, paper section 4)",
                "units": "1",
            },
            "f8",
        ),
        "hq_rms_rel": (
            {
                "long_name": "rms over the grid of hq - (curl u + f0) relative to the "
                "rms relative vorticity curl u",
                "units": "1",
            },
            "f8",
        ),
    },
}

# per loop and time, in the diagnostics file
LOOP_DIAGNOSTICS = {
    "circulation_left": {
        "long_name": "circulation, the paper's left sum: sum (U_l + f0/2 X_l,perp) . (X_l+1 - X_l)",
        "units": "circulation",
    },
    "circulation_trapezoid": {
        "long_name": "circulation, trapezoidal: sum (Ubar + f0/2 Xbar_perp) . dX",
        "units": "circulation",
    },
    "relative_circulation": {
        "long_name": "relative circulation, trapezoidal sum Ubar . dX (no rotation term)",
        "units": "circulation",
    },
    "loop_area": {"long_name": "signed area enclosed by the loop", "units": "area"},
}
STEP = "step"  # every file's integer coordinate beside time: the record's time step
LOOP_NPOINTS = "loop_npoints"
#: per loop and diagnostic record: a CF flag mask of the loop's health (0: healthy)
LOOP_STATUS = "loop_status"
LOOP_FLAGS = {"point_limit_reached": 1, "folded": 2, "area_changed": 4}
LOOP_FLAG_TEXT = {
    "point_limit_reached": "reached its point limit (loops[].max_points): segments grow "
    "unrefined, so its circulation is no longer resolved",
    "folded": "crosses itself: it no longer encloses one region of fluid",
    "area_changed": "changed its enclosed area by more than loops[].area_tolerance",
}
#: the run status of a complete run with a flagged loop or a quality measure past its
#: tolerance
COMPLETE_WITH_WARNINGS = "complete_with_warnings"
LOOP_HEALTH_ATTR = "loop_health"
#: the diagnostics file's record of the quality measures' crossings of their tolerance
QUALITY_HEALTH_ATTR = "quality_health"
#: the same as JSON: {measure: {"step", "time", "value"}} (what analyze reports)
QUALITY_CROSSED_ATTR = "quality_crossed"


def loop_flag_names(mask):
    """The flag names set in ``mask`` (``[]`` when healthy)."""
    return [name for name, bit in LOOP_FLAGS.items() if int(mask) & bit]


LOOP_KIND = "loop_kind"
LOOP_NAMES_ATTR = "loop_names"

# global attributes every file carries
SCENARIO_ATTR = "scenario"
PLAN_ATTR = "plan"
STATUS_ATTR = "run_status"
RUN_ID_ATTR = "run_id"


def encode_loop_names(names):
    """The ``loop_names`` attribute: a JSON list (names may hold any character)."""
    return json.dumps([n or f"loop{i}" for i, n in enumerate(names)])


def decode_loop_names(text, count):
    """The loop names from the ``loop_names`` attribute (``loop{j}`` where missing)."""
    try:
        names = [str(n) for n in json.loads(text)]
    except (TypeError, ValueError):
        names = []
    return [names[j] if j < len(names) else f"loop{j}" for j in range(count)]


def decode_flags(variable):
    """Value -> meaning of a CF flag variable's ``flag_values``/``flag_meanings``."""
    values = [int(v) for v in list(variable.attrs.get("flag_values", []))]
    meanings = str(variable.attrs.get("flag_meanings", "")).split()
    return dict(zip(values, meanings))

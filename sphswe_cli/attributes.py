"""The global attributes of a run's files (CF-1.11), from its scenario and plan.

A new run's files get :func:`global_attributes`; a resumed run's files keep theirs, with
:func:`resumed_attributes` set over them (the plan and scenario may have been extended, and
the command is appended to ``history``).
"""

import platform
import time

import netCDF4
import numba
import numpy as np
import scipy

from . import layout
from ._version import __version__


def threads():
    """numba's thread count now."""
    return int(numba.get_num_threads())


def library_versions(spectral=False):
    """The versions of the libraries a run's numbers depend on (finufft's and scipy's for
    a spectral run)."""
    out = (
        f"python {platform.python_version()}, numpy {np.__version__}, "
        f"numba {numba.__version__}, netCDF4 {netCDF4.__version__}, "
        f"netcdf-c {netCDF4.__netcdf4libversion__}"
    )
    if spectral:
        import finufft

        out += f", finufft {finufft.__version__}, scipy {scipy.__version__}"
    return out


def _summing(plan):
    """How the run's sums are evaluated, and for spectral ones what follows from the
    tolerance."""
    if plan.evaluation != "spectral":
        return {"evaluation": "direct"}
    return {
        "evaluation": "spectral",
        "spectral_tolerance": plan.tolerance,
        "spectral_modes": f"{plan.modes[0]} x {plan.modes[1]}",
        "nufft_tolerance": plan.nufft_tolerance,
    }


def _history_line(command_line):
    return f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {command_line}"


def global_attributes(sc, plan, *, command_line, scenario_yaml, run_id):
    """The global attributes of a new run's files (its status ``running``)."""
    return {
        "Conventions": "CF-1.11",
        "title": sc.name or f"sphswe run ({sc.initial.preset or 'expressions'})",
        "institution": "sphswe",
        "source": f"sphswe {__version__}: SPH for the rotating shallow water equations "
        f"(momentum {sc.momentum}, kernel {sc.kernel.type}, scheme "
        f"{sc.time.scheme}, {sc.precision})",
        "history": _history_line(command_line),
        "references": "J. Frank and S. Reich, Conservation properties of smoothed particle "
        "hydrodynamics applied to the shallow water equations, CWI "
        "MAS-R0111 (2001)",
        "comment": "Doubly periodic box; model time starts at 0"
        + (
            " (the time origin 2000-01-01 is nominal)."
            if sc.output.time_coordinate == "calendar"
            else "."
        ),
        "sphswe_version": __version__,
        "command_line": command_line,
        "library_versions": library_versions(plan.evaluation == "spectral"),
        "threads": threads(),
        layout.SCENARIO_ATTR: scenario_yaml,
        layout.PLAN_ATTR: plan.to_json(),
        "precision": sc.precision,
        **_summing(plan),
        "dt": plan.dt,
        "steps_planned": plan.steps,
        "particles": plan.particles,
        "warnings": "\n".join(plan.warnings) or "none",
        layout.STATUS_ATTR: "running",
        layout.RUN_ID_ATTR: run_id,
    }


def resumed_attributes(plan, *, command_line, scenario_yaml, run_id):
    """What a resumed run sets over its files' attributes: ``history`` is the line to
    append to theirs."""
    return {
        layout.STATUS_ATTR: "running",
        layout.PLAN_ATTR: plan.to_json(),
        layout.SCENARIO_ATTR: scenario_yaml,
        "steps_planned": plan.steps,
        layout.RUN_ID_ATTR: run_id,
        "history": _history_line(command_line),
    }

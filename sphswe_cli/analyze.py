"""`sphswe analyze`: what a run conserved, read from its files alone (xarray, lazily).

Never imports the numerical core or the simulation: a run directory (finished, stopped or
still ``RUN.partial/``) is all it needs. Datasets open lazily (xarray), so only the reduced
series and the last frame are ever loaded.

JSON layout (``--format json``), stable:

    {"runs": [{
        "path", "status", "scenario" (the resolved scenario, a mapping),
        "plan" (the run plan: every derived number, see sphswe validate),
        "energy": {"E": S, "H": S},            S = {"initial", "max_rel_change",
                                                     "final_rel_change", "drift_rate",
                                                     "max_abs_change"}
        "momentum": {"mass_weighted": M, "plain": M},  M = {"initial": [x, y],
                                                            "max_abs_change"}
            (the change of the momentum turned back by f0 t: the invariant on the f-plane)
        "mass": {"initial", "max_rel_change"},
        "enstrophy": {"q": S, "q2": S} or null,
        "circulation": [{"index", "name", "kind", "initial", "max_rel_change",
                         "final_rel_change", "max_abs_change", "trapezoid": {...},
                         "left": {...},
                         "final_points", "health" ("healthy" or the loop_status flags
                         ever raised, joined by "+"), "health_events" (when)}],
        "quality": {"u_U_rms_rel", "hq_rms_rel", "u_U_rms_rel_initial",
                    "hq_rms_rel_initial", "tolerance" (diagnostics.quality_tolerance or
                    null), "crossed": {"u_U_rms_rel" | "hq_rms_rel": {"step", "time",
                    "value"}} (the first record at which a measure has grown by more than
                    the tolerance over its initial value, each measure that did)} or null,
        "cost": {"wall_seconds", "steps", "particle_steps_per_second", "particles"},
        "error": null, or with --reference REF (sphswe_cli/solution_error.py):
            {"reference", "times": [t, ...],
             "depth" | "velocity" | "vorticity" | "grid_depth":
                 {"rel_l2", "max", "scale", "where", "rel_l2_series", "max_series"},
             "persistence": {same keys: {"rel_l2", "max", "rel_l2_series"}},
             "reference_times": {"method", "records", "first", "last", "spacing",
                                 "spacing_min", "interpolated"},
             "reference_quality": {"kind" ("run" | "file" | "analytic"), "time",
                                   "u_U_rms_rel", "u_U_rms_rel_initial", "hq_rms_rel",
                                   "hq_rms_rel_initial", "tolerance", "crossed",
                                   "warnings": [text, ...]},
             "predicted": the plan's accuracy.predicted_error for the end time
                          ({"depth" | "velocity": {"total", "terms"}}) or null}
            (values at the run's last time, series at each of its output times, the
            reference interpolated in time between its records where it has none there;
            depth and velocity at the particles, vorticity and grid_depth on the grid;
            "where" says. The reference's quality: reference_quality())
     }],
     "varied": ["physics.f0", ...]}

``circulation[j].max_rel_change`` and friends are those of the trapezoidal form; the left
sum's are under ``left``. A relative change is ``(x - x0) / |x0|``, null when ``x0 = 0``
(a circulation or an enstrophy that starts at zero), where ``max_abs_change`` is the measure
(the table then has a ``*_max_abs_change`` column instead); the drift rate is the slope of a
least-squares line through the relative change against time. Counts (``particles``,
``steps``, ``final_points``) are integers.
"""

import csv
import fnmatch
import glob
import io
import json
import math
import os
import re
import textwrap
from pathlib import Path

import numpy as np

from . import layout, rundir
from .errors import InputError
from .io import netcdf
from .scenario import yaml12
from .solution_error import grid_reference, run_errors


def _open(path):
    return netcdf.open_dataset(path)


def find_run(path):
    """The directory holding a run's files (RUN/, or RUN.partial/ if only that exists),
    after :func:`.rundir.verify` has checked them: a damaged file is an
    :class:`InputError` naming it, never read."""
    files = rundir.find_run(path)
    rundir.verify_once(files)
    return files


is_run = rundir.is_run


def expand_runs(args, strict=False):
    """The runs that ``args`` name, in order, each once, and notes on what was skipped.

    Each argument is a run, a folder of runs (its sub-directories that are runs, sorted),
    or a glob pattern (quoted, so the shell left it alone). What is neither (a folder of
    figures, a file) is skipped with a note, or refused with ``strict``; no run at all is an
    :class:`InputError`.
    """
    runs, notes, seen = [], [], set()

    def add(p):
        key = str(find_run(p).resolve())
        if key not in seen:
            seen.add(key)
            runs.append(str(p))

    for arg in args:
        matches = sorted(glob.glob(arg)) if glob.has_magic(arg) else [arg]
        if not matches:
            notes.append(f"{arg}: no such run (the pattern matches nothing)")
        for m in matches:
            p = Path(m)
            if is_run(p):
                add(p)
                continue
            inner = (
                [c for c in sorted(p.iterdir()) if c.is_dir() and is_run(c)] if p.is_dir() else []
            )
            inner = [
                c
                for c in inner
                if not (
                    c.name.endswith(layout.PARTIAL_SUFFIX)
                    and (c.with_name(c.name[: -len(layout.PARTIAL_SUFFIX)])).is_dir()
                )
            ]
            if inner:
                for c in inner:
                    add(c)
            else:
                notes.append(
                    f"skipped {m}: not a sphswe run (no {layout.DIAGNOSTICS}) nor a folder of runs"
                )
    if strict and notes:
        raise InputError("--strict: " + "; ".join(notes))
    if not runs:
        raise InputError(
            "no sphswe run among "
            + ", ".join(args)
            + (" (" + "; ".join(notes) + ")" if notes else "")
        )
    return runs, notes


def figure_stems(paths):
    """A figure name per run: its folder's name, extended by its parents' names (joined by
    ``__``) only as far as needed to tell same-named runs in different folders apart."""
    parts = []
    for path in paths:
        p = Path(path)
        if p.name.endswith(layout.PARTIAL_SUFFIX):
            p = p.with_name(p.name[: -len(layout.PARTIAL_SUFFIX)])
        parts.append([x for x in p.resolve().parts if x not in ("/", "")] or ["run"])
    depth = [1] * len(parts)
    while True:
        names = ["__".join(q[-d:]) for q, d in zip(parts, depth)]
        clash = [i for i, n in enumerate(names) if names.count(n) > 1 and depth[i] < len(parts[i])]
        if not clash:
            return dict(zip(map(str, paths), names))
        for i in clash:
            depth[i] += 1


def _series(values, t):
    v = np.asarray(values, float)
    ok = np.isfinite(v)
    v, tt = v[ok], np.asarray(t, float)[ok]
    if v.size == 0:
        return {
            "initial": None,
            "max_rel_change": None,
            "final_rel_change": None,
            "drift_rate": None,
            "max_abs_change": None,
        }
    v0 = v[0]
    change = v - v0
    out = {
        "initial": float(v0),
        "max_abs_change": float(np.max(np.abs(change))),
        "max_rel_change": None,
        "final_rel_change": None,
        "drift_rate": None,
    }
    if v0 != 0:  # a relative change only where there is something to be relative to
        rel = change / abs(v0)
        out.update(
            max_rel_change=float(np.max(np.abs(rel))),
            final_rel_change=float(rel[-1]),
            drift_rate=float(np.polyfit(tt, rel, 1)[0]) if v.size >= 3 and np.ptp(tt) > 0 else 0.0,
        )
    return out


def _momentum(ds, prefix, f0, t):
    """The momentum's change as an invariant: on the f-plane the total momentum turns at
    the rate f0 (dP/dt = -f0 P_perp: the forces between particles cancel), so it is
    turned back by f0 t before it is compared with its start."""
    p = np.asarray(ds[f"{prefix}_x"].values, float) + 1j * np.asarray(
        ds[f"{prefix}_y"].values, float
    )
    back = p * np.exp(1j * f0 * np.asarray(t, float))
    change = np.abs(back - back[0])
    return {"initial": [float(p[0].real), float(p[0].imag)], "max_abs_change": float(change.max())}


def _quality_crossings(series, t, steps, scenario, recorded=None):
    """The quality tolerance of the run's scenario and, for each measure that grew by more
    than it over its initial value, the first record at which it had: as the run recorded
    it when it ended (``recorded``, JSON), else (a run still going) from the series."""
    tol = (scenario.get("diagnostics") or {}).get("quality_tolerance")
    crossed = {}
    if recorded:
        try:
            crossed = dict(json.loads(recorded))
        except (ValueError, TypeError):
            crossed = {}
        return {"tolerance": tol, "crossed": crossed}
    if isinstance(tol, (int, float)) and not isinstance(tol, bool):
        for key, values in series.items():
            past = np.flatnonzero(values - values[0] > tol)
            if past.size:
                i = int(past[0])
                crossed[key] = {
                    "step": int(steps[i]),
                    "time": float(t[i]),
                    "value": float(values[i]),
                }
    else:
        tol = None
    return {"tolerance": tol, "crossed": crossed}


def summarize(path, reference=None):
    """The report of one run as a dict (the JSON layout of the module docstring); with
    ``reference`` (a run, a gridded netCDF file or ``"analytic"``) also its solution
    errors (:mod:`.reference`)."""
    run = find_run(path)
    ds = _open(run / layout.DIAGNOSTICS)
    try:
        attrs = dict(ds.attrs)
        t = np.asarray(ds["time"].values, float)
        if t.size == 0:
            raise InputError(f"{path}: the run has written no diagnostics yet")
        out = {
            "path": str(path),
            "files": str(run),
            "status": attrs.get(layout.STATUS_ATTR, "unknown"),
        }
        if run.name.endswith(layout.PARTIAL_SUFFIX) and out["status"] == "running":
            out["status"] = "partial"
        try:
            out["scenario"] = yaml12.load(attrs.get(layout.SCENARIO_ATTR, "")) or {}
        except Exception:
            out["scenario"] = {}
        try:
            out["plan"] = json.loads(attrs.get(layout.PLAN_ATTR, "null"))
        except ValueError:
            out["plan"] = None
        out["energy"] = {k: _series(ds[k].values, t) for k in ("E", "H")}
        f0 = float((out["scenario"].get("physics") or {}).get("f0", 0.0) or 0.0)
        out["momentum"] = {
            "mass_weighted": _momentum(ds, "momentum_mass", f0, t),
            "plain": _momentum(ds, "momentum", f0, t),
        }
        m = _series(ds["mass"].values, t)
        out["mass"] = {"initial": m["initial"], "max_rel_change": m["max_rel_change"]}
        out["enstrophy"] = (
            {"q": _series(ds["enstrophy_q"].values, t), "q2": _series(ds["enstrophy_q2"].values, t)}
            if "enstrophy_q" in ds
            else None
        )
        out["quality"] = None
        if "u_U_rms_rel" in ds:
            uU = np.asarray(ds["u_U_rms_rel"].values, float)
            hq = np.asarray(ds["hq_rms_rel"].values, float)
            out["quality"] = {
                "u_U_rms_rel": float(uU[-1]),
                "hq_rms_rel": float(hq[-1]),
                "u_U_rms_rel_initial": float(uU[0]),
                "hq_rms_rel_initial": float(hq[0]),
            }
            out["quality"].update(
                _quality_crossings(
                    {"u_U_rms_rel": uU, "hq_rms_rel": hq},
                    t,
                    np.asarray(ds["step"].values),
                    out["scenario"],
                    attrs.get(layout.QUALITY_CROSSED_ATTR),
                )
            )
        out["circulation"] = []
        if "circulation_trapezoid" in ds:
            trap = np.asarray(ds["circulation_trapezoid"].values, float)
            left = np.asarray(ds["circulation_left"].values, float)
            npts = np.asarray(ds[layout.LOOP_NPOINTS].values)
            names = layout.decode_loop_names(attrs.get(layout.LOOP_NAMES_ATTR), trap.shape[1])
            meaning = layout.decode_flags(ds[layout.LOOP_KIND])
            kinds = [meaning.get(int(k), "unknown") for k in ds[layout.LOOP_KIND].values]
            status = (
                np.asarray(ds[layout.LOOP_STATUS].values, dtype=np.int64)
                if layout.LOOP_STATUS in ds
                else np.zeros(trap.shape, dtype=np.int64)
            )
            for j in range(trap.shape[1]):
                s = _series(trap[:, j], t)
                seen = int(np.bitwise_or.reduce(status[:, j])) if status.shape[0] else 0
                entry = {
                    "index": j,
                    "name": names[j],
                    "kind": kinds[j],
                    "initial": s["initial"],
                    "max_rel_change": s["max_rel_change"],
                    "final_rel_change": s["final_rel_change"],
                    "max_abs_change": s["max_abs_change"],
                    "trapezoid": s,
                    "left": _series(left[:, j], t),
                    "final_points": int(npts[-1, j]),
                    "health": "+".join(layout.loop_flag_names(seen)) or "healthy",
                    "health_events": [
                        line
                        for line in str(attrs.get(layout.LOOP_HEALTH_ATTR, "")).splitlines()
                        if line.startswith(f"loop {j} ")
                    ],
                }
                out["circulation"].append(entry)
        steps = attrs.get("steps")
        if steps is None and "step" in ds:
            steps = int(np.asarray(ds["step"].values)[-1])
        out["cost"] = {
            "wall_seconds": _num(attrs.get("wall_time_s")),
            "steps": int(steps) if steps is not None else None,
            "particle_steps_per_second": _num(attrs.get("particle_steps_per_second")),
            "particles": _int(attrs.get("particles")),
        }
        out["time"] = {"final": float(t[-1]) if t.size else None, "records": int(t.size)}
    finally:
        ds.close()
    out["error"] = None
    if reference is not None:
        out["error"] = run_errors(run, out["scenario"], reference)
        out["error"]["reference_quality"] = reference_quality(reference, out)
        # what the plan predicted for the end (docs/model.md §12), beside what was measured
        accuracy = (out.get("plan") or {}).get("accuracy") or {}
        out["error"]["predicted"] = accuracy.get("predicted_error")
    return out


#: where a reference run's scenario sets no diagnostics.quality_tolerance, its quality
#: measures may grow over their start by this much (the default tolerance) before analyze
#: warns that the reference is noisy
REFERENCE_QUALITY_TOLERANCE = 0.01
QUALITY_MEASURES = ("u_U_rms_rel", "hq_rms_rel")


def reference_quality(reference, report):
    """The reference's own quality over the time it serves (up to the run's last time
    ``report["time"]["final"]``), and what is wrong with it.

    For a reference run: its quality measures (``u_U_rms_rel``, ``hq_rms_rel``) at its last
    diagnostic record at or before the run's last time (``time``) and at its start, its
    quality tolerance (its own ``diagnostics.quality_tolerance``, else
    :data:`REFERENCE_QUALITY_TOLERANCE`), the first record by then at which each measure
    had grown by more than it (``crossed``), and ``warnings``: a measure there worse than
    the run's at its end, a crossing, or no measures at all. A gridded file and
    ``analytic`` carry no quality measure (``kind`` says which; no warning)."""
    out = {"kind": "analytic" if str(reference) == "analytic" else "file", "time": None}
    for key in QUALITY_MEASURES:
        out[key] = out[f"{key}_initial"] = None
    out.update(tolerance=None, crossed={}, warnings=[])
    if out["kind"] == "analytic" or not Path(reference).is_dir():
        return out
    out["kind"] = "run"
    ds = _open(find_run(reference) / layout.DIAGNOSTICS)
    try:
        if "u_U_rms_rel" not in ds:
            out["warnings"].append(
                f"reference {reference} records no quality measure (its "
                "diagnostics.quality was off): its own accuracy is unchecked"
            )
            return out
        t = np.asarray(ds["time"].values, float)
        if t.size == 0:
            out["warnings"].append(
                f"reference {reference} has written no diagnostics yet: "
                "its own accuracy is unchecked"
            )
            return out
        end = (report.get("time") or {}).get("final")
        keep = np.ones(t.size, bool) if end is None else t <= end + 1e-9 * max(1.0, abs(end))
        keep[0] = True
        t = t[keep]
        series = {k: np.asarray(ds[k].values, float)[keep] for k in QUALITY_MEASURES}
        steps = np.asarray(ds["step"].values)[keep]
        scenario = _scenario_of(ds)
        tol = (scenario.get("diagnostics") or {}).get("quality_tolerance")
        recorded = ds.attrs.get(layout.QUALITY_CROSSED_ATTR)
        own = isinstance(tol, (int, float)) and not isinstance(tol, bool)
        if not own:
            tol, recorded = REFERENCE_QUALITY_TOLERANCE, None
        crossed = _quality_crossings(
            series, t, steps, {"diagnostics": {"quality_tolerance": tol}}, recorded
        )["crossed"]
    finally:
        ds.close()
    out["time"] = float(t[-1])
    for key in QUALITY_MEASURES:
        out[key] = float(series[key][-1])
        out[f"{key}_initial"] = float(series[key][0])
    out["tolerance"] = tol
    out["crossed"] = {
        k: c
        for k, c in crossed.items()
        if c.get("time", 0.0) <= t[-1] + 1e-9 * max(1.0, abs(t[-1]))
    }
    ours = report.get("quality") or {}
    worse = [
        f"{k} {out[k]:.3g} against the run's {ours[k]:.3g}"
        for k in QUALITY_MEASURES
        if ours.get(k) is not None and out[k] > ours[k] * (1 + 1e-9)
    ]
    if worse:
        out["warnings"].append(
            f"reference {reference} is of worse quality than the run it judges (at "
            f"t = {out['time']:.4g}: {'; '.join(worse)}): its errors are not the run's "
            "alone; use a finer reference"
        )
    for k, c in out["crossed"].items():
        start = out[f"{k}_initial"]
        out["warnings"].append(
            f"reference {reference}: its quality {k} grew by {c['value'] - start:.3g} over "
            f"its start ({start:.6g} to {c['value']:.6g}) at t = {c['time']:.6g}, within the "
            "run's time, past "
            + (
                f"its diagnostics.quality_tolerance={tol:g}"
                if own
                else f"the default tolerance {tol:g} (it sets none)"
            )
            + ": its particles are noisy there, and its errors are not the run's alone"
        )
    return out


def reference_warnings(reports):
    """One line per warning on each run's reference (:func:`reference_quality`), for
    stderr."""
    return [
        f"{r['path']}: {w}"
        for r in reports
        for w in ((r.get("error") or {}).get("reference_quality") or {}).get("warnings", [])
    ]


def health_warnings(reports):
    """One line per flagged loop of each run, for stderr."""
    return [
        f"{r['path']}: loop {c['index']} ({c['name']}) is flagged: {c['health']}; "
        + ("; ".join(c["health_events"]) if c["health_events"] else "see loop_status")
        for r in reports
        for c in r["circulation"]
        if c["health"] != "healthy"
    ]


def _int(v):
    return None if v is None else int(v)


def _num(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _flatten(d, prefix=""):
    out = {}
    for k, v in (d or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        elif isinstance(v, list) and v and all(isinstance(i, dict) for i in v):
            for i, item in enumerate(v):
                out.update(_flatten(item, f"{key}[{i}]."))
        else:
            out[key] = json.dumps(v) if isinstance(v, (list, dict)) else v
    return out


def varied_keys(reports):
    """Scenario keys whose values differ between the runs."""
    flats = [_flatten(r["scenario"]) for r in reports]
    keys = sorted(set().union(*flats)) if flats else []
    return [k for k in keys if len({repr(f.get(k)) for f in flats}) > 1]


def rows(reports):
    """One flat row per run: the varied scenario values, then the measured figures."""
    varied = varied_keys(reports)
    nloops = max((len(r["circulation"]) for r in reports), default=0)
    out = []
    for r in reports:
        flat = _flatten(r["scenario"])
        row = {"run": r["path"], "status": r["status"]}
        if r.get("sweep"):  # a sweep's summary: the run's name, key and whether it resumed
            row.update({f"sweep_{k}": r["sweep"][k] for k in ("name", "key", "resumed")})
        for k in varied:
            row[k] = flat.get(k)
        for e in ("E", "H"):
            row[f"{e}_max_rel_change"] = r["energy"][e]["max_rel_change"]
            row[f"{e}_drift_rate"] = r["energy"][e]["drift_rate"]
        row["momentum_mass_max_change"] = r["momentum"]["mass_weighted"]["max_abs_change"]
        row["momentum_max_change"] = r["momentum"]["plain"]["max_abs_change"]
        row["mass_max_rel_change"] = r["mass"]["max_rel_change"]
        if r["enstrophy"]:
            _change(row, "Q2", r["enstrophy"]["q2"])
        for j in range(nloops):
            c = r["circulation"][j] if j < len(r["circulation"]) else None
            row[f"loop{j}_circulation"] = c["initial"] if c else None
            _change(row, f"loop{j}", c)
            _change(row, f"loop{j}_left", c["left"] if c else None)
            row[f"loop{j}_points"] = c["final_points"] if c else None
            row[f"loop{j}_health"] = c["health"] if c else None
        if r["quality"]:
            row["u_U_rms_rel"] = r["quality"]["u_U_rms_rel"]
            row["hq_rms_rel"] = r["quality"]["hq_rms_rel"]
            crossed = r["quality"].get("crossed") or {}
            times = [c["time"] for c in crossed.values()]
            row["quality_crossed_t"] = min(times) if times else None
        if r.get("error"):
            e = r["error"]
            for f in ("depth", "velocity", "vorticity", "grid_depth"):
                row[f"{f}_err"] = e[f]["rel_l2"] if e[f] else None
                row[f"{f}_err_persistence"] = e["persistence"][f]["rel_l2"] if e[f] else None
            row["depth_err_max"] = e["depth"]["max"]
            rq = e.get("reference_quality") or {}
            if rq.get("kind") == "run":
                row["ref_u_U_rms_rel"] = rq.get("u_U_rms_rel")
                row["ref_hq_rms_rel"] = rq.get("hq_rms_rel")
        # the plan's prediction for the end, with or without a reference to measure against
        pred = ((r.get("plan") or {}).get("accuracy") or {}).get("predicted_error") or {}
        for f in ("depth", "velocity"):
            row[f"{f}_err_predicted"] = pred[f]["total"] if pred.get(f) else None
        row["wall_s"] = r["cost"]["wall_seconds"]
        row["steps"] = r["cost"]["steps"]
        row["particle_steps_per_s"] = r["cost"]["particle_steps_per_second"]
        out.append(row)
    return out, varied


def _change(row, name, series):
    """``NAME_max_rel_change``, or ``NAME_max_abs_change`` where the series starts at 0."""
    if (
        series is not None
        and series.get("max_rel_change") is None
        and series.get("max_abs_change") is not None
    ):
        row[f"{name}_max_abs_change"] = series["max_abs_change"]
    else:
        row[f"{name}_max_rel_change"] = series["max_rel_change"] if series else None


def _fmt(v):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def columns(table, wanted=None):
    """The table's columns, or those of ``wanted`` (names or glob patterns such as
    ``loop*``, in the order given; ``run`` always first); an unknown one is an
    :class:`InputError` listing the columns there are."""
    cols = list(dict.fromkeys(k for r in table for k in r))
    if not wanted or list(wanted) == ["all"]:
        return cols
    out = ["run"]
    for w in wanted:
        hits = [c for c in cols if fnmatch.fnmatchcase(c, w)]
        if not hits:
            raise InputError(f"--columns: no column {w!r}; the columns are: {', '.join(cols)}")
        out += [c for c in hits if c not in out]
    return out


#: the widest line the report and the default table print (a terminal's width)
REPORT_WIDTH = 100
#: the table's default figures, after the run, the varied keys and the status, in the order
#: in which they are dropped last (the width allowing): the conserved energy, the quality,
#: the errors against the reference beside persistence, the cost
HEADLINE = (
    "E_max_rel_change",
    "H_max_rel_change",
    "u_U_rms_rel",
    "hq_rms_rel",
    "depth_err",
    "depth_err_persistence",
    "velocity_err",
    "wall_s",
)


def _lay_out(table, cols):
    cells = [[_fmt(r.get(c)) for c in cols] for r in table]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() for row in cells]
    return lines


def _headline(table, varied, reports):
    """The default columns: run, varied keys, status, and the headline figures that fit in
    :data:`REPORT_WIDTH` (the conserved energy of each run's momentum form first)."""
    forms = {str((r["scenario"] or {}).get("momentum", "3.6")) for r in reports}
    wanted = [
        c
        for c in HEADLINE
        if any(r.get(c) is not None for r in table)
        and not (c == "E_max_rel_change" and forms == {"3.7"})
        and not (c == "H_max_rel_change" and forms == {"3.6"})
    ]
    loops = [
        c
        for c in dict.fromkeys(k for row in table for k in row)
        if re.fullmatch(r"loop\d+_max_(rel|abs)_change", c)
    ]
    n = sum(c in ("E_max_rel_change", "H_max_rel_change") for c in wanted)
    wanted[n:n] = loops  # after the energies: the circulation the tool is there to prove
    cols = ["run", *varied, "status"]
    for c in wanted:
        if max(map(len, _lay_out(table, cols + [c]))) <= REPORT_WIDTH:
            cols.append(c)
    return cols


def as_table(reports, wanted=None):
    """A text table: for one run without ``wanted``, the vertical report
    (:func:`as_report`); for several, the default columns (:func:`_headline`) within
    :data:`REPORT_WIDTH`; ``wanted`` picks columns (``["all"]``: every one)."""
    if not wanted and len(reports) == 1:
        return as_report(reports[0])
    table, varied = rows(reports)
    if wanted:
        return "\n".join(_lay_out(table, columns(table, wanted))) + "\n"
    # the runs by the part of their paths that differs, under a line naming the rest
    paths = [str(r["run"]) for r in table]
    common = (
        os.path.commonpath(paths)
        if len(paths) > 1 and len({os.path.isabs(p) for p in paths}) == 1
        else ""
    )
    head = []
    if common and common not in paths:
        head = [f"runs in {common}/"]
        table = [dict(r, run=os.path.relpath(str(r["run"]), common)) for r in table]
    cols = _headline(table, varied, reports)
    left = len(columns(table)) - len(cols)
    tail = [f"({left} more columns: --columns all, or --format csv)"] if left else []
    return "\n".join(head + _lay_out(table, cols) + tail) + "\n"


def _predicted_line(pred):
    """The plan's predicted errors, each with its largest terms."""
    parts = []
    for f in ("depth", "velocity"):
        if not pred.get(f):
            continue
        terms = sorted(pred[f]["terms"].items(), key=lambda kv: -kv[1])
        big = ", ".join(f"{k} {_g(v)}" for k, v in terms[:2] if v > 0)
        parts.append(f"{f} {_g(pred[f]['total'])}" + (f" ({big})" if big else ""))
    return "before the run (plan): " + "; ".join(parts)


def _g(v, unit=""):
    return "–" if v is None else f"{v:.3g}{unit}"


def as_report(r):
    """One run as a short vertical report, each line within :data:`REPORT_WIDTH`: status,
    energy, momenta and mass, circulation per loop with its health, quality, errors against
    the reference beside persistence, and cost."""
    sc = r.get("scenario") or {}
    form = str(sc.get("momentum", "3.6"))
    kept, other = ("E", "H") if form == "3.6" else ("H", "E")
    e, o = r["energy"][kept], r["energy"][other]
    items = [
        ("run", r["path"]),
        ("status", r["status"]),
        (
            f"energy {kept}",
            f"conserved by ({form}): changed {_g(e['max_rel_change'])} at "
            f"most, drift {_g(e['drift_rate'])} per unit time; {other} "
            f"{_g(o['max_rel_change'])}",
        ),
        (
            "momenta",
            f"mass-weighted {_g(r['momentum']['mass_weighted']['max_abs_change'])}"
            f", plain {_g(r['momentum']['plain']['max_abs_change'])} (largest "
            "change, turned back by f0 t)",
        ),
        ("mass", f"changed {_g(r['mass']['max_rel_change'])}"),
    ]
    if r.get("enstrophy"):
        items.append(("Casimir Q2", f"changed {_g(r['enstrophy']['q2']['max_rel_change'])}"))
    for c in r["circulation"]:
        change = c["max_rel_change"] if c["max_rel_change"] is not None else c["max_abs_change"]
        items.append(
            (
                f"loop {c['name']}",
                f"circulation {_g(c['initial'])}, changed {_g(change)} (left sum "
                f"{_g(c['left']['max_rel_change'])}), {c['final_points']} points, "
                f"{c['health']}",
            )
        )
    q = r.get("quality")
    if q:
        crossed = q.get("crossed") or {}
        when = min((c["time"] for c in crossed.values()), default=None)
        items.append(
            (
                "quality",
                f"u_U_rms_rel {_g(q['u_U_rms_rel'])}, hq_rms_rel "
                f"{_g(q['hq_rms_rel'])}; "
                + (
                    f"past its tolerance {_g(q.get('tolerance'))} at t = {when:.4g}"
                    if when is not None
                    else f"within its tolerance {_g(q.get('tolerance'))}"
                ),
            )
        )
    err = r.get("error")
    if err:
        ref = Path(str(err.get("reference", "the reference"))).name
        parts = [
            f"{f} {_g(err[f]['rel_l2'])} ({_g(err['persistence'][f]['rel_l2'])})"
            for f in ("depth", "velocity", "vorticity")
            if err.get(f)
        ]
        items.append((f"error vs {ref}", "relative L2 (persistence): " + ", ".join(parts)))
        pred = err.get("predicted")
        if pred:
            items.append(("predicted", _predicted_line(pred)))
        rq = err.get("reference_quality") or {}
        if rq.get("kind") == "run":
            items.append(
                (
                    "reference",
                    f"its own quality: u_U_rms_rel "
                    f"{_g(rq.get('u_U_rms_rel'))}, hq_rms_rel "
                    f"{_g(rq.get('hq_rms_rel'))}",
                )
            )
    cost = r["cost"]
    items.append(
        (
            "cost",
            f"{cost['steps']} steps in {_g(cost['wall_seconds'], ' s')}, "
            f"{_g(cost['particle_steps_per_second'])} particle-steps/s",
        )
    )
    width = max(len(k) for k, _ in items) + 2
    lines = []
    for key, text in items:
        lines += textwrap.wrap(
            str(text),
            REPORT_WIDTH,
            initial_indent=key.ljust(width),
            subsequent_indent=" " * width,
            break_on_hyphens=False,
        ) or [key]
    return "\n".join(lines) + "\n"


def as_markdown(reports, wanted=None):
    table, _ = rows(reports)
    cols = columns(table, wanted)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += [
        "| " + " | ".join(_fmt(r.get(c)).replace("|", "\\|") for c in cols) + " |" for r in table
    ]
    return "\n".join(lines) + "\n"


def as_csv(reports, wanted=None):
    table, _ = rows(reports)
    cols = columns(table, wanted)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in table:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def as_json(reports, wanted=None):
    return json.dumps({"runs": reports, "varied": varied_keys(reports)}, indent=2) + "\n"


#: particles drawn over the depth figure (a random sample of them)
PARTICLES_SHOWN = 1000


FIGURE_SIZE = (6.4, 4.8)
#: the size of one panel of a field figure (t = 0, the end, the difference from the
#: reference: a figure is as wide as its panels)
PANEL_SIZE = (4.4, 4.0)
FIGURE_DPI = 150
FIGURE_FORMATS = ("png", "pdf", "svg")
#: the loops over the field maps: thin and dark, so that they never hide the field
LOOP_COLOUR = "0.1"
LOOP_WIDTH = 0.8


def _unit(ds, name):
    """The units of ``name`` in ``ds`` for an axis label: ``" [m s-1]"``, the time's unit
    without its reference date, or nothing where dimensionless."""
    units = str(ds[name].attrs.get("units", "")) if name in ds.variables else ""
    units = units.split(" since ")[0]
    return f" [{units}]" if units and units != "1" else ""


def _scale(*arrays):
    """The colour map of a field: centred and diverging where it changes sign."""
    from matplotlib.colors import TwoSlopeNorm

    lo = min(float(np.nanmin(a)) for a in arrays)
    hi = max(float(np.nanmax(a)) for a in arrays)
    if lo < 0 < hi:
        m = max(-lo, hi)
        return {"cmap": "RdBu_r", "norm": TwoSlopeNorm(0.0, -m, m)}
    return {"cmap": "viridis", "vmin": lo, "vmax": hi}


def _centred(values):
    """The colour map of a difference: centred at zero, whatever its sign."""
    from matplotlib.colors import TwoSlopeNorm

    m = float(np.nanmax(np.abs(values))) if np.size(values) else 0.0
    m = m if m > 0 and math.isfinite(m) else 1.0
    return {"cmap": "RdBu_r", "norm": TwoSlopeNorm(0.0, -m, m)}


def _map(ax, g, values, kw):
    im = ax.pcolormesh(g["x"].values, g["y"].values, values, shading="auto", **kw)
    ax.set_xlabel("x" + _unit(g, "x"))
    ax.set_ylabel("y" + _unit(g, "y"))
    ax.set_aspect("equal")
    return im


def _field_figure(plt, g, last, field, label, stem):
    """One grid field at one frame: a centred diverging map where it changes sign."""
    values = np.asarray(last[field].values, float)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    im = _map(ax, g, values, _scale(values))
    fig.colorbar(im, ax=ax, label=label + _unit(g, field))
    return fig, ax


def _field_panels(plt, g, field, label, frames, difference=None, decorate=None):
    """A grid field at ``frames`` (grid record indices: t = 0 and the end) side by side on
    one colour scale, then, where ``difference`` is given (``(values, label)``: the run
    minus the reference at the last frame), a panel of it on its own scale centred at
    zero; ``decorate(ax, t)`` draws over each map of the run. Returns ``(fig, axes)``."""
    times = np.asarray(g["time"].values, float)
    values = [np.asarray(g[field].isel(time=i).values, float) for i in frames]
    n = len(values) + (difference is not None)
    fig, axes = plt.subplots(
        1, n, figsize=(PANEL_SIZE[0] * n + 0.8, PANEL_SIZE[1]), squeeze=False, layout="constrained"
    )
    axes = list(axes[0])
    kw = _scale(*values)
    unit = _unit(g, "time").strip(" []")
    for ax, i, v in zip(axes, frames, values):
        im = _map(ax, g, v, kw)
        ax.set_title(f"t = {times[i]:.4g} {unit}".strip())
        if decorate is not None:
            decorate(ax, float(times[i]))
    fig.colorbar(im, ax=axes[: len(values)], label=label + _unit(g, field), shrink=0.9)
    if difference is not None:
        d, dlabel = difference
        ax = axes[-1]
        im = _map(ax, g, d, _centred(d))
        ax.set_title(f"{dlabel} at t = {times[frames[-1]]:.4g} {unit}".strip())
        fig.colorbar(im, ax=ax, label=dlabel + _unit(g, field), shrink=0.9)
    return fig, axes


def _frame_at(times, t):
    """The index of the record of ``times`` at ``t`` (to 1e-9), or None."""
    times = np.asarray(times, float)
    if times.size == 0:
        return None
    i = int(np.argmin(np.abs(times - t)))
    return i if abs(times[i] - t) <= 1e-9 * max(1.0, abs(t)) else None


def _error_figures(plt, run, report, reference, stem, save, ref=None):
    """With a reference: the solution errors against time (each beside its persistence
    error) and the depth's difference from the reference at the last grid frame (``ref``:
    :func:`.reference.grid_reference`'s ``(time, fields)``, computed here if not given)."""
    err = report.get("error") if report else None
    if not err:
        return
    t = np.asarray(err["times"], float)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    exact = []  # the fields whose persistence is the reference (a steady state)

    def positive(series):  # a log axis shows no zero: an exact record is left out
        a = np.asarray(series, float)
        return np.where(a > 0, a, np.nan)

    for name, colour in (("depth", "C0"), ("velocity", "C1"), ("vorticity", "C2")):
        if err.get(name):
            ax.semilogy(
                t,
                positive(err[name]["rel_l2_series"]),
                "-o",
                ms=3,
                color=colour,
                label=f"{name} ({err[name]['where']})",
            )
            kept = np.asarray(err["persistence"][name]["rel_l2_series"], float)
            if np.any(kept > 0):
                ax.semilogy(t, positive(kept), ":", color=colour, label=f"{name}, persistence")
            else:
                exact.append(name)
    unit = ((report.get("scenario") or {}).get("domain") or {}).get("time_unit")
    ax.set_xlabel(f"time [{unit}]" if unit else "time")
    ax.set_ylabel("relative L2 error")
    ax.set_title(
        f"{stem}: error against {Path(str(reference)).name}"
        + (f"\n(persistence is exact for {', '.join(exact)}: a steady state)" if exact else "")
    )
    ax.legend(fontsize="small")
    save(fig, "error")
    grid = run / layout.GRID
    if not grid.exists():
        return
    when, fields = ref if ref is not None else grid_reference(run, report["scenario"], reference)
    g = _open(grid)
    try:
        last = g.isel(time=-1)
        diff = last["depth"] - fields["depth"]
        g = g.assign(depth_difference=diff)
        g["depth_difference"].attrs.update(g["depth"].attrs)
        fig, ax = _field_figure(
            plt, g, g.isel(time=-1), "depth_difference", "depth - reference", stem
        )
        ax.set_title(f"{stem}: depth minus the reference at t = {when:.4g}")
        save(fig, "depth_difference")
    finally:
        g.close()


def _scenario_of(ds):
    try:
        return yaml12.load(ds.attrs.get(layout.SCENARIO_ATTR, "")) or {}
    except Exception:
        return {}


def plot(path, outdir, stem=None, formats=("png",), report=None, reference=None, loops=True):
    """Figures of one run into ``outdir``, named ``STEM_*.png`` (and ``.pdf``/``.svg`` if
    asked; default stem: the run's folder name); returns the files written.

    Energy errors and circulation (a line per loop, named) against time; the Shepard
    depth (with a sample of the particles), the relative vorticity ``curl u`` and the
    potential vorticity ``q = hq / h`` (the PV the particles carry, over the SPH depth),
    each at t = 0 and at the last frame side by side on one colour scale (centred at zero
    for a signed field), with the loops thin and dark, labelled with their names (none
    with ``loops=False``). With ``reference`` (and the run's ``report`` of
    :func:`summarize` against it): a third panel of each field, the run minus the
    reference at the end; the errors against time; and the depth's difference from the
    reference at the end on its own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = find_run(path)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = stem or figure_stems([path])[str(path)]
    written = []

    def save(fig, name):
        written.extend(_save(fig, outdir / f"{stem}_{name}", formats))

    ds = _open(run / layout.DIAGNOSTICS)
    try:
        t = np.asarray(ds["time"].values, float)
        tlabel = "time" + _unit(ds, "time")
        fig, ax = plt.subplots(figsize=FIGURE_SIZE)
        for key in ("E_rel_change", "H_rel_change"):
            v = np.abs(np.asarray(ds[key].values, float))
            ax.semilogy(t[1:], np.maximum(v[1:], 1e-17), label=key.split("_")[0])
        ax.set_xlabel(tlabel)
        ax.set_ylabel("|relative change of the energy|")
        ax.set_title(f"{stem}: energy errors (momentum {_momentum_form(ds)})")
        ax.legend()
        save(fig, "energy")
        if "circulation_trapezoid" in ds:
            trap = np.asarray(ds["circulation_trapezoid"].values, float)
            left = np.asarray(ds["circulation_left"].values, float)
            names = layout.decode_loop_names(ds.attrs.get(layout.LOOP_NAMES_ATTR), trap.shape[1])
            fig, ax = plt.subplots(figsize=FIGURE_SIZE)
            relative = True
            for j in range(trap.shape[1]):
                for series, style, label in ((trap, "-", "trapezoid"), (left, ":", "left")):
                    g = series[:, j]
                    relative = relative and g[0] != 0
                    scale = abs(g[0]) if g[0] != 0 else 1.0
                    ax.plot(
                        t,
                        (g - g[0]) / scale,
                        style,
                        color=f"C{j % 10}",
                        label=f"{names[j]} ({label})",
                    )
            ax.set_xlabel(tlabel)
            ax.set_ylabel(
                "relative change of the circulation"
                if relative
                else "change of the circulation (relative where it starts non-zero)"
            )
            ax.set_title(f"{stem}: Kelvin circulation")
            ax.legend(fontsize="small")
            save(fig, "circulation")
    finally:
        ds.close()
    traj = run / layout.TRAJECTORIES
    grid = run / layout.GRID
    loops_file = run / layout.LOOPS
    ref = None
    if reference is not None and report and report.get("error") and grid.exists():
        ref = grid_reference(run, report["scenario"], reference)
    lp = _open(loops_file) if loops and loops_file.exists() else None
    tr = _open(traj) if traj.exists() else None
    try:
        if grid.exists():
            g = _open(grid)
            try:
                scenario = _scenario_of(g)
                f0 = float((scenario.get("physics") or {}).get("f0", 0.0) or 0.0)
                if "hq" in g and ("depth_sph" in g or "depth" in g):
                    # the potential vorticity q = hq / h, h the SPH depth the sum of hq uses
                    h = g["depth_sph"] if "depth_sph" in g else g["depth"]
                    g = g.assign(q=g["hq"] / h)
                    g["q"].attrs["units"] = (
                        f"{h.attrs.get('units', '')}-1 {g['hq'].attrs.get('units', '')}".strip()
                    )
                frames = sorted({0, g.sizes["time"] - 1})
                names = (
                    layout.decode_loop_names(
                        lp.attrs.get(layout.LOOP_NAMES_ATTR), lp.sizes.get("loop", 0)
                    )
                    if lp is not None
                    else []
                )
                for field, label, name, short in (
                    ("depth", "depth h", "depth", "depth h"),
                    ("vorticity", "relative vorticity curl u", "vorticity", "curl u"),
                    (
                        "q",
                        "potential vorticity q = hq / h (as the particles carry it)",
                        "pv",
                        "q = hq / h",
                    ),
                ):
                    if field not in g:
                        continue
                    difference = _reference_difference(g, field, ref, f0)

                    def decorate(ax, when, field=field):
                        if field == "depth" and tr is not None:
                            _draw_particles(ax, tr, when)
                        if lp is not None:
                            _draw_loops(ax, lp, g, when, names)

                    fig, _ = _field_panels(plt, g, field, short, frames, difference, decorate)
                    fig.suptitle(f"{stem}: {label}")
                    save(fig, name)
            finally:
                g.close()
    finally:
        if lp is not None:
            lp.close()
        if tr is not None:
            tr.close()
    if reference is not None:
        _error_figures(plt, run, report, reference, stem, save, ref=ref)
    return written


def _reference_difference(g, field, ref, f0):
    """``(run - reference, label)`` of ``field`` at the run's last grid frame, or None:
    the reference's q is ``(curl u + f0) / h`` of its fields."""
    if ref is None:
        return None
    _, fields = ref
    if field == "q":
        if "vorticity" not in fields or "depth" not in fields:
            return None
        theirs = (np.asarray(fields["vorticity"], float) + f0) / np.asarray(fields["depth"], float)
    elif field in fields:
        theirs = np.asarray(fields[field], float)
    else:
        return None
    ours = np.asarray(g[field].isel(time=-1).values, float)
    return ours - theirs, "run - reference"


def _draw_particles(ax, tr, when):
    """A sample of the particles at ``when`` (all of them would draw the lattice)."""
    i = _frame_at(tr["time"].values, when)
    if i is None:
        return
    tl = tr.isel(time=i)
    px, py = np.asarray(tl["x"].values), np.asarray(tl["y"].values)
    pick = np.random.default_rng(0).permutation(px.size)[:PARTICLES_SHOWN]
    ax.plot(px[pick], py[pick], ".", color="k", ms=1.5, alpha=0.4)


MOVIE_FIELDS = ("particles",) + layout.GRID_FIELDS
#: a movie lasts at least this long (seconds), however few frames the run wrote
MOVIE_MIN_SECONDS = 5.0
#: the frame rates a movie is played at, fastest first: each a whole number of a GIF's
#: centiseconds a frame (10, 20, 25, 50), so that a GIF lasts what it says
MOVIE_RATES = (10, 5, 4, 2)


def movie_timing(frames, fps=MOVIE_RATES[0]):
    """``(rate, hold)`` for a movie of ``frames`` output frames: the fastest of
    :data:`MOVIE_RATES` (at most ``fps``) at which they last ``MOVIE_MIN_SECONDS``, or, with
    too few frames for that, the slowest rate with each frame held for ``hold`` frames.
    The movie then lasts ``frames * hold / rate`` seconds."""
    rates = [r for r in MOVIE_RATES if r <= fps] or [MOVIE_RATES[-1]]
    for rate in rates:
        if frames / rate >= MOVIE_MIN_SECONDS:
            return rate, 1
    rate = rates[-1]
    return rate, max(1, math.ceil(MOVIE_MIN_SECONDS * rate / max(frames, 1)))


def movie(path, outdir, field, stem=None, fps=MOVIE_RATES[0]):
    """An animation of ``field`` (a grid field, or ``particles``: every particle coloured by
    its PV label) over the run's output frames: MP4 when ffmpeg is there, else GIF (Pillow,
    always there). It lasts at least ``MOVIE_MIN_SECONDS`` (:func:`movie_timing`: at most
    ``fps`` frames a second, fewer, or each frame held, for a run with few frames). Returns
    ``(file, note)``, the note saying which writer was used and how long the movie is."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if field not in MOVIE_FIELDS:
        raise InputError(f"--movie {field!r}: choose one of {', '.join(MOVIE_FIELDS)}")
    run = find_run(path)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = stem or figure_stems([path])[str(path)]
    source = run / (layout.TRAJECTORIES if field == "particles" else layout.GRID)
    if not source.exists():
        raise InputError(f"--movie {field}: {path} has no {source.name}")
    ds = _open(source)
    try:
        if field != "particles" and field not in ds:
            raise InputError(f"--movie {field}: {source} has no {field!r} (output.grid_fields)")
        times = np.asarray(ds["time"].values, float)
        fig, ax = plt.subplots(figsize=FIGURE_SIZE)
        ax.set_xlabel("x" + _unit(ds, "x"))
        ax.set_ylabel("y" + _unit(ds, "y"))
        ax.set_aspect("equal")
        if field == "particles":
            pv = np.asarray(ds["pv"].values, float)
            art = ax.scatter(ds["x"].values[0], ds["y"].values[0], c=pv, s=2, cmap="viridis")
            fig.colorbar(art, ax=ax, label="PV label q" + _unit(ds, "pv"))
            L = _box(ds)
            ax.set_xlim(0, L[0])
            ax.set_ylim(0, L[1])

            def frame(i):
                art.set_offsets(np.column_stack([ds["x"].values[i], ds["y"].values[i]]))
                ax.set_title(f"{stem}: particles at t = {times[i]:.4g}")
                return (art,)
        else:
            data = np.asarray(ds[field].values, float)
            lo, hi = float(np.nanmin(data)), float(np.nanmax(data))
            signed = lo < 0 < hi
            m = max(-lo, hi)
            art = ax.pcolormesh(
                ds["x"].values,
                ds["y"].values,
                data[0],
                shading="auto",
                cmap="RdBu_r" if signed else "viridis",
                vmin=-m if signed else lo,
                vmax=m if signed else hi,
            )
            fig.colorbar(art, ax=ax, label=field + _unit(ds, field))

            def frame(i):
                art.set_array(data[i].ravel())
                ax.set_title(f"{stem}: {field} at t = {times[i]:.4g}")
                return (art,)

        rate, hold = movie_timing(len(times), fps)
        anim = animation.FuncAnimation(
            fig,
            frame,
            frames=np.repeat(np.arange(len(times)), hold),
            blit=False,
            cache_frame_data=False,
        )
        timing = (
            f"{len(times)} frames at {rate} a second"
            + (f", each shown {hold} times" if hold > 1 else "")
            + f": {len(times) * hold / rate:.3g} s"
        )
        if animation.writers.is_available("ffmpeg"):
            target, writer, note = (
                outdir / f"{stem}_{field}.mp4",
                animation.FFMpegWriter(fps=rate),
                f"ffmpeg; {timing}",
            )
        else:
            target, writer, note = (
                outdir / f"{stem}_{field}.gif",
                animation.PillowWriter(fps=rate),
                f"no ffmpeg here: a GIF instead of an MP4; {timing}",
            )
        anim.save(target, writer=writer, dpi=100)
        plt.close(fig)
    finally:
        ds.close()
    return target, note


def _box(ds):
    try:
        sc = yaml12.load(ds.attrs.get(layout.SCENARIO_ATTR, "")) or {}
        d = sc.get("domain") or {}
        return float(d.get("Lx", 1.0)), float(d.get("Ly", 1.0))
    except Exception:
        return 1.0, 1.0


def _draw_loops(ax, lp, grid, when=None, names=None):
    """The loops of ``loops.nc`` at its record at ``when`` (the last record if None; none
    where it has no record then), folded into the box, as thin dark lines, each labelled
    with its name beside its highest point; returns the lines drawn."""
    from matplotlib import patheffects

    Lx = float(grid["x"].values[-1] + grid["x"].values[0])
    Ly = float(grid["y"].values[-1] + grid["y"].values[0])
    times = np.asarray(lp["time"].values, float)
    i = times.size - 1 if when is None else _frame_at(times, when)
    if i is None or i < 0:
        return []
    frame = lp.isel(time=i)
    n = np.asarray(frame[layout.LOOP_NPOINTS].values)
    xs = np.asarray(frame["loop_x"].values)
    ys = np.asarray(frame["loop_y"].values)
    if names is None:
        names = layout.decode_loop_names(lp.attrs.get(layout.LOOP_NAMES_ATTR), n.size)
    lines = []
    for j in range(n.size):
        if n[j] < 1:
            continue
        x = np.mod(np.append(xs[j, : n[j]], xs[j, 0]), Lx)
        y = np.mod(np.append(ys[j, : n[j]], ys[j, 0]), Ly)
        # break the line where it wraps round the box
        jump = (np.abs(np.diff(x)) > Lx / 2) | (np.abs(np.diff(y)) > Ly / 2)
        x = np.insert(x.astype(float), np.flatnonzero(jump) + 1, np.nan)
        y = np.insert(y.astype(float), np.flatnonzero(jump) + 1, np.nan)
        (line,) = ax.plot(x, y, "-", color=LOOP_COLOUR, lw=LOOP_WIDTH, label=names[j])
        lines.append(line)
        top = int(np.nanargmax(y))
        # (a faint light edge keeps the dark name legible on a dark part of the map)
        ax.annotate(
            names[j],
            (x[top], y[top]),
            xytext=(0, 2),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize="x-small",
            color=LOOP_COLOUR,
            annotation_clip=True,
            path_effects=[patheffects.withStroke(linewidth=1.5, foreground="w", alpha=0.6)],
        )
    return lines


def _momentum_form(ds):
    try:
        return yaml12.load(ds.attrs.get(layout.SCENARIO_ATTR, "")).get("momentum", "?")
    except Exception:
        return "?"


def _save(fig, path, formats=("png",)):
    """Write ``fig`` as ``path.FORMAT`` for each format; returns the files."""
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    out = []
    for fmt in formats:
        target = path.with_name(f"{path.name}.{fmt}")
        fig.savefig(target, dpi=FIGURE_DPI)
        out.append(target)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out

"""The run's health watch: the loops' flags and the quality measures' crossings.

:class:`HealthWatch` is one callback that owns everything the run knows of its health: the
loops' initial areas and the flags seen so far, the quality measures' first values, and
what was found when. :class:`~.simulation.Diagnostics` asks it for each record's loop
status (a column of ``diagnostics.nc``); on its schedule it tells ``warn`` of each new
finding; at the end it gives the files' closing attributes; a checkpoint saves it, so a
resumed run neither forgets nor repeats a finding.
"""

import json
import math

import numpy as np

from . import layout

#: the smallest scale of a quality measure, relative to the wave speed, at which the run
#: watches it (:meth:`HealthWatch._quality_resolved`)
QUALITY_SCALE_MIN = 1e-6


class HealthWatch:
    """Watches the ``loops`` (the core's, or None; ``loop_names``, ``area_tolerance`` per
    loop) and the quality measures on ``grid`` (``quality``: recorded at all;
    ``quality_tolerance``: None watches none) of a run of ``model`` whose first depth
    maximum is ``depth_ref``; due on ``schedule`` (the diagnostics'), when it tells
    ``warn`` (a callable taking a message) what it found since it last told. ``restored``:
    a resumed run's checkpoint, whose findings were told already."""

    def __init__(
        self,
        schedule,
        warn,
        *,
        model,
        depth_ref,
        grid,
        loops=None,
        loop_names=(),
        area_tolerance=(),
        quality=False,
        quality_tolerance=None,
        restored=None,
    ):
        self.schedule, self.warn = schedule, warn
        self.model, self.depth_ref, self.grid = model, float(depth_ref), grid
        self.loops, self.quality = loops, bool(quality)
        self.loop_names = list(loop_names)
        self.area_tolerance = np.asarray(area_tolerance, float)
        self.quality_tolerance = quality_tolerance
        self.area0 = self.loop_seen = self.quality0 = None
        self.loop_events, self.quality_events = [], []
        if restored is not None:
            self.restore(restored)
        self.told = len(self.quality_events), len(self.loop_events)

    def __call__(self, sim, frame):
        frame.diagnostics  # noqa: B018 (computes the record, and with it the findings)
        quality = self.quality_events[self.told[0] :]
        loops = self.loop_events[self.told[1] :]
        for text in [e["text"] for e in quality] + loops:  # in the order a record finds them
            self.warn(text)
        self.told = len(self.quality_events), len(self.loop_events)

    def loop_status(self, row, st):
        """The record's loop status flags (``layout.LOOP_FLAGS``), one per loop; a flag a
        loop raises for the first time is a finding."""
        area = row["loop_area"]
        if self.area0 is None:
            self.area0 = area.copy()
            self.loop_seen = np.zeros(area.size, dtype="i4")
        flags = layout.LOOP_FLAGS
        status = np.where(self.loops.capped(), flags["point_limit_reached"], 0)
        status |= np.where(self.loops.folded(st), flags["folded"], 0)
        changed = np.abs(area - self.area0) > self.area_tolerance * np.abs(self.area0)
        status |= np.where(changed & (self.area0 != 0), flags["area_changed"], 0)
        status = status.astype("i4")
        for j in np.flatnonzero(status & ~self.loop_seen):
            for name in layout.loop_flag_names(status[j] & ~self.loop_seen[j]):
                detail = {
                    "point_limit_reached": f" ({row[layout.LOOP_NPOINTS][j]} points)",
                    "area_changed": f" (now {area[j] / self.area0[j]:.3g} times the initial area)",
                }.get(name, "")
                text = (
                    f"loop {j} ({self.loop_names[j] if j < len(self.loop_names) else j}) "
                    f"{layout.LOOP_FLAG_TEXT[name]}{detail}, at step {st.nstep} (t = "
                    f"{st.t:.6g})"
                )
                self.loop_events.append(text)
        self.loop_seen |= status
        return status

    def _quality_resolved(self, stepper, st):
        """Whether each quality measure's scale (rms U, rms curl u on the grid) is resolved
        at the start: at least ``QUALITY_SCALE_MIN`` of the wave speed (over the box's
        shorter side, for the vorticity). A flow at rest, or a perturbation of 1e-10, has
        no scale to be relative to: its measure is round-off over round-off, and is not
        watched."""
        c = math.sqrt(self.model.c0 * self.depth_ref)
        speed = float(np.sqrt(np.mean(st.u**2 + st.v**2)))
        g = stepper.sums.fields_at(self.grid.X, self.grid.Y)
        zeta = float(np.sqrt(np.mean(g["vorticity"] ** 2)))
        side = min(self.model.Lx, self.model.Ly)
        return speed >= QUALITY_SCALE_MIN * c, zeta >= QUALITY_SCALE_MIN * c / side

    def quality_status(self, row, stepper, st):
        """Records (and tells) the first record at which a quality measure has grown by
        more than ``quality_tolerance`` over its first value (which is the kernel's
        interpolation error of the initial state, not noise)."""
        tol = self.quality_tolerance
        if tol is None:
            return
        if self.quality0 is None:
            self.quality0 = {
                key: float(row[key])
                for key, on in zip(
                    ("u_U_rms_rel", "hq_rms_rel"), self._quality_resolved(stepper, st)
                )
                if on
            }
        crossed = {e["measure"] for e in self.quality_events}
        for key, start in self.quality0.items():
            value = float(row[key])
            if key in crossed or not value - start > tol:
                continue
            text = (
                f"the flow's quality {key} grew from {start:.3g} to {value:.3g}, past "
                f"diagnostics.quality_tolerance={tol:g}, at step {st.nstep} (t = "
                f"{st.t:.6g}): the SPH fields no longer follow the particles "
                "(particle noise, or scales the kernel does not resolve; docs/model.md "
                "§10)"
            )
            self.quality_events.append(
                {
                    "measure": key,
                    "value": value,
                    "step": int(st.nstep),
                    "time": float(st.t),
                    "text": text,
                }
            )

    def attrs(self):
        """``(attrs, flagged)``: the files' closing attributes of the loops' health and the
        quality's, and whether either was flagged (a complete run is then complete with
        warnings)."""
        attrs = {}
        if self.loops is not None:
            attrs[layout.LOOP_HEALTH_ATTR] = "\n".join(self.loop_events) or "healthy"
        if self.quality:
            events = self.quality_events
            attrs[layout.QUALITY_HEALTH_ATTR] = (
                "\n".join(e["text"] for e in events) or "within tolerance"
            )
            attrs[layout.QUALITY_CROSSED_ATTR] = json.dumps(
                {e["measure"]: {k: e[k] for k in ("step", "time", "value")} for e in events}
            )
        return attrs, bool(self.loop_events or self.quality_events)

    def checkpoint(self):
        out = {}
        if self.area0 is not None:
            out["diagnostics_loop_area0"] = self.area0
            out["diagnostics_loop_seen"] = self.loop_seen
            out["diagnostics_loop_events"] = np.array(json.dumps(self.loop_events))
        if self.quality0 is not None:
            out["diagnostics_quality0"] = np.array(json.dumps(self.quality0))
            out["diagnostics_quality_events"] = np.array(json.dumps(self.quality_events))
        return out

    def restore(self, data):
        if "diagnostics_loop_area0" in data:
            self.area0 = np.array(data["diagnostics_loop_area0"], float)
            self.loop_seen = np.array(data["diagnostics_loop_seen"], dtype="i4")
            self.loop_events = list(json.loads(str(data["diagnostics_loop_events"])))
        if "diagnostics_quality0" in data:
            self.quality0 = dict(json.loads(str(data["diagnostics_quality0"])))
            self.quality_events = list(json.loads(str(data["diagnostics_quality_events"])))

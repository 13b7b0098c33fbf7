"""The run loop: frames, diagnostics and callbacks, over one list of activities.

In the spirit of Oceananigans' ``Simulation``: the loop knows nothing of files. Its
activities are the writers, the callbacks and the checkpointer, each with a schedule
(:mod:`.schedules`). It steps the :class:`core.Stepper` in blocks up to the next step at
which one of them may be due (never past a stop step), asking the stepper to fuse the depth
into the last kick of a block when a record will need it. After each block it builds a
:class:`Frame` (the state at that step, with the depth, the diagnostic record and the grid
fields computed on first use and shared by everyone who asks), runs the non-finite check
and every due activity in order, then answers a stop request (a signal).

Step schedules are whole numbers of steps (the plan resolves model-time intervals to
steps); a writer's stop step is always due, so every writer records the last state. A block
is also kept short enough (about :data:`BLOCK_SECONDS` of stepping) that a stop request or
a wall-clock schedule is answered promptly; block boundaries do not change the trajectory.
"""

import math
import signal
import time
from functools import cached_property

import numba
import numpy as np

from . import core, layout
from .remesh import RemeshError
from .schedules import Always, Every, WallTimeInterval

__all__ = [
    "BLOCK_SECONDS",
    "Diagnostics",
    "EnergyCheck",
    "Every",
    "Frame",
    "Grid",
    "ProgressReport",
    "Remesh",
    "Simulation",
    "Stop",
    "ThreadGovernor",
    "WallClockLimit",
]

BLOCK_SECONDS = 2.0


class Grid:
    """Cell centres of the regular output grid (also the quality measures' grid)."""

    def __init__(self, Lx, Ly, shape):
        gnx, gny = shape
        self.x = (np.arange(gnx) + 0.5) * Lx / gnx
        self.y = (np.arange(gny) + 0.5) * Ly / gny
        self.X, self.Y = np.meshgrid(self.x, self.y)
        self.shape = self.X.shape


class Stop(Exception):
    """Ends :meth:`Simulation.run` with a ``status`` and a message."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = status


class Diagnostics:
    """The diagnostic record of a state (``layout.DIAGNOSTIC_VARIABLES`` and the optional
    groups), from the core's diagnostic functions. Keeps the reference energies ``E0, H0``
    of the first record for the relative changes (saved in checkpoints; ``restored``: the
    checkpoint of a resumed run). ``health``: the :class:`~.health.HealthWatch` that
    derives each record's loop status and watches the quality measures."""

    def __init__(
        self,
        model,
        *,
        depth_ref,
        omega_max_dt,
        enstrophy,
        quality,
        grid,
        loops,
        health=None,
        restored=None,
    ):
        self.model = model
        self.depth_ref = float(depth_ref)
        self.omega_max_dt = float(omega_max_dt)
        self.enstrophy = bool(enstrophy)
        self.quality = bool(quality)
        self.grid = grid
        self.loops = loops
        self.health = health
        self.E0 = self.H0 = None
        if restored is not None:
            self.restore(restored)

    @property
    def optional(self):
        return tuple(
            g for g, on in (("enstrophy", self.enstrophy), ("quality", self.quality)) if on
        )

    def row(self, stepper, depth):
        st = stepper.state
        d = core.summary(self.model, st, depth)
        if self.E0 is None:
            self.E0, self.H0 = d["E"], d["H"]
        scale = math.sqrt(d["depth_max"] / self.depth_ref) if d["depth_max"] > 0 else 1.0
        row = {
            "step": d["step"],
            "E": d["E"],
            "H": d["H"],
            "E_rel_change": d["E"] / self.E0 - 1.0,
            "H_rel_change": d["H"] / self.H0 - 1.0,
            "momentum_mass_x": d["momentum_mass"][0],
            "momentum_mass_y": d["momentum_mass"][1],
            "momentum_x": d["momentum"][0],
            "momentum_y": d["momentum"][1],
            "mass": d["mass"],
            "depth_min": d["depth_min"],
            "depth_max": d["depth_max"],
            "omega_max_dt": self.omega_max_dt * scale,
        }
        if self.enstrophy:
            row["enstrophy_q"], row["enstrophy_q2"] = core.enstrophy(st)
        if self.quality:
            row["u_U_rms_rel"], row["hq_rms_rel"] = core.quality(
                sums=stepper.sums, grid_x=self.grid.X, grid_y=self.grid.Y, f0=self.model.f0
            )
            if self.health is not None:
                self.health.quality_status(row, stepper, st)
        if self.loops is not None:
            row.update(self.loops.circulations(st, self.model.f0))
            row[layout.LOOP_STATUS] = (
                self.health.loop_status(row, st)
                if self.health is not None
                else np.zeros(row["loop_area"].size, dtype="i4")
            )
        return row

    def checkpoint(self):
        out = {"diagnostics_E0_H0": np.array([self.E0, self.H0], dtype=float)}
        if self.health is not None:
            out.update(self.health.checkpoint())
        return out

    def restore(self, data):
        self.E0, self.H0 = (float(v) for v in data["diagnostics_E0_H0"])


class Frame:
    """The state at one step, with what writers and callbacks ask of it computed once."""

    def __init__(self, sim):
        self.sim = sim
        self.stepper = sim.stepper
        self.state = sim.stepper.state
        self.step = self.state.nstep
        self.diagnostics_s = 0.0  # time spent on the depth and the diagnostic record

    def _timed(self, t0):
        spent = time.perf_counter() - t0
        self.diagnostics_s += spent
        self.sim.timers["diagnostics_s"] += spent

    @cached_property
    def depth(self):
        t0 = time.perf_counter()
        d = self.stepper.depth()
        self._timed(t0)
        return d

    @cached_property
    def diagnostics(self):
        depth = self.depth
        t0 = time.perf_counter()
        row = self.sim.diagnostics.row(self.stepper, depth)
        self._timed(t0)
        if not all(np.all(np.isfinite(v)) for v in row.values()):
            raise Stop(
                "unstable", f"non-finite diagnostics at step {self.step} (t = {self.state.t:.6g})"
            )
        return row

    @cached_property
    def grid_fields(self):
        g = self.sim.diagnostics.grid
        return self.stepper.fields_at(g.X, g.Y)

    @cached_property
    def grid_fields_shepard(self):
        """The grid fields with the Shepard-normalised depth as well."""
        g = self.sim.diagnostics.grid
        return self.stepper.fields_at(g.X, g.Y, shepard=True)


# -- callbacks ------------------------------------------------------------------------------


class EnergyCheck:
    """Stops the run (``unstable``) when the conserved energy's relative change passes
    ``tolerance`` (E under (3.6), H under (3.7)); due with the diagnostics."""

    def __init__(self, schedule, key, tolerance):
        self.schedule, self.key, self.tolerance = schedule, key, float(tolerance)

    def __call__(self, sim, frame):
        err = abs(frame.diagnostics[f"{self.key}_rel_change"])
        if err > self.tolerance:
            raise Stop(
                "unstable",
                f"the relative change of {self.key} reached {err:.3g} at "
                f"step {frame.step} (t = {frame.state.t:.6g}), past "
                f"diagnostics.energy_tolerance={self.tolerance:g}",
            )


class Remesh:
    """Remeshes the particles (:class:`~.remesh.Remesher`) when due, after the writers
    have recorded the state before it; a remesh that cannot be made stops the run as
    ``unstable``. Keep it after the callbacks that read the frame, and before those that
    may pause the run (whose checkpoint must hold the remeshed state: a resume does not
    record its first step again)."""

    def __init__(self, schedule, remesher):
        self.schedule, self.remesher = schedule, remesher

    def __call__(self, sim, frame):
        try:
            self.remesher(sim.stepper)
        except RemeshError as exc:
            raise Stop("unstable", str(exc)) from None


class WallClockLimit:
    """Pauses the run (status ``paused``) once it has run ``seconds`` of wall-clock time."""

    def __init__(self, seconds):
        self.seconds = float(seconds)
        self.schedule = WallTimeInterval(self.seconds)

    def __call__(self, sim, frame):
        raise Stop(
            "paused",
            f"paused at step {frame.step} after the wall-clock limit of "
            f"{self.seconds / 60:g} minutes",
        )


class ThreadGovernor:
    """Keeps the run at the thread count that steps fastest, for a run whose count was not
    given: all of its cores while they are free, one thread while other work shares them.

    Threads wait for each other at the end of every parallel loop, so a thread that shares
    its core with another process holds all of them back: with one of two cores busy, two
    threads ran 2.6x slower than one (docs/performance.md). The governor measures the
    core's steps per second of core time at each candidate count (``threads`` and 1, for
    ``measure_seconds`` of core time each), keeps the fastest, and tries the others again
    every ``probe_seconds``. The results do not depend on the thread count, so switching
    changes nothing but the speed. ``set_threads`` is numba's (a parameter for the tests).
    """

    schedule = Always()

    def __init__(
        self,
        threads,
        *,
        note=None,
        set_threads=None,
        measure_seconds=0.5,
        probe_seconds=30.0,
        clock=time.monotonic,
    ):
        self.options = sorted({int(threads), 1}, reverse=True)
        self.set_threads = set_threads or numba.set_num_threads
        self.note = note
        self.measure_seconds = float(measure_seconds)
        self.probe_seconds = float(probe_seconds)
        self.clock = clock
        self.current = self.options[0]
        self.rates = {}  # threads -> (steps per core second, when measured)
        self.mark = None  # (core seconds, step) when the current count was set
        self.noted = False

    def __call__(self, sim, frame):
        if len(self.options) == 1:
            return
        core_s, step = sim.timers["core_s"], frame.step
        if self.mark is None:
            self.mark = core_s, step
            return
        spent = core_s - self.mark[0]
        if spent < self.measure_seconds:
            return
        now = self.clock()
        self.rates[self.current] = ((step - self.mark[1]) / spent, now)
        stale = [
            t
            for t in self.options
            if t not in self.rates or now - self.rates[t][1] > self.probe_seconds
        ]
        best = max(self.rates, key=lambda t: self.rates[t][0])
        nxt = stale[0] if stale else best
        if not stale and best != self.options[0] and not self.noted and self.note:
            slow = self.rates[self.options[0]][0] / self.rates[best][0]
            self.note(
                f"other work shares the cores: stepping with {best} thread(s) "
                f"({self.options[0]} ran {slow:.2f}x as fast); trying "
                f"{self.options[0]} again every {self.probe_seconds:g} s"
            )
            self.noted = True
        if nxt != self.current:
            self.set_threads(nxt)
            self.current = nxt
        self.mark = core_s, step


class ProgressReport:
    """Feeds a progress display (:mod:`.progress`) after every block."""

    schedule = Always()

    def __init__(self, progress):
        self.progress = progress

    def __call__(self, sim, frame):
        self.progress.update(frame.step, frame.state.t, sim.timers["core_s"])


# -- the loop -------------------------------------------------------------------------------


class Simulation:
    """Runs a stepper to ``stop_step`` with writers, callbacks and a checkpointer.

    They are its activities, walked in one list: the ``writers`` (the diagnostics writer
    first), the ``callbacks``, then the ``checkpointer``; each has a ``schedule``
    (:mod:`.schedules`) and is called with the simulation and the :class:`Frame` where it
    is due. :meth:`request_stop` (from a signal handler) ends the run, as
    ``interrupted``, after the current block. ``restored``: the checkpoint a resumed run
    continues from, whose timers go on (the stepper and the diagnostics restore their
    own parts).
    """

    def __init__(
        self,
        stepper,
        *,
        stop_step,
        diagnostics,
        writers=(),
        callbacks=(),
        checkpointer=None,
        block_seconds=BLOCK_SECONDS,
        restored=None,
    ):
        self.stepper = stepper
        self.stop_step = int(stop_step)
        self.diagnostics = diagnostics
        self.writers = list(writers)
        self.callbacks = list(callbacks)
        self.checkpointer = checkpointer
        self.activities = (
            self.writers + self.callbacks + ([checkpointer] if checkpointer is not None else [])
        )
        self.block_seconds = float(block_seconds)
        self.stop_signal = None
        self.timers = {
            key: 0.0 if restored is None else float(restored.get(f"timers_{key}", 0.0))
            for key in ("core_s", "diagnostics_s")
        }
        self._max_block = 1

    @property
    def step(self):
        return self.stepper.state.nstep

    def request_stop(self, signum):
        """Stop after the current block, as ``interrupted`` by signal ``signum``; asked a
        second time, stop at once (:class:`KeyboardInterrupt`: the last checkpoint
        stands)."""
        if self.stop_signal is not None:
            raise KeyboardInterrupt
        self.stop_signal = signum

    def _next_stop(self, k):
        nxt = min(
            (a.schedule.next_after(k, self.stop_step) for a in self.activities),
            default=self.stop_step,
        )
        return min(nxt, self.stop_step, k + self._max_block)

    def _check_finite(self, frame):
        st = self.stepper.state
        if not core.all_finite(st.x, st.y, st.u, st.v):
            raise Stop("unstable", f"non-finite values at step {frame.step} (t = {st.t:.6g})")

    def prime(self):
        """Before the first record: the first kick's force and the depth in one pass
        (counted as core time; the step would compute that force anyway)."""
        t0 = time.perf_counter()
        self.stepper.prime()
        self.timers["core_s"] += time.perf_counter() - t0

    def record(self):
        """Run the due activities at the current step, then answer a stop request."""
        frame = Frame(self)
        k, stop = frame.step, self.stop_step
        self._check_finite(frame)
        for a in self.activities:
            if a.schedule.due(k, stop):
                a(self, frame)
                a.schedule.actuated(k)
        if self.stop_signal is not None:
            name = signal.Signals(self.stop_signal).name
            raise Stop("interrupted", f"interrupted at step {k} by {name}")

    def run(self, record_first=False):
        """Step to the stop step; returns ``(status, message)`` with status ``complete``,
        ``unstable``, ``interrupted`` or ``paused``. ``record_first``: run the activities
        at the current step first (a fresh run's step 0)."""
        try:
            if record_first:
                self.record()
            while self.step < self.stop_step:
                k = self.step
                nxt = self._next_stop(k)
                depth = any(
                    w.needs_depth and w.schedule.due(nxt, self.stop_step) for w in self.writers
                )
                t0 = time.perf_counter()
                self.stepper.step(nxt - k, depth_at_end=depth)
                spent = time.perf_counter() - t0
                self.timers["core_s"] += spent
                per_step = spent / (nxt - k)
                self._max_block = (
                    max(1, int(self.block_seconds / per_step)) if per_step > 0 else 1 << 30
                )
                self.record()
        except Stop as stop:
            return stop.status, str(stop)
        return "complete", None

    def breakdown(self, wall):
        """Where ``wall`` seconds went: core, diagnostics, output (the writers), other."""
        core_s, diag_s = self.timers["core_s"], self.timers["diagnostics_s"]
        out_s = sum(w.seconds for w in self.writers)
        return {
            "total_s": wall,
            "core_s": core_s,
            "diagnostics_s": diag_s,
            "output_s": out_s,
            "other_s": wall - core_s - diag_s - out_s,
        }

    def checkpoint(self):
        """The simulation's part of a checkpoint: stepper, reference energies, records."""
        data = self.stepper.checkpoint()
        data.update(self.diagnostics.checkpoint())
        for w in self.writers:
            data[f"records_{w.filename}"] = np.int64(w.records)
            data[f"last_record_{w.filename}"] = np.array(w.last_record_digest())
        for key, v in self.timers.items():
            data[f"timers_{key}"] = np.float64(v)
        return data

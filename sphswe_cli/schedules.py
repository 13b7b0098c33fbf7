"""Schedules: when an activity of a run (a writer, a callback, the checkpointer) is due.

As in Oceananigans, a schedule is an object. The :class:`~.simulation.Simulation` asks
each activity's schedule, at the end of every block of steps, whether it is ``due`` at that
step; before a block it asks ``next_after`` a step, the next step at which the schedule may
be due (``math.inf`` where it keeps no steps, as a wall-clock interval), and ends the block
there. After an activity has run, its schedule is told (``actuated``): an interval of
wall-clock time counts from then.

* :class:`Every` ``n`` steps (and at the stop step, and the start, unless told not);
* :class:`Always`: after every block;
* :class:`WallTimeInterval`: once that much wall-clock time has passed;
* :class:`AnyOf` several: due when one of them is.

Model-time intervals are resolved to steps by the plan, so a run's records fall on whole
steps; a wall-clock schedule changes when an activity runs, never the trajectory.
"""

import math
import time


class Schedule:
    """Due at some steps; the base of the schedules below."""

    def due(self, step, stop):
        """Whether the activity runs at ``step`` (``stop``: the run's stop step)."""
        raise NotImplementedError

    def next_after(self, step, stop):
        """The next step after ``step`` at which this may be due (``math.inf``: none)."""
        return math.inf

    def actuated(self, step):
        """The activity ran at ``step``."""


class Every(Schedule):
    """Due every ``steps`` steps, at step 0 unless ``at_start`` is false, and at the stop
    step unless ``at_stop`` is false (so every writer records the last state)."""

    def __init__(self, steps, *, at_start=True, at_stop=True):
        if int(steps) < 1:
            raise ValueError(f"a schedule needs at least one step, got {steps!r}")
        self.steps = int(steps)
        self.at_start, self.at_stop = bool(at_start), bool(at_stop)

    def due(self, step, stop):
        if step % self.steps == 0:
            return step > 0 or self.at_start
        return self.at_stop and step == stop

    def next_after(self, step, stop):
        return min(stop, (step // self.steps + 1) * self.steps)


class Always(Schedule):
    """Due after every block (whose ends the other schedules and the block length set)."""

    def due(self, step, stop):
        return True


class WallTimeInterval(Schedule):
    """Due once ``seconds`` of wall-clock time (``clock``) have passed since it was made,
    or since its activity last ran."""

    def __init__(self, seconds, clock=time.monotonic):
        self.seconds = float(seconds)
        self.clock = clock
        self.last = clock()

    def due(self, step, stop):
        return self.clock() - self.last >= self.seconds

    def actuated(self, step):
        self.last = self.clock()


class AnyOf(Schedule):
    """Due when any of ``schedules`` is (none: never)."""

    def __init__(self, *schedules):
        self.schedules = tuple(schedules)

    def due(self, step, stop):
        return any(s.due(step, stop) for s in self.schedules)

    def next_after(self, step, stop):
        return min((s.next_after(step, stop) for s in self.schedules), default=math.inf)

    def actuated(self, step):
        for s in self.schedules:
            s.actuated(step)

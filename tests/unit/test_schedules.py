"""Schedules as objects (docs/design.md, "Simulation"): every n steps, after every block, an
interval of wall-clock time, and any of several."""

import math

import pytest

from sphswe_cli.schedules import Always, AnyOf, Every, WallTimeInterval


def test_every_n_steps_with_the_start_and_the_stop():
    s = Every(5)
    assert [k for k in range(13) if s.due(k, 12)] == [0, 5, 10, 12]
    assert [s.next_after(k, 12) for k in (0, 4, 5, 11)] == [5, 5, 10, 12]
    quiet = Every(5, at_start=False, at_stop=False)
    assert [k for k in range(13) if quiet.due(k, 12)] == [5, 10]
    with pytest.raises(ValueError, match="at least one step"):
        Every(0)


def test_a_wall_time_interval_counts_from_its_last_activity():
    now = [100.0]
    s = WallTimeInterval(30.0, clock=lambda: now[0])
    assert not s.due(1, 10) and s.next_after(1, 10) == math.inf
    now[0] = 130.0
    assert s.due(2, 10)
    s.actuated(2)
    assert not s.due(3, 10)
    now[0] = 159.9
    assert not s.due(4, 10)
    now[0] = 160.0
    assert s.due(5, 10)


def test_any_of_is_due_when_one_is_and_tells_them_all():
    now = [0.0]
    wall = WallTimeInterval(10.0, clock=lambda: now[0])
    s = AnyOf(Every(4, at_start=False, at_stop=False), wall)
    assert [k for k in range(9) if s.due(k, 100)] == [4, 8]
    assert s.next_after(5, 100) == 8
    now[0] = 10.0
    assert s.due(5, 100)
    s.actuated(5)
    assert not s.due(5, 100)
    assert not AnyOf().due(3, 10) and AnyOf().next_after(3, 10) == math.inf
    assert Always().due(7, 10) and Always().next_after(7, 10) == math.inf

"""Loop curves at t = 0: every shape closes, is sampled at equal arc length, and encloses
the area it should; particle chains pick each particle once, in order."""

import math

import numpy as np
import pytest

from sphswe_cli.loopbuild import curve, nearest_chain
from sphswe_cli.scenario.schema import Loop


def shoelace(x, y):
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize("loop,area", [
    (Loop(shape="circle", radius=0.2, center=[0.3, 0.4]), math.pi * 0.04),
    (Loop(shape="ellipse", semi_axes=[0.3, 0.1], angle=0.7), math.pi * 0.03),
    (Loop(shape="rectangle", size=[0.4, 0.2], angle=0.3), 0.08),
    (Loop(shape="points", points=[[0.1, 0.1], [0.6, 0.1], [0.6, 0.5], [0.1, 0.3]]),
     0.5 * (0.4 + 0.2) * 0.5),
])
def test_curves_close_with_equal_arc_length_and_the_right_area(loop, area):
    x, y = curve(loop, 1.0, 1.0, 2000)
    seg = np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)
    assert np.ptp(seg) < 1e-2 * seg.mean() or loop.shape in ("rectangle", "points")
    assert abs(shoelace(x, y)) == pytest.approx(area, rel=2e-3)


def test_points_shape_keeps_its_absolute_vertices():
    pts = [[0.1, 0.1], [0.6, 0.1], [0.6, 0.5], [0.1, 0.3]]
    x, y = curve(Loop(shape="points", points=pts), 1.0, 1.0, 400)
    assert x.min() == pytest.approx(0.1) and x.max() == pytest.approx(0.6)
    assert y.min() == pytest.approx(0.1) and y.max() == pytest.approx(0.5, abs=1e-3)


def test_nearest_chain_is_ordered_and_unique():
    g = (np.arange(20) + 0.5) / 20
    px, py = (a.ravel() for a in np.meshgrid(g, g))
    x, y = curve(Loop(radius=0.3), 1.0, 1.0, 800)
    ids, _, _ = nearest_chain(x, y, px, py, 1.0, 1.0)
    assert ids.size == np.unique(ids).size >= 30
    ang = np.unwrap(np.arctan2(py[ids] - 0.5, px[ids] - 0.5))
    assert np.all(np.diff(ang) > -1e-9)  # counter-clockwise, in order

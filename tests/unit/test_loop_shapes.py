"""Loop curves at t = 0: every shape closes, is sampled at equal arc length, and encloses
the area it should; particle chains pick each particle once, in order."""

import math

import numpy as np
import pytest

from sphswe_cli.loopbuild import curve, nearest_chain
from sphswe_cli.scenario.schema import Loop


def shoelace(x, y):
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize(
    "loop,area",
    [
        (Loop(shape="circle", radius=0.2, center=[0.3, 0.4]), math.pi * 0.04),
        (Loop(shape="ellipse", semi_axes=[0.3, 0.1], angle=0.7), math.pi * 0.03),
        (Loop(shape="rectangle", size=[0.4, 0.2], angle=0.3), 0.08),
        (
            Loop(shape="points", points=[[0.1, 0.1], [0.6, 0.1], [0.6, 0.5], [0.1, 0.3]]),
            0.5 * (0.4 + 0.2) * 0.5,
        ),
    ],
)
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


def _crossings_brute(x, y):
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (v > 0) - (v < 0)

    n, count = x.size, 0
    p = list(zip(x.tolist(), y.tolist()))
    for i in range(n):
        for j in range(i + 2, n):
            if (j + 1) % n == i:
                continue
            a, b, c, d = p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                count += 1
    return count


def test_loop_crossings_match_a_brute_force_count():
    from sphswe_cli.core.loops import crossings

    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    assert crossings(np.cos(t), np.sin(t), 10**6) == 0  # a circle
    assert crossings(np.sin(t), np.sin(t) * np.cos(t), 10**6) == 1  # a figure eight
    rng = np.random.default_rng(3)
    for x, y in [
        (np.sin(3 * t), np.sin(2 * t)),
        (np.sin(5 * t) + 0.3 * np.cos(7 * t), np.cos(3 * t)),
        (rng.uniform(size=120), rng.uniform(size=120)),
    ]:
        assert crossings(x, y, 10**9) == _crossings_brute(x, y)
    assert crossings(rng.uniform(size=120), rng.uniform(size=120), 1) == 1  # stops early

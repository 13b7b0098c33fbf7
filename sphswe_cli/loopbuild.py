"""Loops of a scene at t = 0: curves, tracer points and particle chains (docs/model.md §4)."""

import math

import numpy as np

from . import core
from .errors import InputError


def curve(loop, Lx, Ly, n):
    """``n`` points at equal arc length along the loop's closed curve (counter-clockwise)."""
    cx, cy = loop.center if loop.center is not None else (0.5 * Lx, 0.5 * Ly)
    ca, sa = math.cos(loop.angle), math.sin(loop.angle)
    if loop.shape == "circle":
        r = loop.radius if loop.radius is not None else 0.25 * min(Lx, Ly)
        th = 2 * math.pi * np.arange(n) / n
        return cx + r * np.cos(th), cy + r * np.sin(th)
    if loop.shape == "ellipse":
        a, b = loop.semi_axes
        fine = 2 * math.pi * np.arange(64 * n) / (64 * n)
        px, py = a * np.cos(fine), b * np.sin(fine)
    elif loop.shape == "rectangle":
        w, h = loop.size
        px = np.array([-w / 2, w / 2, w / 2, -w / 2])
        py = np.array([-h / 2, -h / 2, h / 2, h / 2])
    else:
        pts = np.asarray(loop.points, float)
        px, py = pts[:, 0] - cx, pts[:, 1] - cy
        # vertices are absolute: undo the shift and rotation applied below
        ca, sa = 1.0, 0.0
    # resample the closed polygon (px, py) at equal arc length
    cxs = np.append(px, px[0])
    cys = np.append(py, py[0])
    seg = np.hypot(np.diff(cxs), np.diff(cys))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        raise InputError("a loop of shape 'points' must enclose something")
    t = s[-1] * np.arange(n) / n
    qx = np.interp(t, s, cxs)
    qy = np.interp(t, s, cys)
    return cx + ca * qx - sa * qy, cy + sa * qx + ca * qy


def _signed_area(x, y):
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def nearest_chain(x, y, px, py, Lx, Ly, chunk=256):
    """Identities of the particles nearest the points (x, y) of a curve, in curve order,
    each once, and the curve point that picked each."""
    ids = np.empty(x.size, dtype=np.int64)
    for s in range(0, x.size, chunk):
        dx = px[None, :] - x[s : s + chunk, None]
        dy = py[None, :] - y[s : s + chunk, None]
        dx -= Lx * np.round(dx / Lx)
        dy -= Ly * np.round(dy / Ly)
        ids[s : s + chunk] = np.argmin(dx * dx + dy * dy, axis=1)
    _, first = np.unique(ids, return_index=True)
    keep = np.sort(first)
    return ids[keep], x[keep], y[keep]


def build(scenario, state, spacing, velocity):
    """The scene's loops as a :class:`core.LoopSet` (``None`` when it has none).

    The rules that tie loops to the rest of the scenario (a splitting scheme; tracers only
    under (3.6)) are the plan's; here a curve can still prove too small for its particles.
    """
    sc = scenario
    if not sc.loops:
        return None
    Lx, Ly = sc.domain.Lx, sc.domain.Ly
    tracer_loops, chains, near, specs = [], [], [], []
    pos = state.positions()
    for i, lp in enumerate(sc.loops):
        where = f"loops[{i}]" + (f" ({lp.name})" if lp.name else "")
        if lp.kind == core.TRACER:
            x, y = curve(lp, Lx, Ly, lp.n_points)
            if _signed_area(x, y) < 0:
                x, y = x[::-1].copy(), y[::-1].copy()
            u, v = velocity(np.mod(x, Lx), np.mod(y, Ly))
            refine = lp.refine_length * spacing if lp.refine else None
            tracer_loops.append(
                core.TracerLoop(x, y, u, v, refine_length=refine, max_points=lp.max_points)
            )
            specs.append((lp.kind, len(tracer_loops) - 1))
        else:
            perimeter_points = max(64, int(8 * _perimeter(lp, Lx, Ly) / spacing))
            x, y = curve(lp, Lx, Ly, perimeter_points)
            if _signed_area(x, y) < 0:
                x, y = x[::-1].copy(), y[::-1].copy()
            ids, nx, ny = nearest_chain(x, y, pos[:, 0], pos[:, 1], Lx, Ly)
            if ids.size < 3:
                raise InputError(
                    f"{where}: the curve is too small; fewer than three particles lie along it"
                )
            chains.append(ids)
            near.append((nx, ny))
            specs.append((lp.kind, len(chains) - 1))
    tracers = core.Tracers(tracer_loops, sc.physics.c0, sc.physics.f0) if tracer_loops else None
    chain_set = core.ParticleChains(chains, state, Lx, Ly, near) if chains else None
    return core.LoopSet(tracers, chain_set, specs)


def _perimeter(lp, Lx, Ly):
    x, y = curve(lp, Lx, Ly, 1024)
    return float(np.sum(np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)))

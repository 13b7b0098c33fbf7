"""Kelvin circulation loops (the paper's §4; docs/model.md §4).

Two kinds of closed chain, both on unwrapped (never folded) coordinates:

* tracer loops: massless points ``Xbar_l`` with velocities ``Ubar_l = u0(Xbar_l)`` that move
  under the same split flows as the particles: the exact rotating drift A, and the kick B
  ``dUbar/dt = -c0 grad h(Xbar)`` with the SPH depth (3.2) of the particles at that stage.
  This is the paper's field ``U(x, t)`` and it needs (3.6), whose particle acceleration is the
  same field. Segments that grow past a threshold are split, the new point placed by the cubic
  through the four neighbouring points (position and velocity);
* particle chains: the SPH particles nearest a curve at t = 0, in order along it.

Circulation, with ``Xperp = (-y, x)``:

* left sum (the paper's):   ``sum_l (U_l + f0/2 X_l,perp) . (X_l+1 - X_l)``;
* trapezoidal:              ``sum_l ((U_l + U_l+1)/2 + f0/2 ((X_l + X_l+1)/2)_perp) . dX_l``.

The trapezoidal form is conserved exactly by the drift A (with or without rotation) and,
under a kick, up to the trapezoidal error of ``oint grad h . dX``, second order in the point
spacing. ``f0/2 oint Xperp . dX = f0 * area``: the relative circulation ``sum Ubar . dXbar``
changes by ``-f0`` times the change of the enclosed area.
"""

import math

import numba as nb
import numpy as np

from .flows import rotation_coefficients


def circulation(x, y, u, v, f0):
    """``(left, trapezoid, relative, area)`` of the closed chain of points ``x, y, u, v``.

    ``relative`` is the trapezoidal ``sum Ubar . dXbar`` without the rotation term and
    ``area`` the signed enclosed area (positive counter-clockwise). Summed in float64
    whatever the points' precision.

    Parameters
    ----------
    x, y, u, v : array_like
        The points (unwrapped) and their velocities, in order along the chain.
    f0 : float
        Coriolis parameter.

    Returns
    -------
    left, trapezoid, relative, area : float
        The two circulation forms, the relative circulation and the signed area.
    """
    x, y, u, v = (np.asarray(a, dtype=np.float64) for a in (x, y, u, v))
    dx = np.roll(x, -1) - x
    dy = np.roll(y, -1) - y
    um = 0.5 * (u + np.roll(u, -1))
    vm = 0.5 * (v + np.roll(v, -1))
    xm = 0.5 * (x + np.roll(x, -1))
    ym = 0.5 * (y + np.roll(y, -1))
    area = 0.5 * float(np.sum(xm * dy - ym * dx))
    relative = float(np.sum(um * dx + vm * dy))
    left = float(np.sum((u - 0.5 * f0 * y) * dx + (v + 0.5 * f0 * x) * dy))
    trapezoid = relative + f0 * area
    return left, trapezoid, relative, area


@nb.njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):
    v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


@nb.njit(cache=True)
def crossings(x, y, limit=1):
    """How many pairs of non-adjacent segments of the closed polygon ``x, y`` cross
    (properly: touching and collinear overlaps are not counted), up to ``limit``.

    A loop that crosses itself has folded: the fluid it encloses is no longer one region.
    Segments are binned into a uniform grid of cells about two mean segment lengths wide
    (at most 4 n cells), and each pair is tested in the one cell that holds the lower-left
    corner of the overlap of their bounding boxes: O(n) for a loop of evenly spaced points.

    Parameters
    ----------
    x, y : ndarray
        The polygon's vertices, float64.
    limit : int
        Stop counting at this many crossings.

    Returns
    -------
    int
        The crossings found, at most ``limit``.
    """
    n = x.size
    if n < 4:
        return 0
    x0, x1, y0, y1 = x.min(), x.max(), y.min(), y.max()
    length = 0.0
    for i in range(n):
        j = (i + 1) % n
        length += math.hypot(x[j] - x[i], y[j] - y[i])
    w, h = max(x1 - x0, 1e-300), max(y1 - y0, 1e-300)
    cell = max(2.0 * length / n, math.sqrt(w * h / (4.0 * n)), 1e-300)
    nx = min(int(w / cell) + 1, 4 * n)
    ny = min(int(h / cell) + 1, 4 * n)
    cx, cy = w / nx * (1.0 + 1e-12), h / ny * (1.0 + 1e-12)
    bx0 = np.empty(n, np.int64)
    bx1 = np.empty(n, np.int64)
    by0 = np.empty(n, np.int64)
    by1 = np.empty(n, np.int64)
    count = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        j = (i + 1) % n
        bx0[i] = int((min(x[i], x[j]) - x0) / cx)
        bx1[i] = int((max(x[i], x[j]) - x0) / cx)
        by0[i] = int((min(y[i], y[j]) - y0) / cy)
        by1[i] = int((max(y[i], y[j]) - y0) / cy)
        for a in range(bx0[i], bx1[i] + 1):
            for b in range(by0[i], by1[i] + 1):
                count[b * nx + a + 1] += 1
    for c in range(nx * ny):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    members = np.empty(count[-1], np.int64)
    for i in range(n):
        for a in range(bx0[i], bx1[i] + 1):
            for b in range(by0[i], by1[i] + 1):
                members[fill[b * nx + a]] = i
                fill[b * nx + a] += 1
    found = 0
    for c in range(nx * ny):
        ca, cb = c % nx, c // nx
        for p in range(count[c], count[c + 1]):
            i = members[p]
            i1 = (i + 1) % n
            for q in range(p + 1, count[c + 1]):
                j = members[q]
                if j == i1 or i == (j + 1) % n or j == i:
                    continue
                if max(bx0[i], bx0[j]) != ca or max(by0[i], by0[j]) != cb:
                    continue  # the pair is tested in another cell
                j1 = (j + 1) % n
                d1 = _orient(x[i], y[i], x[i1], y[i1], x[j], y[j])
                d2 = _orient(x[i], y[i], x[i1], y[i1], x[j1], y[j1])
                d3 = _orient(x[j], y[j], x[j1], y[j1], x[i], y[i])
                d4 = _orient(x[j], y[j], x[j1], y[j1], x[i1], y[i1])
                if d1 * d2 < 0 and d3 * d4 < 0:
                    found += 1
                    if found >= limit:
                        return found
    return found


class TracerLoop:
    """One closed loop of massless tracers (unwrapped coordinates).

    Parameters
    ----------
    x, y, u, v : array_like
        The points and their velocities, in order along the loop.
    refine_length : float, optional
        Split segments longer than this (default: never).
    max_points : int
        The most points refinement may make.
    """

    def __init__(self, x, y, u, v, *, refine_length=None, max_points=100_000):
        self.x, self.y = np.array(x, float), np.array(y, float)
        self.u, self.v = np.array(u, float), np.array(v, float)
        self.refine_length = refine_length
        self.max_points = int(max_points)
        self.ax = np.zeros(self.x.size)
        self.ay = np.zeros(self.x.size)
        self.capped = False

    @property
    def n(self):
        """The number of points."""
        return self.x.size

    def refine(self):
        """Split every segment longer than ``refine_length`` (up to ``max_points``, beyond
        which the loop is marked ``capped``).

        Returns
        -------
        int
            The points added.
        """
        if self.refine_length is None:
            return 0
        added = 0
        while True:
            seg = np.hypot(np.roll(self.x, -1) - self.x, np.roll(self.y, -1) - self.y)
            long = np.flatnonzero(seg > self.refine_length)
            if long.size == 0:
                return added
            room = self.max_points - self.n
            if room <= 0:
                self.capped = True
                return added
            long = long[:room]
            new = []
            for a in (self.x, self.y, self.u, self.v):
                # the cubic through l-1, l, l+1, l+2 at the middle of l, l+1
                new.append(
                    (
                        -np.roll(a, 1)[long]
                        + 9 * a[long]
                        + 9 * np.roll(a, -1)[long]
                        - np.roll(a, -2)[long]
                    )
                    / 16.0
                )
            at = long + 1
            self.x = np.insert(self.x, at, new[0])
            self.y = np.insert(self.y, at, new[1])
            self.u = np.insert(self.u, at, new[2])
            self.v = np.insert(self.v, at, new[3])
            self.ax = np.zeros(self.n)
            self.ay = np.zeros(self.n)
            added += long.size

    def circulation(self, f0):
        """The loop's :func:`circulation`.

        Parameters
        ----------
        f0 : float
            Coriolis parameter.

        Returns
        -------
        left, trapezoid, relative, area : float
            As :func:`circulation` returns them.
        """
        return circulation(self.x, self.y, self.u, self.v, f0)

    _ARRAYS = ("x", "y", "u", "v", "ax", "ay")

    def checkpoint(self, prefix):
        """The loop's points, velocities, forces and settings, for :meth:`restore`.

        Parameters
        ----------
        prefix : str
            Prefix of every key.

        Returns
        -------
        dict of str to ndarray
            Copies of the arrays, and ``capped``, ``refine_length`` and ``max_points``.
        """
        out = {prefix + a: getattr(self, a).copy() for a in self._ARRAYS}
        out[prefix + "capped"] = np.bool_(self.capped)
        out[prefix + "refine_length"] = np.float64(
            np.nan if self.refine_length is None else self.refine_length
        )
        out[prefix + "max_points"] = np.int64(self.max_points)
        return out

    @classmethod
    def restore(cls, data, prefix):
        """The loop saved by :meth:`checkpoint`.

        Parameters
        ----------
        data : mapping
            The checkpoint's arrays.
        prefix : str
            The prefix they were saved under.

        Returns
        -------
        TracerLoop
            The loop, bit for bit.
        """
        rl = float(data[prefix + "refine_length"])
        lp = cls(
            data[prefix + "x"],
            data[prefix + "y"],
            data[prefix + "u"],
            data[prefix + "v"],
            refine_length=None if np.isnan(rl) else rl,
            max_points=int(data[prefix + "max_points"]),
        )
        lp.ax, lp.ay = np.array(data[prefix + "ax"]), np.array(data[prefix + "ay"])
        lp.capped = bool(data[prefix + "capped"])
        return lp


class Tracers:
    """The tracer loops of a run, advanced by the :class:`~.integrators.Stepper`.

    Parameters
    ----------
    loops : iterable of TracerLoop
        The loops.
    c0 : float
        Gravity-like constant (the kick is ``-c0 grad h``).
    f0 : float
        Coriolis parameter (the rotating drift).
    """

    def __init__(self, loops, c0, f0):
        self.loops = list(loops)
        self.c0 = float(c0)
        self.f0 = float(f0)
        self.forces_valid = False

    def drift(self, t):
        """The exact (rotating) drift A of every loop.

        Parameters
        ----------
        t : float
            The drift's duration.
        """
        for lp in self.loops:
            if self.f0 != 0.0:
                c, s, a, b = rotation_coefficients(self.f0, t)
                u, v = lp.u.copy(), lp.v.copy()
                lp.x += a * u + b * v
                lp.y += a * v - b * u
                lp.u = c * u + s * v
                lp.v = c * v - s * u
            else:
                lp.x += t * lp.u
                lp.y += t * lp.v
        self.forces_valid = False

    def forces(self, sums):
        """Tracer accelerations ``-c0 grad h(Xbar)``, kept until the tracers move.

        Parameters
        ----------
        sums : ParticleSums
            The particles' sums (:class:`~.sums.ParticleSums`).
        """
        if self.forces_valid:
            return
        for lp in self.loops:
            sums.grad_depth_at(lp.x, lp.y, out=(lp.ax, lp.ay))
            lp.ax *= -self.c0
            lp.ay *= -self.c0
        self.forces_valid = True

    def kick(self, t):
        """The kick B of every loop, by its cached forces.

        Parameters
        ----------
        t : float
            The kick's duration.
        """
        for lp in self.loops:
            lp.u += t * lp.ax
            lp.v += t * lp.ay

    def refine(self):
        """Refine every loop (:meth:`TracerLoop.refine`).

        Returns
        -------
        int
            The points added over all loops.
        """
        added = sum(lp.refine() for lp in self.loops)
        if added:
            self.forces_valid = False
        return added

    def checkpoint(self, prefix="tracers_"):
        """Every loop's points, velocities and cached forces, for :meth:`restore`.

        Parameters
        ----------
        prefix : str
            Prefix of every key.

        Returns
        -------
        dict of str to ndarray
            The loops' arrays, their count, ``c0``, ``f0`` and whether the forces are valid.
        """
        out = {
            prefix + "count": np.int64(len(self.loops)),
            prefix + "c0_f0": np.array([self.c0, self.f0]),
            prefix + "forces_valid": np.bool_(self.forces_valid),
        }
        for j, lp in enumerate(self.loops):
            out.update(lp.checkpoint(f"{prefix}{j}_"))
        return out

    @classmethod
    def restore(cls, data, prefix="tracers_"):
        """The loops saved by :meth:`checkpoint`.

        Parameters
        ----------
        data : mapping
            The checkpoint's arrays.
        prefix : str
            The prefix they were saved under.

        Returns
        -------
        Tracers
            The loops, bit for bit.
        """
        c0, f0 = data[prefix + "c0_f0"]
        loops = [
            TracerLoop.restore(data, f"{prefix}{j}_") for j in range(int(data[prefix + "count"]))
        ]
        out = cls(loops, float(c0), float(f0))
        out.forces_valid = bool(data[prefix + "forces_valid"])
        return out


class ParticleChains:
    """Closed chains of SPH particles (by identity), followed on unwrapped coordinates.

    The stepper calls :meth:`track` after every step (a particle moves far less than half a
    box side in one step, so the minimum image of its displacement is the displacement) and
    :meth:`reindex` after it permutes the particle storage.

    Parameters
    ----------
    chains : sequence of array_like
        Per chain, the identities of its members in order along it.
    state : State
        The particles.
    Lx, Ly : float
        Sides of the box.
    near : sequence of (ndarray, ndarray), optional
        Per chain, (x, y) arrays of points near its members (the curve the chain was picked
        from), used to choose each member's starting periodic image.
    """

    def __init__(self, chains, state, Lx, Ly, near=None):
        self.chains = [np.asarray(c, dtype=np.int64) for c in chains]
        self.Lx, self.Ly = float(Lx), float(Ly)
        self.members = (
            np.unique(np.concatenate(self.chains)) if self.chains else np.zeros(0, np.int64)
        )
        self._index = [np.searchsorted(self.members, c) for c in self.chains]
        self.reindex(state)
        # float64 whatever the state's precision: the unwrapped positions accumulate
        self.last_x = state.x[self.slots].astype(np.float64)
        self.last_y = state.y[self.slots].astype(np.float64)
        self.ux, self.uy = self.last_x.copy(), self.last_y.copy()
        for j, (rx, ry) in enumerate(near or []):
            idx = self._index[j]
            self.ux[idx] += self.Lx * np.round((rx - self.ux[idx]) / self.Lx)
            self.uy[idx] += self.Ly * np.round((ry - self.uy[idx]) / self.Ly)

    def checkpoint(self, prefix="chains_"):
        """Members by identity and their unwrapped positions, for :meth:`restore`.

        Parameters
        ----------
        prefix : str
            Prefix of every key.

        Returns
        -------
        dict of str to ndarray
            The chains' members, the box and the unwrapped positions (copies).
        """
        out = {
            prefix + "count": np.int64(len(self.chains)),
            prefix + "box": np.array([self.Lx, self.Ly]),
        }
        for j, c in enumerate(self.chains):
            out[f"{prefix}{j}_ids"] = c.copy()
        for name in ("last_x", "last_y", "ux", "uy"):
            out[prefix + name] = getattr(self, name).copy()
        return out

    @classmethod
    def restore(cls, data, state, prefix="chains_"):
        """The chains saved by :meth:`checkpoint`, on the restored ``state``.

        Parameters
        ----------
        data : mapping
            The checkpoint's arrays.
        state : State
            The restored particles.
        prefix : str
            The prefix they were saved under.

        Returns
        -------
        ParticleChains
            The chains, bit for bit.
        """
        out = cls.__new__(cls)
        out.chains = [
            np.array(data[f"{prefix}{j}_ids"]) for j in range(int(data[prefix + "count"]))
        ]
        out.Lx, out.Ly = (float(v) for v in data[prefix + "box"])
        out.members = np.unique(np.concatenate(out.chains))
        out._index = [np.searchsorted(out.members, c) for c in out.chains]
        out.reindex(state)
        for name in ("last_x", "last_y", "ux", "uy"):
            setattr(out, name, np.array(data[prefix + name]))
        return out

    def reindex(self, state):
        """Storage slots of the members (after a permutation of the storage).

        Parameters
        ----------
        state : State
            The particles, in their new storage order.
        """
        slot = np.empty(state.n, dtype=np.int64)
        slot[state.ident] = np.arange(state.n)
        self.slots = slot[self.members]

    def track(self, state):
        """Follow the members' unwrapped positions over one step (the minimum image of
        each displacement).

        Parameters
        ----------
        state : State
            The particles after the step.
        """
        x, y = state.x[self.slots].astype(np.float64), state.y[self.slots].astype(np.float64)
        dx = x - self.last_x
        dy = y - self.last_y
        dx -= self.Lx * np.round(dx / self.Lx)
        dy -= self.Ly * np.round(dy / self.Ly)
        self.ux += dx
        self.uy += dy
        self.last_x, self.last_y = x, y

    def chain(self, j, state):
        """One chain's points.

        Parameters
        ----------
        j : int
            The chain's index.
        state : State
            The particles.

        Returns
        -------
        x, y, u, v : ndarray
            Unwrapped positions and current velocities, in order along the chain.
        """
        idx = self._index[j]
        s = self.slots[idx]
        return self.ux[idx], self.uy[idx], state.u[s], state.v[s]

    def circulation(self, j, state, f0):
        """Chain ``j``'s :func:`circulation`.

        Parameters
        ----------
        j : int
            The chain's index.
        state : State
            The particles.
        f0 : float
            Coriolis parameter.

        Returns
        -------
        left, trapezoid, relative, area : float
            As :func:`circulation` returns them.
        """
        return circulation(*self.chain(j, state), f0)


#: a loop of massless tracers (:class:`TracerLoop`), moved by the field ``U`` of (3.6)
TRACER = "tracer"
#: a chain of SPH particles (:class:`ParticleChains`)
PARTICLES = "particles"
#: the kinds of loop, in the order of their flag values in the files
LOOP_KINDS = (TRACER, PARTICLES)


class LoopSet:
    """The loops of a run in scenario order: each a tracer loop or a particle chain.

    Parameters
    ----------
    tracers : Tracers or None
        The tracer loops.
    chains : ParticleChains or None
        The particle chains.
    specs : iterable of (str, int)
        Per loop ``(kind, index within its kind)``, kind one of :data:`LOOP_KINDS`.
    """

    def __init__(self, tracers, chains, specs):
        self.tracers = tracers
        self.chains = chains
        self.specs = [(str(k), int(j)) for k, j in specs]

    def __len__(self):
        return len(self.specs)

    def points(self, state):
        """Every loop's points.

        Parameters
        ----------
        state : State
            The particles (for the chains).

        Returns
        -------
        list of (ndarray, ndarray, ndarray, ndarray)
            Per loop ``(x, y, u, v)`` on unwrapped coordinates.
        """
        out = []
        for kind, j in self.specs:
            if kind == TRACER:
                lp = self.tracers.loops[j]
                out.append((lp.x, lp.y, lp.u, lp.v))
            else:
                out.append(self.chains.chain(j, state))
        return out

    def capped(self):
        """Per loop: whether refinement has met the loop's point limit.

        Returns
        -------
        ndarray of bool
            True for a capped tracer loop; False for a chain.
        """
        return np.array(
            [kind == TRACER and self.tracers.loops[j].capped for kind, j in self.specs], dtype=bool
        )

    def folded(self, state):
        """Per loop: whether the loop crosses itself (:func:`crossings`).

        Parameters
        ----------
        state : State
            The particles (for the chains).

        Returns
        -------
        ndarray of bool
            One flag per loop.
        """
        return np.array([crossings(x, y) > 0 for x, y, _, _ in self.points(state)], dtype=bool)

    def capacity(self):
        """The most points any loop can hold.

        Returns
        -------
        int
            The largest of the tracer loops' limits and the chains' sizes.
        """
        return max(
            self.tracers.loops[j].max_points if kind == TRACER else self.chains.chains[j].size
            for kind, j in self.specs
        )

    def circulations(self, state, f0):
        """Per-loop arrays: both circulation forms, relative circulation, area, points.

        Parameters
        ----------
        state : State
            The particles (for the chains).
        f0 : float
            Coriolis parameter.

        Returns
        -------
        dict of str to ndarray
            ``circulation_left``, ``circulation_trapezoid``, ``relative_circulation``,
            ``loop_area`` and ``loop_npoints``, one value per loop.
        """
        pts = self.points(state)
        circ = [circulation(x, y, u, v, f0) for x, y, u, v in pts]
        return {
            "circulation_left": np.array([c[0] for c in circ]),
            "circulation_trapezoid": np.array([c[1] for c in circ]),
            "relative_circulation": np.array([c[2] for c in circ]),
            "loop_area": np.array([c[3] for c in circ]),
            "loop_npoints": np.array([p[0].size for p in pts], dtype="i4"),
        }

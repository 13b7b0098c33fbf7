"""Time stepping: compositions of the exact flows A (drift with rotation) and B (kick).

Every splitting scheme is one row of :data:`SCHEMES`: the flow it starts with and the
coefficients of its alternating stages, so ``("B", (1/2, 1, 1/2))`` is
``B(dt/2) A(dt) B(dt/2)``. A kick that follows a kick without a drift in between reuses the
cached force (first-same-as-last), so Störmer–Verlet costs one force evaluation per step.
Classical RK4 on the full system is there as the non-structure-preserving reference.

Coefficients (docs/model.md §8): Yoshida's triple jump ``w1 = 1/(2 - 2^(1/3))``,
``w0 = 1 - 2 w1``; Blanes & Moan (2002) order 4: the six-stage general scheme S6 (A first)
and the six-stage Nyström scheme SRKN6b (B first). Every order is checked by a
convergence test (tests/integration/test_convergence.py).

The time step is fixed for a run (adaptive steps destroy the long-time properties).
"""

import numpy as np

from .evaluate import make_sums
from .flows import drift, drift_rotating, kick, rotation_coefficients, wrap_array
from .lattice import equal_masses
from .loops import ParticleChains, Tracers
from .model import State
from .neighbours import reorder
from .sums import ParticleSums


class Scheme:
    """One composition: ``first`` flow and the coefficients of the alternating stages.

    Parameters
    ----------
    name : str
        Its key in :data:`SCHEMES`.
    order : int
        Its order of accuracy.
    first : {"A", "B", "RK"}
        The flow it starts with (drift A or kick B), or ``"RK"`` for Runge–Kutta.
    coeffs : sequence of float
        The stages' coefficients, alternating between the flows (empty for ``"RK"``).
    description : str
        A line for the scheme's listing.
    """

    def __init__(self, name, order, first, coeffs, description):
        self.name = name
        self.order = order
        self.first = first
        self.coeffs = tuple(float(c) for c in coeffs)
        self.description = description

    @property
    def splitting(self):
        """Whether it is a composition of the flows A and B."""
        return self.first in ("A", "B")

    def stages(self):
        """The stages of a splitting scheme.

        Returns
        -------
        list of (str, float)
            ``[(flow, coefficient), ...]`` with ``flow`` in ``{"A", "B"}``.

        Raises
        ------
        ValueError
            For a scheme that is not a splitting.
        """
        if not self.splitting:
            raise ValueError(f"{self.name} is not a splitting scheme")
        other = {"A": "B", "B": "A"}
        flow, out = self.first, []
        for c in self.coeffs:
            out.append((flow, c))
            flow = other[flow]
        return out

    @property
    def symmetric(self):
        """Whether it is a palindrome of stages (time-reversible)."""
        return self.splitting and self.coeffs == self.coeffs[::-1]

    @property
    def force_evaluations(self):
        """Force evaluations per step, counting the first-same-as-last reuse."""
        if not self.splitting:
            return 4
        kicks = sum(1 for f, _ in self.stages() if f == "B")
        return kicks - 1 if self.first == "B" and self.stages()[-1][0] == "B" else kicks


_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))  # 1.3512071919596578
_W0 = 1.0 - 2.0 * _W1  # -1.7024143839193153

_BM_A = (0.0792036964311957, 0.353172906049774, -0.0420650803577195)
_BM_B = (0.209515106613362, -0.143851773179818)
_BM_A4 = 1.0 - 2.0 * sum(_BM_A)
_BM_B3 = 0.5 - sum(_BM_B)

_BMN_B = (0.0829844064174052, 0.396309801498368, -0.0390563049223486)
_BMN_A = (0.245298957184271, 0.604872665711080)
_BMN_A3 = 0.5 - sum(_BMN_A)
_BMN_B4 = 1.0 - 2.0 * sum(_BMN_B)


def _palindrome(half):
    return tuple(half) + tuple(reversed(half[:-1]))


SCHEMES = {
    s.name: s
    for s in (
        Scheme(
            "verlet",
            2,
            "B",
            (0.5, 1.0, 0.5),
            "Störmer–Verlet kick-drift-kick B(dt/2) A(dt) B(dt/2)",
        ),
        Scheme(
            "verlet_aba",
            2,
            "A",
            (0.5, 1.0, 0.5),
            "Störmer–Verlet drift-kick-drift A(dt/2) B(dt) A(dt/2)",
        ),
        Scheme(
            "yoshida4",
            4,
            "B",
            (_W1 / 2, _W1, (_W1 + _W0) / 2, _W0, (_W0 + _W1) / 2, _W1, _W1 / 2),
            "Yoshida's triple jump of Verlet (order 4, 3 forces per step)",
        ),
        Scheme(
            "blanes_moan4",
            4,
            "A",
            _palindrome((_BM_A[0], _BM_B[0], _BM_A[1], _BM_B[1], _BM_A[2], _BM_B3, _BM_A4)),
            "Blanes & Moan S6, general order 4 (6 forces per step)",
        ),
        Scheme(
            "blanes_moan4_nystrom",
            4,
            "B",
            _palindrome((_BMN_B[0], _BMN_A[0], _BMN_B[1], _BMN_A[1], _BMN_B[2], _BMN_A3, _BMN_B4)),
            "Blanes & Moan SRKN6b, Nyström order 4 (6 forces per step)",
        ),
        Scheme("rk4", 4, "RK", (), "classical Runge–Kutta 4 (not symplectic, not reversible)"),
    )
}


def get_scheme(name):
    """The scheme of a name.

    Parameters
    ----------
    name : str
        A key of :data:`SCHEMES`.

    Returns
    -------
    Scheme
        The scheme.

    Raises
    ------
    ValueError
        For an unknown name, listing the known ones.
    """
    try:
        return SCHEMES[name]
    except KeyError:
        raise ValueError(f"unknown scheme {name!r}; choose one of {sorted(SCHEMES)}") from None


class Stepper:
    """Advances a :class:`~.model.State` under a :class:`~.model.Model` with a fixed ``dt``.

    Parameters
    ----------
    model, state
        What to integrate; ``state`` is advanced in place.
    dt : float
        The fixed time step.
    scheme : str
        A key of :data:`SCHEMES`.
    reorder_every : int
        Permute the particle storage into cell order every this many steps (0: never).
    tracers : Tracers, optional
        Tracer loops, advanced with the particles (a splitting scheme only).
    chains : ParticleChains, optional
        Chains of particles, followed on unwrapped coordinates (a splitting scheme only).
    """

    def __init__(
        self, model, state, dt, scheme="verlet", reorder_every=16, tracers=None, chains=None
    ):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"time step dt must be positive and finite, got {dt!r}")
        self.model = model
        self.state = state
        self.dt = float(dt)
        self.scheme = get_scheme(scheme)
        self.reorder_every = int(reorder_every)
        # loops (:mod:`.loops`), advanced with the particles; None when the scene has none
        self.tracers = tracers
        self.chains = chains
        if (tracers is not None or chains is not None) and not self.scheme.splitting:
            raise ValueError(f"loops need a splitting scheme, not {scheme!r}")
        n = state.n
        #: SPH sums over the current particles (cell list rebuilt after every drift)
        self.sums: ParticleSums = make_sums(model=model, state=state)
        self.ax = np.zeros(n, state.precision)
        self.ay = np.zeros(n, state.precision)
        self._forces_valid = False
        self._depth = None  # depth at the current positions, when a force call left one
        self._ndens = None  # and the number density, computed with it
        self._want_depth = False
        self.force_evaluations = 0
        if self.scheme.splitting:
            self._stages = [
                (
                    flow,
                    c * self.dt,
                    rotation_coefficients(model.f0, c * self.dt) if flow == "A" else None,
                )
                for flow, c in self.scheme.stages()
            ]

    # -- building blocks -----------------------------------------------------------------

    def _invalidate_cells(self):
        self.sums.invalidate()

    def accelerations(self, out=None, depth=None, ndens=None):
        """Force of the momentum form at the current positions, in storage order.

        Parameters
        ----------
        out : (ndarray, ndarray), optional
            ``(ax, ay)`` to write into (default the stepper's own force arrays).
        depth : ndarray, optional
            Also the depth (3.2), written here, in the same pass.
        ndens : ndarray, optional
            With ``depth``: the number density too.

        Returns
        -------
        ax, ay : ndarray
            The acceleration's components.
        """
        ax, ay = self.sums.acceleration(
            out=(self.ax, self.ay) if out is None else out, depth=depth, ndens=ndens
        )
        self.force_evaluations += 1
        return ax, ay

    def _with_depth(self):
        """A force evaluation that leaves the depth and the number density too; with equal
        masses the number density is the depth over the mass, and is not summed."""
        self._depth = np.empty(self.state.n, self.state.precision)
        mass = self.state.mass
        if equal_masses(mass):
            self.accelerations(depth=self._depth)
            self._ndens = self._depth / mass[0]
        else:
            self._ndens = np.empty(self.state.n, self.state.precision)
            self.accelerations(depth=self._depth, ndens=self._ndens)

    def _forces(self):
        if not self._forces_valid:
            if self._want_depth:
                self._with_depth()
            else:
                self.accelerations()
            self._forces_valid = True

    def depth(self):
        """SPH depth (3.2) at the particles, in storage order (computed on demand, or taken
        from the last force evaluation when :meth:`step` was asked for it).

        Returns
        -------
        ndarray
            The depth (a new array).
        """
        if self._depth is not None:
            return self._depth.copy()
        return self.sums.depth_at_particles()

    def prime(self):
        """Compute the force the first kick of the next step will use, with the depth in the
        same pass, so that a diagnostic before stepping gets the depth for free. Does
        nothing for schemes that start with a drift. The trajectory is the same either way:
        the force is the one the kick would compute."""
        if self.scheme.first == "B" and not self._forces_valid:
            self._with_depth()
            self._forces_valid = True

    def fields_at(self, x, y, *, shepard=False):
        """Depth, u, v, vorticity and hq of the current state at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        shepard : bool
            Also the Shepard-normalised depth (:meth:`~.sums.ParticleSums.fields_at`); the
            number density comes with the depth of the last kick when :meth:`step` was
            asked for it.

        Returns
        -------
        dict of str to ndarray
            Flat float64 arrays, as :meth:`~.sums.ParticleSums.fields_at` returns them.
        """
        ndens = self._ndens if self._depth is not None else None
        return self.sums.fields_at(x, y, shepard=shepard, ndens=ndens)

    def grad_depth_at(self, x, y):
        """``grad h`` of the current state at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.

        Returns
        -------
        hx, hy : ndarray
            The gradient's components at the points.
        """
        return self.sums.grad_depth_at(x, y)

    def _drift(self, t, rot):
        s, m = self.state, self.model
        ids = self.sums.cell_ids()  # the next cell list's cells, in the drift's pass
        if m.rotating:
            drift_rotating(s.x, s.y, s.u, s.v, *rot, m.Lx, m.Ly, *ids)
        else:
            drift(s.x, s.y, s.u, s.v, t, m.Lx, m.Ly, *ids)
        self.sums.invalidate(ids_ready=True)
        self._forces_valid = False
        self._depth = None
        self._ndens = None

    def _reorder(self):
        order = self.sums.cell_order.copy()
        self.state.permute(order)
        if self._forces_valid:
            reorder(order, (self.ax, self.ay))
        self._invalidate_cells()
        self._depth = None
        if self.chains is not None:
            self.chains.reindex(self.state)

    def replace_particles(self, x, y, u, v, mass, pv):
        """Put new particles in place of the current ones (a remesh): the same count, in
        storage order, identities ``0 .. n-1``; the sums start afresh, as a restored
        stepper's do. Chains of particles cannot follow, and are refused.

        Parameters
        ----------
        x, y, u, v, mass, pv : array_like
            The new particles, as many as the old, in storage order.

        Raises
        ------
        ValueError
            For a stepper with particle chains.
        """
        if self.chains is not None:
            raise ValueError("a stepper with particle chains cannot replace its particles")
        s = self.state
        for name, a in zip(("x", "y", "u", "v", "mass", "pv"), (x, y, u, v, mass, pv)):
            getattr(s, name)[:] = a
        s.ident[:] = np.arange(s.n)
        self.sums = make_sums(model=self.model, state=s)
        self._forces_valid = False
        self._depth = None
        self._ndens = None
        if self.tracers is not None:
            self.tracers.forces_valid = False

    # -- checkpoints ---------------------------------------------------------------------

    def checkpoint(self):
        """Everything the next step depends on, as a flat dict of arrays: the state in
        storage order and the loops. A stepper rebuilt by :meth:`restore` continues bit for
        bit as this one would: the force cached for the next kick is not saved but
        recomputed by :meth:`restore` at once, in the saved storage order (a step that
        begins by reordering the storage permutes the cached force; a force computed after
        the reorder would sum in another order, and the spectral sums would differ in the
        last bits). The arrays are the stepper's own, not copies: save them before the
        next step.

        Returns
        -------
        dict of str to ndarray
            The state's arrays (:meth:`~.model.State.checkpoint`), the step and the force
            count, and the loops'.
        """
        out = self.state.checkpoint()
        out.update(
            {
                "stepper_force_evaluations": np.int64(self.force_evaluations),
                "stepper_dt": np.float64(self.dt),
            }
        )
        if self.tracers is not None:
            out.update(self.tracers.checkpoint())
        if self.chains is not None:
            out.update(self.chains.checkpoint())
        return out

    @classmethod
    def restore(cls, model, data, *, scheme, reorder_every=16):
        """The stepper saved by :meth:`checkpoint`, under ``model`` (which is not saved).

        Parameters
        ----------
        model : Model
            The model it ran under.
        data : mapping
            The checkpoint's arrays.
        scheme : str
            A key of :data:`SCHEMES` (not saved either).
        reorder_every : int
            As for the constructor.

        Returns
        -------
        Stepper
            A stepper that continues bit for bit as the saved one would.
        """
        state = State.restore(data)
        tracers = Tracers.restore(data) if "tracers_count" in data else None
        chains = ParticleChains.restore(data, state) if "chains_count" in data else None
        out = cls(
            model,
            state,
            float(data["stepper_dt"]),
            scheme=scheme,
            reorder_every=reorder_every,
            tracers=tracers,
            chains=chains,
        )
        out.force_evaluations = int(data["stepper_force_evaluations"])
        out.prime()  # the cached force, before the next step may reorder the storage
        return out

    # -- stepping ------------------------------------------------------------------------

    def step(self, n=1, depth_at_end=False):
        """Advance ``n`` steps of length ``dt``.

        Parameters
        ----------
        n : int
            The number of steps.
        depth_at_end : bool
            The caller will want :meth:`depth` after the last step; a scheme that ends
            with a kick then computes it with that kick's force, almost for free. The
            trajectory is the same either way.
        """
        s = self.state
        n = int(n)
        last_stage = len(self._stages) - 1 if self.scheme.splitting else -1
        for i in range(n):
            if self.reorder_every and self.sums.cell_sorted and s.nstep % self.reorder_every == 0:
                self._reorder()
            if self.scheme.splitting:
                for j, (flow, t, rot) in enumerate(self._stages):
                    if flow == "A":
                        self._drift(t, rot)
                        if self.tracers is not None:
                            self.tracers.drift(t)
                    else:
                        self._want_depth = depth_at_end and i == n - 1 and j == last_stage
                        self._forces()
                        self._want_depth = False
                        kick(s.u, s.v, self.ax, self.ay, t)
                        if self.tracers is not None:
                            if not self.tracers.forces_valid:
                                self.tracers.forces(self.sums)
                            self.tracers.kick(t)
            else:
                self._step_rk4()
            s.nstep += 1
            s.t = s.nstep * self.dt
            if self.chains is not None:
                self.chains.track(s)
            if self.tracers is not None:
                self.tracers.refine()

    def _rhs(self, x, y, u, v):
        """Time derivative of the full system at (x, y, u, v): wraps a copy of x, y."""
        s, m = self.state, self.model
        s.x, s.y = wrap_array(x, m.Lx), wrap_array(y, m.Ly)
        self._invalidate_cells()
        self._depth = None
        ax, ay = self.accelerations(out=(np.empty(s.n, s.precision), np.empty(s.n, s.precision)))
        if m.rotating:
            ax = ax + m.f0 * v
            ay = ay - m.f0 * u
        return u, v, ax, ay

    def _step_rk4(self):
        s, dt = self.state, self.dt
        x0, y0, u0, v0 = s.x, s.y, s.u.copy(), s.v.copy()
        k1 = self._rhs(x0, y0, u0, v0)
        y2 = [a + 0.5 * dt * k for a, k in zip((x0, y0, u0, v0), k1)]
        k2 = self._rhs(*y2)
        y3 = [a + 0.5 * dt * k for a, k in zip((x0, y0, u0, v0), k2)]
        k3 = self._rhs(*y3)
        y4 = [a + dt * k for a, k in zip((x0, y0, u0, v0), k3)]
        k4 = self._rhs(*y4)
        new = [
            a + dt / 6.0 * (p + 2 * q + 2 * r + w)
            for a, p, q, r, w in zip((x0, y0, u0, v0), k1, k2, k3, k4)
        ]
        m = self.model
        s.x, s.y = wrap_array(new[0], m.Lx), wrap_array(new[1], m.Ly)
        s.u, s.v = new[2], new[3]
        self._invalidate_cells()
        self._forces_valid = False
        self._depth = None
        self._ndens = None

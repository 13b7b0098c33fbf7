"""The model (what the scene asks for) and the particle state it evolves.

A :class:`Model` fixes the box, kernel, gravity ``c0``, Coriolis ``f0`` and momentum form
(``"3.6"`` or ``"3.7"``). A :class:`State` holds particle arrays in *storage* order, which
the stepper permutes into cell order now and then; ``ident[k]`` is the identity of storage
slot ``k``, so the accessors return every array in identity order and output order never
changes. Its positions, velocities and masses are of one float type, its ``precision``
(float64, or float32 for a faster, less accurate run); the PV labels stay float64.
"""

import numpy as np

from .kernels import Kernel
from .neighbours import check_support, reorder
from .spectral import DEFAULT_TOLERANCE, Modes

#: the momentum equation's two forms: (3.6), which conserves E, and (3.7), which conserves H
MOMENTUM_MASS, MOMENTUM_DEPTH = "3.6", "3.7"
MOMENTUM_FORMS = (MOMENTUM_MASS, MOMENTUM_DEPTH)
PRECISIONS = ("float64", "float32")
#: how the sums over the particles are evaluated: over the neighbours in cells, or by the
#: periodic kernel's Fourier series (:mod:`.spectral`)
EVALUATIONS = ("direct", "spectral")


class Model:
    """Physics and discretisation of a run.

    Parameters
    ----------
    Lx, Ly : float
        Sides of the doubly periodic box.
    kernel : Kernel
        Smoothing kernel (:func:`~sphswe_cli.core.kernels.make_kernel`).
    c0 : float
        Gravity-like constant (> 0).
    f0 : float
        Coriolis parameter; 0 means not rotating.
    momentum : {"3.6", "3.7"}
        The paper's momentum equation.
    evaluation : {"direct", "spectral"}
        Sums over the neighbours (compact or truncated kernels) or by the periodic kernel's
        Fourier series (any kernel; the periodic ones need it).
    tolerance : float
        The spectral sums' accuracy target (:class:`~.spectral.Modes`): the Fourier modes
        kept and the NUFFTs' tolerance follow from it. Default :data:`DEFAULT_TOLERANCE`.
    """

    def __init__(
        self, *, Lx, Ly, kernel, c0, f0=0.0, momentum="3.6", evaluation="direct", tolerance=None
    ):
        if not (Lx > 0 and Ly > 0):
            raise ValueError(f"box sides must be positive, got Lx={Lx!r}, Ly={Ly!r}")
        if not c0 > 0:
            raise ValueError(f"c0 must be positive, got {c0!r}")
        if not np.isfinite(f0):
            raise ValueError(f"f0 must be finite, got {f0!r}")
        if momentum not in MOMENTUM_FORMS:
            raise ValueError(f"momentum must be one of {MOMENTUM_FORMS}, got {momentum!r}")
        if not isinstance(kernel, Kernel):
            raise TypeError("kernel must be a Kernel (see make_kernel)")
        if evaluation not in EVALUATIONS:
            raise ValueError(f"evaluation must be one of {EVALUATIONS}, got {evaluation!r}")
        if kernel.periodic and evaluation != "spectral":
            raise ValueError(
                f"kernel {kernel.name} is a Fourier series: it needs evaluation 'spectral'"
            )
        if evaluation == "direct":
            check_support(kernel.support, Lx, Ly)
        self.Lx = float(Lx)
        self.Ly = float(Ly)
        self.kernel = kernel
        self.c0 = float(c0)
        self.f0 = float(f0)
        self.momentum = momentum
        self.evaluation = evaluation
        self.tolerance = DEFAULT_TOLERANCE if tolerance is None else float(tolerance)
        self._modes = {}

    def spectral_modes(self, particles):
        """The Fourier modes of the spectral sums over ``particles`` particles.

        Parameters
        ----------
        particles : int
            The number of particles.

        Returns
        -------
        Modes
            :class:`~.spectral.Modes` of this kernel, box and tolerance (computed once per
            count).

        Raises
        ------
        ValueError
            For a model with direct sums, or a kernel and tolerance the modes cannot meet.
        """
        if self.evaluation != "spectral":
            raise ValueError("direct sums have no Fourier modes")
        if particles not in self._modes:
            self._modes[particles] = Modes(self.kernel, self.Lx, self.Ly, self.tolerance, particles)
        return self._modes[particles]

    @property
    def rotating(self):
        """Whether ``f0`` is nonzero."""
        return self.f0 != 0.0

    @property
    def area(self):
        """The box's area ``Lx * Ly``."""
        return self.Lx * self.Ly

    def with_f0(self, f0):
        """A copy with another Coriolis parameter (time reversal flips ``f0``).

        Parameters
        ----------
        f0 : float
            The copy's Coriolis parameter.

        Returns
        -------
        Model
            The copy, sharing this model's Fourier modes.
        """
        out = Model(
            Lx=self.Lx,
            Ly=self.Ly,
            kernel=self.kernel,
            c0=self.c0,
            f0=f0,
            momentum=self.momentum,
            evaluation=self.evaluation,
            tolerance=self.tolerance,
        )
        out._modes = self._modes  # the same modes: they depend on neither f0 nor time
        return out


class State:
    """Particle positions, velocities, masses and PV labels.

    Build with :meth:`from_arrays`. Attributes ``x, y, u, v, mass, pv, ident`` are in
    storage order; use :meth:`positions`, :meth:`velocities` and friends for identity order.

    Parameters
    ----------
    x, y, u, v, mass : ndarray
        Positions (in the box), velocities and masses, of one float type, in storage order.
    pv : ndarray
        The PV labels (float64).
    ident : ndarray
        The identity of each storage slot.
    t : float
        The time.
    nstep : int
        The steps taken.
    """

    def __init__(self, x, y, u, v, mass, pv, ident, t=0.0, nstep=0):
        self.x, self.y, self.u, self.v = x, y, u, v
        self.mass, self.pv, self.ident = mass, pv, ident
        self.t = float(t)
        self.nstep = int(nstep)

    @classmethod
    def from_arrays(cls, pos, vel, mass, pv=None, *, box):
        """A state from arrays in identity order.

        Positions are folded into the box; masses must be positive.

        Parameters
        ----------
        pos, vel : array_like
            Positions and velocities, shape (N, 2), finite.
        mass : array_like
            Masses, shape (N,) or a scalar, positive.
        pv : array_like, optional
            PV labels, shape (N,) or a scalar (default 0).
        box : (float, float)
            ``(Lx, Ly)``.

        Returns
        -------
        State
            A float64 state, storage in identity order, at ``t = 0``.
        """
        pos = np.asarray(pos, dtype=np.float64)
        vel = np.asarray(vel, dtype=np.float64)
        n = pos.shape[0]
        if pos.shape != (n, 2) or vel.shape != (n, 2):
            raise ValueError(f"pos and vel must have shape (N, 2), got {pos.shape}, {vel.shape}")
        mass = np.broadcast_to(np.asarray(mass, dtype=np.float64), (n,)).copy()
        if not np.all(mass > 0):
            raise ValueError("particle masses must be positive")
        pv = np.zeros(n) if pv is None else np.broadcast_to(np.asarray(pv, float), (n,)).copy()
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
            raise ValueError("positions and velocities must be finite")
        Lx, Ly = box
        x = np.mod(pos[:, 0], Lx)
        y = np.mod(pos[:, 1], Ly)
        x[x >= Lx] -= Lx
        y[y >= Ly] -= Ly
        return cls(x, y, vel[:, 0].copy(), vel[:, 1].copy(), mass, pv, np.arange(n))

    @property
    def n(self):
        """The number of particles."""
        return self.x.size

    @property
    def precision(self):
        """ "float64" or "float32": the float type of positions, velocities and masses."""
        return self.x.dtype.name

    def astype(self, precision, *, box):
        """A copy whose positions, velocities and masses are of ``precision``; a position
        that rounds up to the upper edge of the box is folded to 0.

        Parameters
        ----------
        precision : {"float64", "float32"}
            The copy's float type.
        box : (float, float)
            ``(Lx, Ly)``.

        Returns
        -------
        State
            The copy.
        """
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
        x, y, u, v, m = (
            np.array(a, dtype=precision) for a in (self.x, self.y, self.u, self.v, self.mass)
        )
        x[x >= box[0]] = 0.0
        y[y >= box[1]] = 0.0
        return State(x, y, u, v, m, self.pv.copy(), self.ident.copy(), self.t, self.nstep)

    def by_identity(self, a):
        """An array of the particles in identity order.

        Parameters
        ----------
        a : ndarray
            One value per particle, in storage order.

        Returns
        -------
        ndarray
            The values in identity order (a new array).
        """
        out = np.empty_like(a)
        out[self.ident] = a
        return out

    def positions(self):
        """Positions in identity order.

        Returns
        -------
        ndarray
            Shape (N, 2).
        """
        return np.column_stack([self.by_identity(self.x), self.by_identity(self.y)])

    def velocities(self):
        """Velocities in identity order.

        Returns
        -------
        ndarray
            Shape (N, 2).
        """
        return np.column_stack([self.by_identity(self.u), self.by_identity(self.v)])

    def masses(self):
        """Masses in identity order.

        Returns
        -------
        ndarray
            Shape (N,).
        """
        return self.by_identity(self.mass)

    def pv_labels(self):
        """PV labels in identity order.

        Returns
        -------
        ndarray
            Shape (N,).
        """
        return self.by_identity(self.pv)

    def copy(self):
        """A deep copy.

        Returns
        -------
        State
            The copy, in the same storage order.
        """
        return State(
            self.x.copy(),
            self.y.copy(),
            self.u.copy(),
            self.v.copy(),
            self.mass.copy(),
            self.pv.copy(),
            self.ident.copy(),
            self.t,
            self.nstep,
        )

    #: the arrays of a checkpoint, in storage order
    ARRAYS = ("x", "y", "u", "v", "mass", "pv", "ident")

    def checkpoint(self, prefix="state_"):
        """The full state, in its own precision, as a flat dict of arrays (storage order,
        with identities), from which :meth:`restore` rebuilds it bit for bit. The arrays are
        the state's own (no copies): write them out before the state moves on.

        Parameters
        ----------
        prefix : str
            Prefix of every key.

        Returns
        -------
        dict of str to ndarray
            :data:`ARRAYS`, ``t`` and ``nstep``, each under ``prefix``.
        """
        out = {prefix + name: getattr(self, name) for name in self.ARRAYS}
        out[prefix + "t"] = np.float64(self.t)
        out[prefix + "nstep"] = np.int64(self.nstep)
        return out

    @classmethod
    def restore(cls, data, prefix="state_"):
        """The state saved by :meth:`checkpoint`.

        Parameters
        ----------
        data : mapping
            The checkpoint's arrays.
        prefix : str
            The prefix they were saved under.

        Returns
        -------
        State
            The state, bit for bit.
        """
        arrays = [np.array(data[prefix + name]) for name in cls.ARRAYS]
        return cls(*arrays, t=float(data[prefix + "t"]), nstep=int(data[prefix + "nstep"]))

    def permute(self, order):
        """Reorder storage in place so that new slot ``k`` holds old slot ``order[k]``.

        Parameters
        ----------
        order : ndarray
            A permutation of the storage slots.
        """
        reorder(order, (self.x, self.y, self.u, self.v, self.mass, self.pv, self.ident))

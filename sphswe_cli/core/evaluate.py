"""SPH sums at points: the core's public, keyword-only API over the numba gathers.

The gathers of :mod:`.forces`, :mod:`.interpolate` and :mod:`.loops` take a dozen
positional arrays of a cell list; nothing outside the core calls them. Callers use either

* :func:`make_sums`, the sums over one particle state: a :class:`Sums` (neighbours in
  cells) or, for a model whose ``evaluation`` is ``"spectral"``, a
  :class:`~.spectral.SpectralSums` (Fourier series by NUFFT), both of the interface
  :class:`~.sums.ParticleSums`;
* a :class:`Sums` over one particle state (the cell list built once, reused by every call
  until :meth:`Sums.invalidate`), which the :class:`~.integrators.Stepper` keeps for its
  state, or
* the one-off functions :func:`depth_at`, :func:`grad_depth_at`, :func:`fields_at` and
  :func:`acceleration`, which build a cell list for a single call.

The sums (``docs/model.md``, section 2):

* depth (3.2)     ``h(x) = sum_j m_j W(|x - X_j|)``;
* gradient        ``grad h(x)``, the field the tracers of a loop are kicked by;
* fields          depth, the interpolated velocity (3.4) ``u(x) = sum_j m_j U_j W_j / h``,
  its exact curl and ``hq(x) = sum_j q_j m_j W_j``;
* acceleration    (3.6) ``-c0 grad h(X_k)`` or (3.7) ``-(c0/2) sum_j (m_k+m_j) grad_k W_kj``.
"""

import numpy as np

from .forces import accelerations, depth_at_particles
from .interpolate import PointBins, fields_at_points, grad_depth_at_points, pair_into
from .lattice import equal_masses
from .neighbours import CellList
from .spectral import SpectralSums
from .sums import ParticleSums


def _points(x, y):
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    y = np.ascontiguousarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same size, got {x.size} and {y.size}")
    return x, y


def make_sums(*, model, state) -> ParticleSums:
    """The sums of ``state`` under ``model``: direct or spectral, as the model says.

    Parameters
    ----------
    model : Model
        Box, kernel, ``c0``, momentum form, and ``evaluation`` (``"direct"`` or
        ``"spectral"``).
    state : State
        The particles.

    Returns
    -------
    ParticleSums
        A :class:`Sums` for direct evaluation, a :class:`~.spectral.SpectralSums` for
        spectral.
    """
    if model.evaluation == "spectral":
        return SpectralSums(model=model, state=state)
    return Sums(model=model, state=state)


class Sums:
    """SPH sums of one particle state over the neighbours in a cell list: the direct engine
    of :class:`~.sums.ParticleSums`.

    The cell list is built once and reused by every sum until :meth:`invalidate`.

    Parameters
    ----------
    model : Model
        Box, kernel, ``c0`` and momentum form.
    state : State
        The particles; read at every rebuild of the cell list, never modified.
    """

    #: the particles' storage is permuted into cell order now and then (the gathers then
    #: read memory in order)
    cell_sorted = True

    def __init__(self, *, model, state):
        self.model = model
        self.state = state
        self._cells = CellList(state.n, model.kernel.support, model.Lx, model.Ly, state.precision)
        self._valid = False
        self._ids_ready = False
        c = self._cells
        self._bins = PointBins(c.ncx, c.ncy, c.Lx, c.Ly)  # for the sums at points

    def invalidate(self, ids_ready=False):
        """The particles moved (or were permuted): rebuild the cell list before the next sum.

        Parameters
        ----------
        ids_ready : bool
            The mover wrote the cells of the new positions into :meth:`cell_ids` (see
            :func:`.flows.drift`), so the rebuild need not compute them.
        """
        self._valid = False
        self._ids_ready = ids_ready

    def cell_ids(self):
        """The cell list's per-particle cells, for a drift that computes them as it moves.

        Returns
        -------
        cell_of : ndarray
            Per storage slot, its cell index.
        ncx, ncy : int
            The cells along x and y.
        """
        c = self._cells
        return c.cell_of, c.ncx, c.ncy

    @property
    def cells(self):
        """The cell list of the current positions (:class:`~.neighbours.CellList`), rebuilt
        here after :meth:`invalidate`."""
        if not self._valid:
            s = self.state
            self._cells.build(s.x, s.y, s.mass, ids_ready=self._ids_ready)
            self._valid = True
            self._ids_ready = False
        return self._cells

    @property
    def cell_order(self):
        """``order[k]``: the storage slot of the ``k``-th particle in cell order."""
        return self.cells.order

    def depth_at_particles(self, *, out=None, weights=None):
        """Depth (3.2) at the particles, in storage order.

        Parameters
        ----------
        out : ndarray, optional
            Where to write it (of the particles' precision).
        weights : array_like, optional
            Weights in place of the masses (the particles stay where they are): the
            matrix-vector product ``sum_j w_j W(X_k - X_j)`` of the interpolate-mass solve.

        Returns
        -------
        ndarray
            The depth at each storage slot (``out`` when given).
        """
        cells = self.cells
        s = self.state
        out = np.empty(s.n, s.precision) if out is None else out
        if weights is not None:
            cells.ms[:] = np.asarray(weights, dtype=s.precision)[cells.order]
        try:
            depth_at_particles(cells, self.model.kernel, s.mass, out)
        finally:
            if weights is not None:
                cells.ms[:] = s.mass[cells.order]
        return out

    def acceleration(self, *, out=None, depth=None, ndens=None):
        """Acceleration of the model's momentum form at the particles, in storage order.

        Parameters
        ----------
        out : (ndarray, ndarray), optional
            ``(ax, ay)`` to write into.
        depth : ndarray, optional
            Also the depth (3.2), written here, in the same pass.
        ndens : ndarray, optional
            With ``depth``: as well the number density, written here.

        Returns
        -------
        ax, ay : ndarray
            The acceleration's components (``out`` when given).
        """
        cells = self.cells
        s, m = self.state, self.model
        ax, ay = (np.empty(s.n, s.precision), np.empty(s.n, s.precision)) if out is None else out
        # with equal masses (3.7)'s (m_k + m_j) / 2 is m_j: it is (3.6), one computation
        form = "3.6" if m.momentum == "3.7" and equal_masses(s.mass) else m.momentum
        accelerations(cells, m.kernel, m.c0, form, s.mass, ax, ay, depth, ndens)
        return ax, ay

    def grad_depth_at(self, x, y, *, out=None):
        """``grad h`` at points (not necessarily folded into the box).

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        out : (ndarray, ndarray), optional
            Arrays of that size to write into.

        Returns
        -------
        hx, hy : ndarray
            The gradient's components at the points (``out`` when given).
        """
        x, y = _points(x, y)
        return pair_into(
            out, *grad_depth_at_points(self.cells, self._bins, self.model.kernel, x, y)
        )

    def depth_at(self, x, y):
        """Depth (3.2) at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.

        Returns
        -------
        ndarray
            The depth at each point, float64.
        """
        return self.fields_at(x, y)["depth"]

    def number_density(self):
        """``n_k = sum_j W(|X_k - X_j|)`` at the particles.

        Returns
        -------
        ndarray
            The number density at each storage slot.
        """
        return self.depth_at_particles(weights=np.ones(self.state.n))

    def fields_at(self, x, y, *, shepard=False, ndens=None):
        """Depth, u, v, relative vorticity and hq at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        shepard : bool
            Also the Shepard-normalised depth ``depth_shepard`` (particle volumes
            ``1 / n_k``, see :mod:`.interpolate`).
        ndens : ndarray, optional
            The number density at the particles for ``shepard``; else from one more sum
            over the particles.

        Returns
        -------
        dict of str to ndarray
            Flat float64 arrays ``depth``, ``u``, ``v``, ``vorticity`` and ``hq`` (and
            ``depth_shepard`` with ``shepard``).
        """
        x, y = _points(x, y)
        if shepard and ndens is None:
            ndens = self.number_density()
        volumes = 1.0 / ndens if shepard else None
        return fields_at_points(
            self.cells, self._bins, self.state, x, y, self.model.kernel, volumes=volumes
        )


def depth_at(x, y, *, model, state):
    """Depth (3.2) of ``state`` at points, for a single call (see :func:`make_sums`).

    Parameters
    ----------
    x, y : array_like
        The points, of one size.
    model : Model
        Box, kernel and evaluation.
    state : State
        The particles.

    Returns
    -------
    ndarray
        The depth at each point, float64.
    """
    return make_sums(model=model, state=state).depth_at(x, y)


def grad_depth_at(x, y, *, model, state):
    """``grad h`` of ``state`` at points, for a single call (see :func:`make_sums`).

    Parameters
    ----------
    x, y : array_like
        The points, of one size.
    model : Model
        Box, kernel and evaluation.
    state : State
        The particles.

    Returns
    -------
    hx, hy : ndarray
        The gradient's components at the points.
    """
    return make_sums(model=model, state=state).grad_depth_at(x, y)


def fields_at(x, y, *, model, state):
    """Depth, u, v, vorticity and hq of ``state`` at points, for a single call.

    Parameters
    ----------
    x, y : array_like
        The points, of one size.
    model : Model
        Box, kernel and evaluation.
    state : State
        The particles.

    Returns
    -------
    dict of str to ndarray
        Flat float64 arrays ``depth``, ``u``, ``v``, ``vorticity`` and ``hq``
        (:meth:`Sums.fields_at`).
    """
    return make_sums(model=model, state=state).fields_at(x, y)


def acceleration(*, model, state):
    """The momentum form's acceleration of ``state``, for a single call.

    Parameters
    ----------
    model : Model
        Box, kernel, ``c0``, momentum form and evaluation.
    state : State
        The particles.

    Returns
    -------
    ax, ay : ndarray
        The acceleration's components at the particles, in storage order.
    """
    return make_sums(model=model, state=state).acceleration()

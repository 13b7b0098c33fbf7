"""SPH sums at points: the core's public, keyword-only API over the numba gathers.

The gathers of :mod:`.forces`, :mod:`.interpolate` and :mod:`.loops` take a dozen
positional arrays of a cell list; nothing outside the core calls them. Callers use either

* :func:`make_sums`, the sums over one particle state: a :class:`Sums` (neighbours in
  cells) or, for a model whose ``evaluation`` is ``"spectral"``, a
  :class:`~.spectral.SpectralSums` (Fourier series by NUFFT) with the same methods;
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
from .neighbours import CellList


def _points(x, y):
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    y = np.ascontiguousarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same size, got {x.size} and {y.size}")
    return x, y


def make_sums(*, model, state):
    """The sums of ``state`` under ``model``: direct or spectral, as the model says."""
    if model.evaluation == "spectral":
        from .spectral import SpectralSums

        return SpectralSums(model=model, state=state)
    return Sums(model=model, state=state)


class Sums:
    """SPH sums of one particle state.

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
        self._cells = CellList(state.n, model.kernel.support, model.Lx, model.Ly,
                               state.precision)
        self._valid = False
        self._ids_ready = False
        c = self._cells
        self._bins = PointBins(c.ncx, c.ncy, c.Lx, c.Ly)  # for the sums at points

    def invalidate(self, ids_ready=False):
        """The particles moved (or were permuted): rebuild the cell list before the next sum.
        ``ids_ready``: the mover wrote the cells of the new positions into
        :meth:`cell_ids` (see :func:`.flows.drift`)."""
        self._valid = False
        self._ids_ready = ids_ready

    def cell_ids(self):
        """``(cell_of, ncx, ncy)``, for a drift that computes the cells as it moves."""
        c = self._cells
        return c.cell_of, c.ncx, c.ncy

    @property
    def cells(self):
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
        """Depth (3.2) at the particles, storage order. ``weights`` replaces the masses in
        the sum (the particles stay where they are): the matrix-vector product
        ``sum_j w_j W(X_k - X_j)`` of the interpolate-mass solve."""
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
        """Acceleration of the model's momentum form at the particles (storage order), into
        ``out = (ax, ay)`` if given; with ``depth`` (an array) also the depth, and with
        ``ndens`` as well the number density, in the same pass."""
        cells = self.cells
        s, m = self.state, self.model
        ax, ay = (np.empty(s.n, s.precision), np.empty(s.n, s.precision)) if out is None else out
        accelerations(cells, m.kernel, m.c0, m.momentum, s.mass, ax, ay, depth, ndens)
        return ax, ay

    def grad_depth_at(self, x, y, *, out=None):
        """``grad h`` at points ``(x, y)`` (not necessarily folded into the box)."""
        x, y = _points(x, y)
        return pair_into(out, *grad_depth_at_points(self.cells, self._bins,
                                                    self.model.kernel, x, y))

    def depth_at(self, x, y):
        """Depth (3.2) at points ``(x, y)``."""
        return self.fields_at(x, y)["depth"]

    def number_density(self):
        """``n_k = sum_j W(|X_k - X_j|)`` at the particles (storage order)."""
        return self.depth_at_particles(weights=np.ones(self.state.n))

    def fields_at(self, x, y, *, shepard=False, ndens=None):
        """Depth, u, v, relative vorticity and hq at points: a dict of flat arrays. With
        ``shepard`` also the Shepard-normalised depth ``depth_shepard`` (particle volumes
        ``1 / n_k``, see :mod:`.interpolate`), from the number density ``ndens`` at the
        particles if given, else from one more sum over the particles."""
        x, y = _points(x, y)
        if shepard and ndens is None:
            ndens = self.number_density()
        volumes = 1.0 / ndens if shepard else None
        return fields_at_points(self.cells, self._bins, self.state, x, y, self.model.kernel,
                                volumes=volumes)


def depth_at(x, y, *, model, state):
    """Depth (3.2) of ``state`` at points ``(x, y)`` (one-off; see :class:`Sums`)."""
    return make_sums(model=model, state=state).depth_at(x, y)


def grad_depth_at(x, y, *, model, state):
    """``grad h`` of ``state`` at points ``(x, y)`` (one-off; see :class:`Sums`)."""
    return make_sums(model=model, state=state).grad_depth_at(x, y)


def fields_at(x, y, *, model, state):
    """Depth, u, v, vorticity and hq of ``state`` at points (one-off; see :class:`Sums`)."""
    return make_sums(model=model, state=state).fields_at(x, y)


def acceleration(*, model, state):
    """The momentum form's acceleration of ``state`` (one-off; see :class:`Sums`)."""
    return make_sums(model=model, state=state).acceleration()

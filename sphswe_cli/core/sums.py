"""The interface of the SPH sums, which both engines provide.

The stepper, the tracer loops, the quality measures and the one-off functions of
:mod:`.evaluate` ask a sums object for depths, accelerations and fields, and never which
engine it is: :class:`~.evaluate.Sums` (over the neighbours in a cell list) or
:class:`~.spectral.SpectralSums` (over the periodic kernel's Fourier series, by NUFFTs).
:func:`~.evaluate.make_sums` chooses one from the model's ``evaluation``.

This module imports nothing from the core, so that either engine, and whatever uses them,
can name the interface without importing the other.
"""

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ParticleSums(Protocol):
    """SPH sums of one particle state: what :class:`~.evaluate.Sums` and
    :class:`~.spectral.SpectralSums` both provide (a structural type: neither derives from
    it).

    Attributes
    ----------
    model : Model
        Box, kernel, ``c0``, momentum form and evaluation.
    state : State
        The particles; read, never modified.
    cell_sorted : bool
        Whether the stepper should permute the particles' storage into :attr:`cell_order`
        now and then.
    """

    model: object
    state: object
    cell_sorted: bool

    def invalidate(self, ids_ready: bool = False) -> None:
        """The particles moved (or were permuted): forget what depends on their positions.

        Parameters
        ----------
        ids_ready : bool
            The mover wrote the cells of the new positions into :meth:`cell_ids` (see
            :func:`~.flows.drift`).
        """

    def cell_ids(self) -> tuple[np.ndarray, int, int]:
        """The cell of each particle, for a drift that computes the cells as it moves.

        Returns
        -------
        cell_of : ndarray
            Per storage slot, its cell index (written by the drift).
        ncx, ncy : int
            The cells along x and y.
        """

    @property
    def cell_order(self) -> np.ndarray:
        """``order[k]``: the storage slot of the ``k``-th particle in cell order."""

    def depth_at_particles(
        self, *, out: np.ndarray | None = None, weights: np.ndarray | None = None
    ) -> np.ndarray:
        """Depth (3.2) at the particles, in storage order.

        Parameters
        ----------
        out : ndarray, optional
            Where to write it (of the particles' precision).
        weights : array_like, optional
            Weights in place of the masses: the product ``sum_j w_j W(X_k - X_j)``.

        Returns
        -------
        ndarray
            The depth at each storage slot (``out`` when given).
        """

    def acceleration(
        self,
        *,
        out: tuple[np.ndarray, np.ndarray] | None = None,
        depth: np.ndarray | None = None,
        ndens: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The model's momentum form's acceleration at the particles, in storage order.

        Parameters
        ----------
        out : (ndarray, ndarray), optional
            ``(ax, ay)`` to write into.
        depth : ndarray, optional
            Also the depth (3.2), written here, from the same pass.
        ndens : ndarray, optional
            With ``depth``: also the number density, written here.

        Returns
        -------
        ax, ay : ndarray
            The acceleration's components (``out`` when given).
        """

    def grad_depth_at(
        self, x: np.ndarray, y: np.ndarray, *, out: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``grad h`` at points, which need not be folded into the box.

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

    def depth_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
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

    def number_density(self) -> np.ndarray:
        """``n_k = sum_j W(|X_k - X_j|)`` at the particles, in storage order.

        Returns
        -------
        ndarray
            The number density at each storage slot.
        """

    def fields_at(
        self,
        x: np.ndarray,
        y: np.ndarray,
        *,
        shepard: bool = False,
        ndens: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Depth, velocity, relative vorticity and ``hq`` at points.

        Parameters
        ----------
        x, y : array_like
            The points, of one size.
        shepard : bool
            Also the Shepard-normalised depth ``depth_shepard`` (particle volumes
            ``1 / n_k``).
        ndens : ndarray, optional
            The number density at the particles for ``shepard`` (else one more sum).

        Returns
        -------
        dict of str to ndarray
            Flat float64 arrays ``depth``, ``u``, ``v``, ``vorticity`` and ``hq`` (and
            ``depth_shepard`` with ``shepard``).
        """

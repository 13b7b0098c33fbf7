"""The two exactly solvable sub-flows of the splitting (docs/model.md §3).

* A, drift with rotation: ``dX/dt = U, dU/dt = -f0 U_perp`` with ``U_perp = (-v, u)``.
  In complex form ``w = u + i v``, ``z = x + i y``:
  ``w(t) = w0 e^{-i f0 t}``, ``z(t) = z0 + w0 (1 - e^{-i f0 t}) / (i f0)``.
  Writing ``theta = f0 t``, ``(1 - e^{-i theta}) / (i f0) = t (S - i C)`` with
  ``S = sin(theta)/theta`` and ``C = (1 - cos theta)/theta``, both evaluated without
  cancellation (a series for small ``theta``, ``2 sin^2(theta/2)`` otherwise).
  ``f0 = 0`` is a plain drift, handled by its own loop so a non-rotating scene pays nothing.
* B, kick: ``dX/dt = 0, dU/dt = F(X)``, exact because ``F`` depends on ``X`` alone.

Positions are folded back into the box after every drift. The drifts work in float64
whatever the state's precision and round once, on storing; a float32 position that rounds
up to the box's edge is folded to 0, and the cell a drift writes is that of the stored
position.
"""

import math

import numba as nb
import numpy as np

from .neighbours import cell_index

# Below this |theta| the series of S and C are used (truncation error < 1e-17).
_SERIES_THETA = 1e-3


def rotation_coefficients(f0, t):
    """Constants ``(cos, sin, a, b)`` of the rotating drift over a time ``t``.

    The exact flow is ``u' = cos u + sin v``, ``v' = cos v - sin u``,
    ``x' = x + a u + b v``, ``y' = y + a v - b u``, with ``a = t S`` and ``b = t C``.

    Parameters
    ----------
    f0 : float
        Coriolis parameter, 1/time.
    t : float
        The drift's duration.

    Returns
    -------
    cos, sin : float
        ``cos(f0 t)`` and ``sin(f0 t)``.
    a, b : float
        ``t S`` and ``t C``, in units of time.
    """
    theta = f0 * t
    if abs(theta) < _SERIES_THETA:
        th2 = theta * theta
        S = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        C = theta * (0.5 - th2 / 24.0 + th2 * th2 / 720.0)
    else:
        S = math.sin(theta) / theta
        C = 2.0 * math.sin(0.5 * theta) ** 2 / theta
    return math.cos(theta), math.sin(theta), t * S, t * C


@nb.njit(cache=True, inline="always")
def wrap(x, L):
    """Fold ``x`` into ``[0, L)``.

    Parameters
    ----------
    x : float
        A coordinate, anywhere.
    L : float
        The side's length (> 0).

    Returns
    -------
    float
        ``x`` modulo ``L``, in ``[0, L)``.
    """
    x = x - L * math.floor(x / L)
    if x >= L:  # a tiny negative x rounds up to L
        x -= L
    return x


@nb.njit(cache=True, inline="always")
def _store(x, y, i, xi, yi, Lx, Ly):
    """Store a folded position at ``i`` in the arrays' precision; returns what was stored
    (a float32 value that rounded up to the edge becomes 0)."""
    x[i] = xi
    y[i] = yi
    xs = x[i]
    ys = y[i]
    if xs >= Lx:
        x[i] = 0.0
        xs = x[i]
    if ys >= Ly:
        y[i] = 0.0
        ys = y[i]
    return xs, ys


@nb.njit(cache=True, parallel=True)
def drift(x, y, u, v, t, Lx, Ly, cell_of=None, ncx=1, ncy=1):
    """Plain drift ``X += t U`` (the A flow for ``f0 = 0``), folded into the box; with
    ``cell_of`` also each particle's cell of an ``ncx`` x ``ncy`` grid, in the same pass.

    Parameters
    ----------
    x, y : ndarray
        (N,) positions, float64 or float32, updated in place.
    u, v : ndarray
        (N,) velocities.
    t : float
        The drift's duration.
    Lx, Ly : float
        Sides of the periodic box.
    cell_of : ndarray, optional
        (N,) int64: each particle's cell index (row-major), written when given.
    ncx, ncy : int
        Cells along x and y of the grid of ``cell_of``.
    """
    fx = ncx / Lx
    fy = ncy / Ly
    for i in nb.prange(x.size):
        xi, yi = _store(x, y, i, wrap(x[i] + t * u[i], Lx), wrap(y[i] + t * v[i], Ly), Lx, Ly)
        if cell_of is not None:
            cell_of[i] = cell_index(xi, yi, fx, fy, ncx, ncy)


@nb.njit(cache=True, parallel=True)
def drift_rotating(x, y, u, v, cos_t, sin_t, a, b, Lx, Ly, cell_of=None, ncx=1, ncy=1):
    """Exact drift with rotation (the A flow for ``f0 != 0``); see :func:`rotation_coefficients`
    (and :func:`drift` for ``cell_of``).

    Parameters
    ----------
    x, y : ndarray
        (N,) positions, float64 or float32, updated in place.
    u, v : ndarray
        (N,) velocities, rotated in place.
    cos_t, sin_t, a, b : float
        The drift's constants from :func:`rotation_coefficients`.
    Lx, Ly : float
        Sides of the periodic box.
    cell_of : ndarray, optional
        (N,) int64: each particle's cell index (row-major), written when given.
    ncx, ncy : int
        Cells along x and y of the grid of ``cell_of``.
    """
    fx = ncx / Lx
    fy = ncy / Ly
    for i in nb.prange(x.size):
        ui = u[i]
        vi = v[i]
        xi, yi = _store(
            x, y, i, wrap(x[i] + a * ui + b * vi, Lx), wrap(y[i] + a * vi - b * ui, Ly), Lx, Ly
        )
        u[i] = cos_t * ui + sin_t * vi
        v[i] = cos_t * vi - sin_t * ui
        if cell_of is not None:
            cell_of[i] = cell_index(xi, yi, fx, fy, ncx, ncy)


@nb.njit(cache=True, parallel=True)
def kick(u, v, ax, ay, t):
    """Kick ``U += t F`` (the B flow).

    Parameters
    ----------
    u, v : ndarray
        (N,) velocities, updated in place.
    ax, ay : ndarray
        (N,) accelerations ``F``.
    t : float
        The kick's duration.
    """
    for i in nb.prange(u.size):
        u[i] += t * ax[i]
        v[i] += t * ay[i]


@nb.njit(cache=True, parallel=True)
def wrap_array(x, L):
    """A copy of ``x`` folded into ``[0, L)``.

    Parameters
    ----------
    x : ndarray
        (N,) coordinates, float64 or float32.
    L : float
        The side's length (> 0).

    Returns
    -------
    ndarray
        (N,) of the dtype of ``x``, in ``[0, L)``.
    """
    out = np.empty_like(x)
    for i in nb.prange(x.size):
        out[i] = wrap(x[i], L)
        if out[i] >= L:  # a float32 value rounded up to the edge
            out[i] = 0.0
    return out

"""Diagnostics as functions of the state (``docs/model.md``, sections 2 and 5).

* ``E = sum_k m_k |U_k|^2 / 2 + (c0/2) sum_k m_k h(X_k)``: conserved by (3.6), the
  Hamiltonian of the canonical pair ``(X_k, P_k = m_k U_k)``;
* ``H = sum_k |U_k|^2 / 2 + (c0/2) sum_k h(X_k)``: the paper's Hamiltonian, conserved by
  (3.7) (canonical in ``(X, U)``);
* momentum ``sum m_k U_k`` (conserved by (3.6) when ``f0 = 0``) and ``sum U_k`` ((3.7));
* total mass ``sum m_k``, exactly the integral of the depth (3.2).

* generalised enstrophies ``Q_f = sum_k m_k f(q_k)`` for ``f(q) = q, q^2`` (exact: labels are
  constant);
* the paper's quality measures: the rms of ``U_k - u(X_k)`` relative to rms U, and the rms
  over a grid of ``hq - (curl u + f0)`` relative to the rms relative vorticity ``curl u``.

Coriolis does no work, so both energies keep their status on the f-plane. Circulation of
loops is in :mod:`.loops`.
"""

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _sums(mass, u, v, depth, ident):
    """Serial sums in identity order (``ident[i]`` the identity of storage slot ``i``), so
    that they do not depend on how the stepper has permuted the storage: sum m|U|^2,
    sum m h, sum |U|^2, sum h, sum m u, sum m v, sum u, sum v, sum m."""
    slot = np.empty(mass.size, np.int64)
    for i in range(mass.size):
        slot[ident[i]] = i
    out = np.zeros(9)
    for k in range(mass.size):
        i = slot[k]
        m = np.float64(mass[i])  # float64 whatever the state's precision
        ui = np.float64(u[i])
        vi = np.float64(v[i])
        hi = np.float64(depth[i])
        q = ui * ui + vi * vi
        out[0] += m * q
        out[1] += m * hi
        out[2] += q
        out[3] += hi
        out[4] += m * ui
        out[5] += m * vi
        out[6] += ui
        out[7] += vi
        out[8] += m
    return out


@nb.njit(cache=True)
def _all_finite(a):
    for i in range(a.size):
        if not math.isfinite(a[i]):
            return False
    return True


def all_finite(*arrays):
    """Whether every value of every (1-D float) array is finite; compiled without fastmath,
    so a NaN is always seen, and without temporaries.

    Parameters
    ----------
    *arrays : array_like
        Float arrays of any shape (flattened here).

    Returns
    -------
    bool
        True when no value is NaN or infinite (also for no arrays at all).
    """
    return all(_all_finite(np.ascontiguousarray(a).ravel()) for a in arrays)


def energy_E(model, state, depth):
    """Mass-weighted energy ``E`` given the depth at the particles (storage order).

    Parameters
    ----------
    model : Model
        Its ``c0``.
    state : State
        The particles' masses and velocities.
    depth : ndarray
        (N,) the depth (3.2) at the particles, in storage order.

    Returns
    -------
    float
        ``E``, summed in float64 in identity order.
    """
    s = _sums(state.mass, state.u, state.v, depth, state.ident)
    return 0.5 * s[0] + 0.5 * model.c0 * s[1]


def energy_H(model, state, depth):
    """The paper's ``H`` given the depth at the particles (storage order).

    Parameters
    ----------
    model : Model
        Its ``c0``.
    state : State
        The particles' masses and velocities.
    depth : ndarray
        (N,) the depth (3.2) at the particles, in storage order.

    Returns
    -------
    float
        ``H``, summed in float64 in identity order.
    """
    s = _sums(state.mass, state.u, state.v, depth, state.ident)
    return 0.5 * s[2] + 0.5 * model.c0 * s[3]


def momentum_mass(state):
    """``sum_k m_k U_k`` as a length-2 array.

    Parameters
    ----------
    state : State
        The particles' masses and velocities.

    Returns
    -------
    ndarray
        (2,) float64, summed in identity order.
    """
    return _sums(state.mass, state.u, state.v, state.u, state.ident)[4:6].copy()


def momentum_plain(state):
    """``sum_k U_k`` as a length-2 array.

    Parameters
    ----------
    state : State
        The particles' velocities.

    Returns
    -------
    ndarray
        (2,) float64, summed in identity order.
    """
    return _sums(state.mass, state.u, state.v, state.u, state.ident)[6:8].copy()


def summary(model, state, depth):
    """All the state functions of this module as a dict of floats (and 2-arrays).

    Parameters
    ----------
    model : Model
        Its ``c0``.
    state : State
        The particles' masses and velocities.
    depth : ndarray
        (N,) the depth (3.2) at the particles, in storage order.

    Returns
    -------
    dict
        ``t`` and ``step`` of the state, ``E``, ``H``, ``momentum_mass`` and ``momentum``
        ((2,) float64), ``mass``, and the depth's range ``depth_min`` and ``depth_max``.
    """
    s = _sums(state.mass, state.u, state.v, depth, state.ident)
    return {
        "t": state.t,
        "step": state.nstep,
        "E": float(0.5 * s[0] + 0.5 * model.c0 * s[1]),
        "H": float(0.5 * s[2] + 0.5 * model.c0 * s[3]),
        "momentum_mass": s[4:6].copy(),
        "momentum": s[6:8].copy(),
        "mass": float(s[8]),
        "depth_min": float(np.min(depth)),
        "depth_max": float(np.max(depth)),
    }


def enstrophy(state):
    """``(Q_q, Q_q2)``: ``sum m q`` and ``sum m q^2``.

    Parameters
    ----------
    state : State
        The particles' masses and PV labels ``q``.

    Returns
    -------
    Q_q, Q_q2 : float
        ``sum_k m_k q_k`` and ``sum_k m_k q_k**2``.
    """
    return float(np.sum(state.mass * state.pv)), float(np.sum(state.mass * state.pv**2))


#: below this rms vorticity (1/time) the hq mismatch is reported as an absolute figure
VORTICITY_FLOOR = 1e-12


def quality(*, sums, grid_x, grid_y, f0):
    """``(u_U_rms_rel, hq_rms_rel)`` of the state behind ``sums`` (an
    :class:`~.evaluate.Sums`): the particle-velocity mismatch ``U_k - u(X_k)`` relative to
    rms U (absolute when U = 0), and the mismatch ``hq - (curl u + f0)`` at the grid points
    relative to the rms relative vorticity ``curl u`` it should follow (absolute when that
    is below :data:`VORTICITY_FLOOR`). Relative to ``curl u`` and not to ``hq``, which holds
    ``f0``: under strong rotation a mismatch relative to ``hq`` would look small however
    wrong the vorticity is.

    Parameters
    ----------
    sums : ParticleSums
        The sums over the state (its ``state`` and :meth:`~.sums.ParticleSums.fields_at`).
    grid_x, grid_y : array_like
        The grid points, of one size.
    f0 : float
        Coriolis parameter, 1/time.

    Returns
    -------
    u_U_rms_rel, hq_rms_rel : float
        The two mismatches, relative (or absolute, as above).
    """
    st = sums.state
    at = sums.fields_at(st.x, st.y)
    mismatch = np.sqrt(np.mean((st.u - at["u"]) ** 2 + (st.v - at["v"]) ** 2))
    scale = np.sqrt(np.mean(st.u**2 + st.v**2))
    u_u = float(mismatch / scale) if scale > 0 else float(mismatch)
    g = sums.fields_at(grid_x, grid_y)
    diff = np.sqrt(np.mean((g["hq"] - (g["vorticity"] + f0)) ** 2))
    zeta = np.sqrt(np.mean(g["vorticity"] ** 2))
    return u_u, float(diff / zeta) if zeta > VORTICITY_FLOOR else float(diff)

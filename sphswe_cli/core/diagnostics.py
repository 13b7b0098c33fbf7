"""Energies, momenta and mass as functions of the state (DESIGN.md §2 table).

* ``E = sum_k m_k |U_k|^2 / 2 + (c0/2) sum_k m_k h(X_k)``: conserved by (3.6), the
  Hamiltonian of the canonical pair ``(X_k, P_k = m_k U_k)``;
* ``H = sum_k |U_k|^2 / 2 + (c0/2) sum_k h(X_k)``: the paper's Hamiltonian, conserved by
  (3.7) (canonical in ``(X, U)``);
* momentum ``sum m_k U_k`` (conserved by (3.6) when ``f0 = 0``) and ``sum U_k`` ((3.7));
* total mass ``sum m_k``, exactly the integral of the depth (3.2).

Coriolis does no work, so both energies keep their status on the f-plane.
"""

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _sums(mass, u, v, depth):
    """Serial sums (deterministic, no temporaries): sum m|U|^2, sum m h, sum |U|^2, sum h,
    sum m u, sum m v, sum u, sum v, sum m."""
    out = np.zeros(9)
    for i in range(mass.size):
        m = mass[i]
        q = u[i] * u[i] + v[i] * v[i]
        out[0] += m * q
        out[1] += m * depth[i]
        out[2] += q
        out[3] += depth[i]
        out[4] += m * u[i]
        out[5] += m * v[i]
        out[6] += u[i]
        out[7] += v[i]
        out[8] += m
    return out


def energy_E(model, state, depth):
    """Mass-weighted energy ``E`` given the depth at the particles (storage order)."""
    s = _sums(state.mass, state.u, state.v, depth)
    return 0.5 * s[0] + 0.5 * model.c0 * s[1]


def energy_H(model, state, depth):
    """The paper's ``H`` given the depth at the particles (storage order)."""
    s = _sums(state.mass, state.u, state.v, depth)
    return 0.5 * s[2] + 0.5 * model.c0 * s[3]


def momentum_mass(state):
    """``sum_k m_k U_k`` as a length-2 array."""
    return _sums(state.mass, state.u, state.v, state.u)[4:6].copy()


def momentum_plain(state):
    """``sum_k U_k`` as a length-2 array."""
    return _sums(state.mass, state.u, state.v, state.u)[6:8].copy()


def summary(model, state, depth):
    """All the state functions of this module as a dict of floats (and 2-arrays)."""
    s = _sums(state.mass, state.u, state.v, depth)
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

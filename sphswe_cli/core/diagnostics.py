"""Energies, momenta and mass as functions of the state (DESIGN.md §2 table).

* ``E = sum_k m_k |U_k|^2 / 2 + (c0/2) sum_k m_k h(X_k)``: conserved by (3.6), the
  Hamiltonian of the canonical pair ``(X_k, P_k = m_k U_k)``;
* ``H = sum_k |U_k|^2 / 2 + (c0/2) sum_k h(X_k)``: the paper's Hamiltonian, conserved by
  (3.7) (canonical in ``(X, U)``);
* momentum ``sum m_k U_k`` (conserved by (3.6) when ``f0 = 0``) and ``sum U_k`` ((3.7));
* total mass ``sum m_k``, exactly the integral of the depth (3.2).

Coriolis does no work, so both energies keep their status on the f-plane.
"""

import numpy as np


def energy_E(model, state, depth):
    """Mass-weighted energy ``E`` given the depth at the particles (storage order)."""
    m = state.mass
    return 0.5 * float(np.sum(m * (state.u**2 + state.v**2))) + 0.5 * model.c0 * float(
        np.sum(m * depth))


def energy_H(model, state, depth):
    """The paper's ``H`` given the depth at the particles (storage order)."""
    return 0.5 * float(np.sum(state.u**2 + state.v**2)) + 0.5 * model.c0 * float(np.sum(depth))


def momentum_mass(state):
    """``sum_k m_k U_k`` as a length-2 array."""
    return np.array([np.sum(state.mass * state.u), np.sum(state.mass * state.v)])


def momentum_plain(state):
    """``sum_k U_k`` as a length-2 array."""
    return np.array([np.sum(state.u), np.sum(state.v)])


def summary(model, state, depth):
    """All the state functions of this module as a dict of floats (and 2-arrays)."""
    return {
        "t": state.t,
        "step": state.nstep,
        "E": energy_E(model, state, depth),
        "H": energy_H(model, state, depth),
        "momentum_mass": momentum_mass(state),
        "momentum": momentum_plain(state),
        "mass": float(np.sum(state.mass)),
        "depth_min": float(np.min(depth)),
        "depth_max": float(np.max(depth)),
    }

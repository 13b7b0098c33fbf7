"""Noise control by remeshing (``remesh`` in a scenario; docs/model.md §11).

A remesh puts the particles back on the run's unjittered lattice, the sites ``X_i`` of
:func:`.initial.lattice_points`, and gives them what the SPH fields of the old particles
say there:

* masses: ``lattice``, ``m_i = h(X_i) A / N``, whose own SPH depth is ``h`` smoothed once
  more by the kernel (a bias of the kernel's order per remesh); or ``interpolate``, the
  masses whose SPH depth equals ``h(X_i)`` at every site, solved exactly on the lattice by
  :func:`.initial.lattice_mass_solve`;
* velocities: the SPH velocity (3.4), ``u(X_i) = sum_j m_j U_j W_j(X_i) / h(X_i)``;
* PV labels: the mass-weighted average of the old labels, ``hq(X_i) / h(X_i)``;
* ``corrected`` (the choice of ``auto`` where the interpolation is ill-conditioned):
  lattice masses, and these velocities and labels, each improved by one Richardson step
  ``a <- 2 a - S[a]``, ``S`` the new particles' own SPH field at the sites: the second
  smoothing's bias ``1 - What`` becomes ``(1 - What)^2``, and for a Fourier-positive
  kernel (``0 <= What <= 1``) nothing is amplified more than twofold; with
  ``interpolate`` the momenta ``m_i u_i`` and ``m_i q_i`` are solved for as the masses
  are, so that all three fields are the old ones at every site.

The masses are then scaled so that the total mass is the old one exactly, and a uniform
velocity is added so that the total momentum is too. Energy, circulation and the PV
Casimirs change by the interpolation's error, and a remesh cannot be undone, so the run is
no longer time-reversible; what it buys is a particle distribution free of the disorder
that strain builds up (measured in experiments/tradeoff/remesh.sh).
"""

import functools

import numpy as np

from . import core, initial

#: how a remesh makes its masses (and velocities)
MASSES = ("lattice", "corrected", "interpolate")


class RemeshError(ValueError):
    """A remesh that would make a non-positive depth or mass (the run stops as unstable)."""


class Remesher:
    """Remeshes a :class:`core.Stepper` onto the lattice ``(kind, (nx, ny))`` of its box."""

    def __init__(self, model, kind, shape, masses):
        if masses not in MASSES:
            raise ValueError(f"remesh masses must be one of {MASSES}, not {masses!r}")
        self.model = model
        self.kind = kind
        self.shape = tuple(int(s) for s in shape)
        self.masses = masses
        self.pos = initial.lattice_points(kind, *self.shape, model.Lx, model.Ly)
        self._systems = None

    def __call__(self, stepper):
        st = stepper.state
        X, Y = self.pos[:, 0], self.pos[:, 1]
        f = stepper.sums.fields_at(X, Y)
        h = np.asarray(f["depth"], float)
        if not np.all(h > 0):
            k = int(np.argmin(h))
            raise RemeshError(
                f"remesh at step {st.nstep}: the SPH depth at lattice site "
                f"({X[k]:.4g}, {Y[k]:.4g}) is {h[k]:.3g}, not positive"
            )
        n = st.n
        mass_old = st.mass.astype(float)
        total = float(np.sum(mass_old))
        u, v = np.asarray(f["u"], float), np.asarray(f["v"], float)
        pv = np.asarray(f["hq"], float) / h
        if self.masses == "interpolate":  # mass, momentum and PV fields, each exactly
            if self._systems is None:  # the lattice's systems, kept: they never change
                self._systems = initial.lattice_systems(
                    self.model, self.kind, *self.shape, self.pos
                )
            solve = functools.partial(
                initial.lattice_mass_solve,
                self.model,
                self.kind,
                *self.shape,
                self.pos,
                systems=self._systems,
            )
            m, _ = solve(h)
            u, v, pv = (solve(h * a)[0] / m for a in (u, v, pv))
        else:
            m = h * (self.model.area / n)
        if self.masses == "corrected":  # one Richardson step towards the interpolation
            own = core.State.from_arrays(
                self.pos, np.column_stack([u, v]), m, pv, box=(self.model.Lx, self.model.Ly)
            )
            g = core.make_sums(model=self.model, state=own).fields_at(X, Y)
            m = m * 2.0 - g["depth"] * (self.model.area / n)
            u, v = 2.0 * u - g["u"], 2.0 * v - g["v"]
            pv = 2.0 * pv - g["hq"] / g["depth"]
        m = m * (total / float(np.sum(m)))
        if not np.all(m > 0):
            k = int(np.argmin(m))
            raise RemeshError(
                f"remesh at step {st.nstep}: the interpolated mass at lattice "
                f"site ({X[k]:.4g}, {Y[k]:.4g}) is {m[k]:.3g}, not positive "
                "(the depth varies too fast for the kernel); use remesh.masses "
                "'corrected'"
            )
        u = u + (float(mass_old @ st.u) - float(m @ u)) / total
        v = v + (float(mass_old @ st.v) - float(m @ v)) / total
        stepper.replace_particles(X, Y, u, v, m, pv)

"""The spectral sums' tolerance contract over its whole range (docs/spectral.md, "The
tolerance"): every kernel, every tolerance from 1e-2 to the tightest accepted (the NUFFTs'
floor, or the most modes a run may use), against sums we did not write through the same
code: all pairs (compact and cut kernels) or the Fourier series summed directly in numpy
(periodic ones)."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core import forces, spectral

from .test_spectral import _random_state


def _mode_sum(kernel, state, L, reach):
    """The periodic kernel's depth and gradient at the particles by its Fourier series
    summed directly in numpy, every mode out to ``reach`` (where ``What`` is negligible)."""
    n1 = int(math.ceil(reach * L / (2 * math.pi)))
    k = 2 * math.pi / L * np.arange(-n1, n1 + 1)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    w = spectral.transform(kernel, np.hypot(kx, ky)).ravel() / L**2
    kx, ky = kx.ravel(), ky.ravel()
    c = (
        state.mass[None, :]
        * np.exp(-1j * (kx[:, None] * state.x[None, :] + ky[:, None] * state.y[None, :]))
    ).sum(axis=1)
    e = np.exp(1j * (kx[None, :] * state.x[:, None] + ky[None, :] * state.y[:, None]))
    h = np.real(e @ (w * c))
    gx = np.real(e @ (1j * kx * w * c))
    gy = np.real(e @ (1j * ky * w * c))
    return h, gx, gy


#: every kernel at a support below half the 12 x 12 box (in spacings = box units here)
SWEEP_KERNELS = [
    ("wendland_c2", 2.5, {}),
    ("wendland_c4", 5.0, {}),
    ("cubic_spline", 2.4, {}),
    ("gaussian", 5.0, {"width": 1.25}),
    ("gaussian", 5.0, {"width": 1.0, "order": 6}),
    ("imq", 5.0, {}),
    ("periodic_gaussian", 6.0, {}),
    ("periodic_gaussian", 6.0, {"order": 4}),
    ("periodic_imq", 5.0, {}),
]
SWEEP_TOLERANCES = (1e-2, 3e-3, 1e-3, 1e-4, 1e-6, 1e-8, 1e-10)


@pytest.mark.parametrize(
    "name,support,params",
    SWEEP_KERNELS,
    ids=[f"{n}-{p.get('order', 2)}" for n, _, p in SWEEP_KERNELS],
)
def test_the_tolerance_contract_holds_over_the_whole_range(name, support, params):
    """144 random particles in a 12 x 12 box, 3 seeds, (3.7), every tolerance from 1e-2 to
    the tightest accepted: the depth within half of tolerance * h_mean and the
    acceleration within half of tolerance * c0 h_mean G of the all-pairs sums (compact
    and cut kernels) or of the directly summed Fourier series (periodic ones); a tolerance
    below finufft's floor is refused with a ValueError naming the reachable one, one that
    needs more than 2^26 modes (the compact kernels' tight tolerances: their cut grows as
    a power of the tolerance) with one naming the modes (the plan turns both into exit 2),
    never a crash. The truncated IMQ, whose transform falls like k^-3.5, is accepted at
    1e-2 alone (1023 modes a side)."""
    L, n = 12.0, 144
    kernel = core.make_kernel(name, support, **params)
    tolerances = []
    for t in (*SWEEP_TOLERANCES, 1e-11, 1e-12, 1e-13, 1e-14):  # to the tightest accepted
        try:
            spectral.Modes(kernel, L, L, t, n)
        except ValueError as exc:  # refused, saying why
            assert "tolerance" in str(exc), exc
            break
        tolerances.append(t)
    assert tolerances  # the loosest at least
    states = [_random_state(n, L, seed=10 + seed) for seed in range(3)]
    refs = []
    for state in states:  # the exact sums: (depth, ax, ay)
        if kernel.periodic:
            from sphswe_cli.core.stability import fourier_reach

            reach = fourier_reach(kernel)
            h0, gx, gy = _mode_sum(kernel, state, L, reach)
            _, nx_, ny_ = _mode_sum(
                kernel,
                core.State.from_arrays(
                    np.column_stack([state.x, state.y]), np.zeros((n, 2)), np.ones(n), box=(L, L)
                ),
                L,
                reach,
            )
            refs.append((h0, -0.5 * (state.mass * nx_ + gx), -0.5 * (state.mass * ny_ + gy)))
        else:
            ax0, ay0, h0 = np.empty(n), np.empty(n), np.empty(n)
            forces.accel_direct(
                state.x,
                state.y,
                state.mass,
                L,
                L,
                kernel.support,
                kernel.kind,
                kernel.params,
                1.0,
                True,
                ax0,
                ay0,
            )
            forces.depth_direct(
                state.x, state.y, state.mass, L, L, kernel.support, kernel.kind, kernel.params, h0
            )
            refs.append((h0, ax0, ay0))
    worst = 0.0
    for tol in tolerances:
        model = core.Model(
            Lx=L, Ly=L, kernel=kernel, c0=1.0, momentum="3.7", evaluation="spectral", tolerance=tol
        )
        G = model.spectral_modes(n).grad_scale
        for seed, (state, (h0, ax0, ay0)) in enumerate(zip(states, refs)):
            hbar = state.mass.sum() / L**2
            h = np.empty(n)
            ax, ay = core.make_sums(model=model, state=state).acceleration(
                depth=h, ndens=np.empty(n)
            )
            acc = max(np.abs(ax - ax0).max(), np.abs(ay - ay0).max()) / (hbar * G)
            depth = np.abs(h - h0).max() / hbar
            worst = max(worst, acc / tol, depth / tol)
            assert acc <= 0.5 * tol and depth <= 0.5 * tol, (tol, seed, acc / tol, depth / tol)
    assert worst > 1e-3  # the check has teeth

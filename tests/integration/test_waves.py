"""Linear inertia-gravity waves obey the kernel's dispersion relation (docs/model.md §8).

Resolution: hexagonal lattice of 48 x 56 particles, wavelength 24 nearest spacings
(mode 2 along x), kernel support 5 mean spacings for the continuum relation
``omega^2 = f0^2 + c0 H k^2 What(k)`` (1%; 9 spacings for the truncated IMQ, whose W'' jumps
at the cut-off so that its lattice sums converge slowly: 6% off at 5 spacings, 1.4% at 7,
0.4% at 9), and the benchmark's 2.5 spacings for the lattice relation (with its aliasing,
1e-3). At 2.5 spacings the aliasing alone moves the frequency by 2-5%, which is why the
continuum check needs the wider support.
"""

import math

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core import stability
from tests.helpers import periodic_diff

NX, NY, MODE = 48, 56, 2


def measured_frequency(kernel_name, support, f0, c0=1.0, depth=1.0, eps=1e-6, mode=MODE, **summing):
    """``(measured, continuum, lattice)`` frequencies of a travelling wave of ``mode``
    wavelengths along x; ``summing``: the model's ``evaluation`` and ``tolerance``."""
    Lx, Ly = core.hex_box(NX, NY, 1.0)
    pos0 = core.hex_lattice(NX, NY, Lx, Ly)
    n = pos0.shape[0]
    cell = Lx * Ly / n
    kernel = core.make_kernel(kernel_name, support * core.mean_spacing(n, Lx, Ly))
    k = 2 * math.pi * mode / Lx
    omega = float(stability.omega_continuum(kernel, k, c0, depth, f0)[0])
    a1, a2 = core.lattice_vectors("hex", Lx, Ly, NX, NY)
    omega_lat = float(
        stability.omega_lattice(kernel, a1, a2, [[k, 0.0]], c0 * depth * cell, f0)[0][0]
    )
    # travelling wave with the inertia-gravity polarisation
    phase = k * pos0[:, 0]
    pos = pos0 + eps * np.column_stack([np.cos(phase), f0 / omega * np.sin(phase)])
    vel = eps * np.column_stack([omega * np.sin(phase), -f0 * np.cos(phase)])
    model = core.Model(Lx=Lx, Ly=Ly, kernel=kernel, c0=c0, f0=f0, **summing)
    state = core.State.from_arrays(pos, vel, np.full(n, cell * depth), box=(Lx, Ly))
    stepper = core.Stepper(model, state, dt=2 * math.pi / omega / 200)
    times, amps = [], []
    for _ in range(400):  # two periods
        d = periodic_diff(state.positions(), pos0, Lx, Ly)
        amps.append(np.sum(d[:, 0] * np.exp(-1j * phase)))
        times.append(state.t)
        stepper.step()
    measured = -np.polyfit(times, np.unwrap(np.angle(amps)), 1)[0]
    return measured, omega, omega_lat


@pytest.mark.parametrize("f0", [0.0, 0.1])
@pytest.mark.parametrize(
    "kernel,support",
    [
        ("wendland_c2", 5.0),
        ("wendland_c4", 5.0),
        ("cubic_spline", 5.0),
        ("gaussian", 5.0),
        ("imq", 9.0),
    ],
)
def test_frequency_matches_the_continuum_relation_of_the_kernel(kernel, support, f0):
    measured, omega, _ = measured_frequency(kernel, support, f0)
    assert measured == pytest.approx(omega, rel=0.01)


@pytest.mark.parametrize("f0", [0.0, 0.1])
@pytest.mark.parametrize(
    "kernel", ["wendland_c2", "wendland_c4", "cubic_spline", "gaussian", "imq"]
)
def test_frequency_matches_the_lattice_relation(kernel, f0):
    measured, _, omega_lat = measured_frequency(kernel, 2.5, f0)
    assert measured == pytest.approx(omega_lat, rel=1e-3)


@pytest.mark.parametrize("f0", [0.0, 0.3])
@pytest.mark.parametrize("mode", [1, 3, 8])
def test_periodic_imq_waves_follow_its_dispersion_relation(mode, f0):
    # the paper's kernel, summed spectrally: omega^2 = f0^2 + c0 H k^2 What(k) with What =
    # 2 pi R exp(-c R k) / k, so omega^2 grows like k at long waves, not like k^2; the
    # lattice relation adds the aliasing of the reciprocal lattice. Measured: within 3.3e-5
    # to 4.1e-5 of the lattice relation (Verlet's own phase error at 200 steps a period,
    # (omega dt)^2 / 24 = 4.1e-5), 3.6e-5 to 1.6e-4 of the continuum one
    measured, omega, omega_lat = measured_frequency(
        "periodic_imq", 5.0, f0, mode=mode, evaluation="spectral", tolerance=1e-6
    )
    assert measured == pytest.approx(omega_lat, rel=1e-4)
    assert measured == pytest.approx(omega, rel=0.01)
    # not the truncated kernel's local relation c0 H k^2: a different physics
    k = 2 * math.pi * mode / core.hex_box(NX, NY, 1.0)[0]
    assert abs(measured / math.sqrt(f0 * f0 + k * k) - 1.0) > 0.05


def test_kernel_transform_is_one_at_zero_and_decays():
    kernel = core.make_kernel("wendland_c2", 1.0)
    w = stability.kernel_transform(kernel, [0.0, 1.0, 5.0])
    assert w[0] == pytest.approx(1.0, abs=1e-12)
    assert 1.0 > w[1] > w[2]

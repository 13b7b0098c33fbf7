"""Kelvin circulation (docs/model.md §4) of tracer loops, the rotation term, the
enstrophies and the quality measures."""

import math

import numpy as np
import pytest
import xarray as xr

from sphswe_cli import core
from sphswe_cli.core.loops import TracerLoop, Tracers, circulation
from tests.helpers import cli, make_scene, swirl


def tracer_run(npts, f0, steps=20):
    vel = swirl(0.2)
    model, state = make_scene(32, 32, f0=f0, vel=vel, kernel="wendland_c4", support=3.0)
    th = 2 * math.pi * np.arange(npts) / npts
    x = model.Lx / 2 + 6 * np.cos(th)
    y = model.Ly / 2 + 6 * np.sin(th)
    u, v = vel(x, y, model.Lx, model.Ly)
    loop = TracerLoop(x, y, u, v)  # no refinement: the point count is the resolution
    stepper = core.Stepper(model, state, dt=0.1, tracers=Tracers([loop], model.c0, f0))
    g0 = loop.circulation(f0)
    stepper.step(steps)
    g1 = loop.circulation(f0)
    return (g1[1] - g0[1]) / abs(g0[1]), (g1[0] - g0[0]) / abs(g0[0])


@pytest.mark.parametrize("f0", [0.0, 0.5])
def test_tracer_loop_circulation_converges_at_least_second_order(f0):
    counts = np.array([32, 64, 128])
    trap, left = zip(*(tracer_run(n, f0) for n in counts))
    trap = np.abs(trap)
    order = -np.polyfit(np.log(counts), np.log(trap), 1)[0]  # error ~ spacing^order
    assert order >= 2.0, (trap, order)
    assert trap[-1] < 1e-3
    # the paper's left sum converges, but only at first order
    left_order = -np.polyfit(np.log(counts), np.log(np.abs(left)), 1)[0]
    assert 0.5 < left_order < 2.0


def test_tracers_on_particles_follow_them_exactly():
    model, state = make_scene(16, 16, f0=0.7, vel=swirl(0.2), jitter=0.1)
    pos, vel = state.positions(), state.velocities()
    ids = np.arange(0, state.n, 17)
    loop = TracerLoop(pos[ids, 0], pos[ids, 1], vel[ids, 0], vel[ids, 1])
    core.Stepper(model, state, dt=0.1, tracers=Tracers([loop], model.c0, model.f0)).step(50)
    dx = loop.x - state.positions()[ids, 0]
    dx -= model.Lx * np.round(dx / model.Lx)
    assert np.max(np.abs(dx)) < 1e-12
    assert np.max(np.abs(loop.u - state.velocities()[ids, 0])) < 1e-12


def test_refinement_inserts_points_on_the_cubic_through_neighbours():
    th = 2 * math.pi * np.arange(16) / 16
    loop = TracerLoop(np.cos(th), np.sin(th), -np.sin(th), np.cos(th), refine_length=0.2)
    added = loop.refine()
    assert added == 16 and loop.n == 32
    r = np.hypot(loop.x, loop.y)
    assert np.max(np.abs(r - 1)) < 2e-3  # the cubic keeps new points near the circle
    g = circulation(loop.x, loop.y, loop.u, loop.v, 0.0)
    assert g[1] == pytest.approx(2 * math.pi, rel=1e-2)


ADJUSTMENT = """\
physics:
  f0: 3.0
particles:
  count: 10000
  masses: lattice
kernel:
  type: gaussian
  support: 4.0
  width: 1.3333333333333333
initial:
  preset: gaussian_bump
  params: {amplitude: 0.1, width: 0.1}
time:
  steps: 300
output:
  every_steps: 100
loops:
  - kind: tracer
    name: ring
    radius: 0.1
    refine_length: 0.25
"""


def test_rotating_kelvin_gamma_conserved_and_relative_circulation_follows_area(tmp_path):
    path = tmp_path / "adjust.yaml"
    path.write_text(ADJUSTMENT)
    assert cli("run", path, "-o", tmp_path / "RUN", "-q").exit_code == 0
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        gamma = ds["circulation_trapezoid"].values[:, 0]
        rel = ds["relative_circulation"].values[:, 0]
        area = ds["loop_area"].values[:, 0]
        npts = ds["loop_npoints"].values[:, 0]
    f0 = 3.0
    d_area = area - area[0]
    d_rel = rel - rel[0]
    assert np.max(np.abs(d_area)) / area[0] > 0.05  # the enclosed area really changes (9.5%)
    # Gamma, rotation term included, is conserved up to the loop's resolution: its change
    # (1.1e-4) is 1.2% of the relative circulation's (8.9e-3); 0.3% with refine_length 0.12
    assert np.max(np.abs(gamma - gamma[0])) < 0.02 * np.max(np.abs(d_rel))
    assert np.max(np.abs(gamma - gamma[0])) / abs(gamma[0]) < 2e-3
    # Kelvin: the relative circulation changes by -f0 times the change of area
    assert np.max(np.abs(d_rel + f0 * d_area)) < 0.05 * np.max(np.abs(d_rel))
    assert npts[-1] > npts[0]  # refinement kept the stretched loop resolved


def test_enstrophies_constant_and_quality_vanishes_for_uniform_flow(tmp_path):
    path = tmp_path / "uniform.yaml"
    path.write_text(
        "particles:\n  count: 900\ninitial:\n  preset: null\n  depth: '1'\n"
        "  u: '0.3'\n  v: '-0.1'\ntime:\n  steps: 40\ndiagnostics:\n"
        "  quality: true\n  every_steps: 10\n"
    )
    assert cli("run", path, "-o", tmp_path / "RUN", "-q").exit_code == 0
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        # zero to the sums' accuracy: the default's spectral sums are accurate to
        # kernel.tolerance (1e-8 of the mean depth), not to round-off (measured 6.5e-11)
        assert np.max(np.abs(ds["u_U_rms_rel"].values)) < 1e-9
        assert np.max(np.abs(ds["hq_rms_rel"].values)) < 1e-9  # hq = 0, curl u of the sums


def test_enstrophies_are_constant_to_round_off(tmp_path):
    path = tmp_path / "e.yaml"
    path.write_text(
        "particles:\n  count: 900\n  jitter: 0.2\ninitial:\n  preset: "
        "random_balanced\ntime:\n  steps: 200\n"
    )
    assert cli("run", path, "-o", tmp_path / "RUN", "-q").exit_code == 0
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        for key in ("enstrophy_q", "enstrophy_q2"):
            q = ds[key].values
            assert np.max(np.abs(q / q[0] - 1)) < 1e-13


# the figures at t = 0 for the smooth presets (scenario files: 4096 particles, Wendland C2
# with support 2.5 mean spacings, lattice masses), measured when written; bounds a little above
C2_LATTICE = (
    "--set",
    "kernel.type=wendland_c2",
    "--set",
    "kernel.support=2.5",
    "--set",
    "particles.masses=lattice",
)
T0_FIGURES = {
    "inertia_gravity_wave": (0.0021, 1.7),  # hq relative to a vorticity of f0 A / H = 0.01
    "balanced_vortex": (0.017, 0.031),
    "shear_layer": (0.0074, 0.025),
    "random_balanced": (0.011, 0.032),
}


@pytest.mark.parametrize("preset", sorted(T0_FIGURES))
def test_quality_is_small_at_t0_for_the_smooth_presets(tmp_path, preset):
    from pathlib import Path

    scen = Path(__file__).resolve().parents[2] / "experiments" / f"{preset}.yaml"
    assert (
        cli(
            "run",
            scen,
            "-o",
            tmp_path / "RUN",
            "-q",
            "--set",
            "diagnostics.quality=true",
            "--set",
            "time.steps=1",
            *C2_LATTICE,
        ).exit_code
        == 0
    )
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        uU, hq = float(ds["u_U_rms_rel"].values[0]), float(ds["hq_rms_rel"].values[0])
    bound_uU, bound_hq = T0_FIGURES[preset]
    assert uU < 1.2 * bound_uU and hq < 1.2 * bound_hq, (uU, hq)


def test_quality_measures_grow_in_a_shear_flow(tmp_path):
    from pathlib import Path

    scen = Path(__file__).resolve().parents[2] / "experiments" / "shear_layer.yaml"
    assert (
        cli(
            "run",
            scen,
            "-o",
            tmp_path / "RUN",
            "-q",
            "--set",
            "diagnostics.quality=true",
            "--set",
            "time.steps=600",
            "--set",
            "initial.params.U=0.3",
            *C2_LATTICE,
        ).exit_code
        == 0
    )
    with xr.open_dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        uU, hq = ds["u_U_rms_rel"].values, ds["hq_rms_rel"].values
    assert uU[-1] > 5 * uU[0] and hq[-1] > 5 * hq[0]


def test_lattice_ripple_figures_and_the_warning(tmp_path):
    from sphswe_cli.initial import lattice_ripple

    c2 = lattice_ripple(core.make_kernel("wendland_c2", 2.5), "hex", 1.0)
    g4 = lattice_ripple(core.make_kernel("gaussian", 4.0, width=4 / 3), "hex", 1.0)
    assert 0.03 < c2 < 0.06 and g4 < 3e-4  # docs/analyze.md's figures (4.5e-2, 1.2e-4)
    path = tmp_path / "t.yaml"
    path.write_text("particles:\n  count: 400\nloops:\n  - kind: tracer\n")
    res = cli("validate", path, "--set", "kernel.type=wendland_c2", "--set", "kernel.support=2.5")
    assert (
        res.exit_code == 0
        and "warning: tracer loops feel the kernel's lattice ripple" in res.stderr
    )
    quiet = cli("validate", path, "--set", "kernel.type=gaussian", "--set", "kernel.support=4")
    assert "warning" not in quiet.stderr


@pytest.mark.parametrize(
    "kernel,support", [("gaussian", 4.0), ("wendland_c4", 5.0), ("wendland_c2", 2.5)]
)
def test_particle_chain_circulation_follows_the_lattice_shear_branch(kernel, support):
    """Why a particle chain is not a Kelvin loop: under (3.6), on an unperturbed lattice and
    a near-linear flow, its circulation decays as ``cos(omega_T t)``, with ``omega_T`` the
    transverse (shear) branch of the lattice's dynamical matrix: a spurious shear elasticity
    of the particle arrangement, zero in the continuum. (Measured/predicted drop over t = 40:
    3.1%/2.5%, 0.65%/0.52%, 58%/46% for the three kernels.)"""
    from sphswe_cli.core import stability
    from sphswe_cli.core.loops import ParticleChains
    from sphswe_cli.loopbuild import curve, nearest_chain
    from sphswe_cli.scenario.schema import Loop

    model, state = make_scene(48, 48, vel=swirl(0.01), kernel=kernel, support=support)
    x, y = curve(Loop(radius=12.0, center=[model.Lx / 2, model.Ly / 2]), model.Lx, model.Ly, 400)
    pos = state.positions()
    ids, nx, ny = nearest_chain(x, y, pos[:, 0], pos[:, 1], model.Lx, model.Ly)
    chains = ParticleChains([ids], state, model.Lx, model.Ly, [(nx, ny)])
    g0 = chains.circulation(0, state, 0.0)[1]
    core.Stepper(model, state, dt=0.2, chains=chains).step(200)
    drop = 1.0 - chains.circulation(0, state, 0.0)[1] / g0
    a1, a2 = core.lattice_vectors("hex", model.Lx, model.Ly, 48, 48)
    k = 2 * math.pi / model.Lx
    _, slow = stability.omega_lattice(model.kernel, a1, a2, [[k, 0.0]], model.area / state.n, 0.0)
    predicted = 1.0 - math.cos(slow[0] * 40.0)
    assert drop == pytest.approx(predicted, rel=0.35), (drop, predicted)

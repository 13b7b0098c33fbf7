"""The error predicted before a run (sphswe_cli/predict.py), against independent numbers."""

import math

import numpy as np
import pytest

from sphswe_cli import core, predict
from sphswe_cli.plan import make_plan
from sphswe_cli.scenario.resolve import resolve

BASE = {
    "domain": {"Lx": 1.0, "Ly": 1.0},
    "physics": {"c0": 1.0, "f0": 0.0},
    "particles": {"count": 4096},
    "time": {"steps": 20, "t_end": None},
    "output": {"trajectories": False, "grid": False},
}


def plan_of(extra):
    data = {k: dict(v) for k, v in BASE.items()}
    for key, value in extra.items():
        if "." not in key:
            data[key] = value
            continue
        section, name = key.split(".", 1)
        data.setdefault(section, {})[name] = value
    sc, params = resolve(data)
    return make_plan(sc, params)


def terms(plan):
    return plan.accuracy.predicted_error["depth"]["terms"]


def test_every_term_is_named_for_depth_and_velocity():
    p = plan_of({"initial.preset": "balanced_vortex", "physics.f0": 6.0})
    p = p.accuracy.predicted_error
    for field in ("depth", "velocity"):
        assert set(p[field]["terms"]) == set(predict.TERMS)
        total = math.sqrt(sum(v * v for v in p[field]["terms"].values()))
        assert p[field]["total"] == pytest.approx(total)


def test_kernel_term_is_the_smoothing_of_one_mode_with_lattice_masses():
    # one Fourier mode: the SPH depth is the mode times What(k), so the bias is 1 - What(k)
    plan = plan_of(
        {
            "initial.depth": "1 + 0.01*cos(2*pi*4*x)",
            "particles.masses": "lattice",
            "kernel.type": "periodic_gaussian",
            "kernel.order": 2,
        }
    )
    kernel = core.make_kernel(plan.kernel, plan.support, **plan.kernel_params)
    w = float(np.real(core.spectral.transform(kernel, np.array([2 * math.pi * 4]))[0]))
    assert terms(plan)["kernel"] == pytest.approx(1.0 - w, rel=1e-6)
    # interpolated masses give the SPH depth the initial one: no bias at rest
    interp = plan_of(
        {
            "initial.depth": "1 + 0.01*cos(2*pi*4*x)",
            "particles.masses": "interpolate",
            "kernel.type": "periodic_gaussian",
            "kernel.order": 2,
        }
    )
    assert terms(interp)["kernel"] < 1e-10


def test_time_term_falls_as_the_compositions_order():
    wave = {"initial.depth": "1 + 0.001*cos(2*pi*x)", "time.steps": None, "time.t_end": 1.0}
    verlet = [
        terms(plan_of({**wave, "time.scheme": "verlet", "time.dt": dt}))["time"]
        for dt in (0.01, 0.005)
    ]
    bm4 = [
        terms(plan_of({**wave, "time.scheme": "blanes_moan4", "time.dt": dt}))["time"]
        for dt in (0.01, 0.005)
    ]
    assert verlet[0] / verlet[1] == pytest.approx(4.0, rel=0.1)  # second order
    assert bm4[0] / bm4[1] == pytest.approx(16.0, rel=0.15)  # fourth order
    assert bm4[0] < verlet[0] / 100


def test_a_steady_vortex_excites_no_waves():
    # gradient-wind balance is steady to all orders: no dispersion or time error
    sc, params = resolve(
        {
            "particles": {"count": 4096, "masses": "interpolate"},
            "physics": {"f0": 6.0},
            "initial": {"preset": "balanced_vortex", "params": {"balance": "gradient_wind"}},
            "time": {"steps": 20, "t_end": None},
        }
    )
    t = terms(make_plan(sc, params))
    assert t["dispersion"] < 1e-8 and t["time"] < 1e-8 and t["kernel"] < 1e-8


def test_disorder_follows_the_ripple_and_the_strain():
    vortex = {"initial.preset": "balanced_vortex", "physics.f0": 6.0}
    narrow = terms(plan_of({**vortex, "kernel.type": "wendland_c2", "kernel.support": 2.5}))
    wide = terms(plan_of({**vortex, "kernel.type": "wendland_c4", "kernel.support": 6}))
    assert narrow["disorder"] > 10 * wide["disorder"]
    # a flow that hardly moves the particles samples no ripple
    still = terms(
        plan_of(
            {
                "initial.depth": "1 + 1e-5*cos(2*pi*x)",
                "kernel.type": "wendland_c2",
                "kernel.support": 2.5,
            }
        )
    )
    assert still["disorder"] < 1e-3


def test_alias_ripple_matches_the_measured_ripple_of_a_direct_kernel():
    from sphswe_cli import initial

    nx, ny = initial.lattice_shape("hex", 1.0, 1.0, 4096, None)
    spacing = core.mean_spacing(nx * ny, 1.0, 1.0)
    kernel = core.make_kernel("wendland_c4", 5 * spacing)
    a1, a2 = core.lattice_vectors("hex", 1.0, 1.0, nx, ny)
    measured, _ = initial.lattice_depth_ripple(kernel, "hex", spacing)
    assert predict.alias_ripple(kernel, a1, a2) == pytest.approx(measured, rel=0.5)


def _summed_ripple(kernel, a1, a2, images=14, samples=600):
    """The depth ripple of the lattice ``a1``, ``a2`` at uniform depth, summed in real
    space at random points of a cell (no Poisson summation)."""
    i, j = np.meshgrid(np.arange(-images, images + 1), np.arange(-images, images + 1))
    sites = i.reshape(-1, 1) * a1 + j.reshape(-1, 1) * a2
    cell = abs(a1[0] * a2[1] - a1[1] * a2[0])
    u = np.random.default_rng(1).uniform(0.0, 1.0, (samples, 2))
    x = u[:, :1] * a1 + u[:, 1:] * a2
    r = np.hypot(x[:, None, 0] - sites[None, :, 0], x[:, None, 1] - sites[None, :, 1])
    depth = cell * kernel.value(r).sum(axis=1)
    return float(np.ptp(depth) / np.mean(depth))


def test_a_sheared_lattice_ripples_as_its_real_space_sum_says():
    a1, a2 = np.array([1.0, 0.0]), np.array([0.5, math.sqrt(3.0) / 2.0])
    narrow = core.make_kernel("gaussian", 4.0, width=1.0)
    wide = core.make_kernel("wendland_c4", 5.0)
    c, s = math.cos(0.7), math.sin(0.7)
    R = np.array([[c, -s], [s, c]])
    F = R @ np.array([[1.0, 0.38], [0.0, 1.0]]) @ R.T  # a strain of 0.27
    for kernel in (narrow, wide):
        for b1, b2 in ((a1, a2), (F @ a1, F @ a2)):
            summed = _summed_ripple(kernel, b1, b2)
            assert predict.alias_ripple(kernel, b1, b2) == pytest.approx(summed, rel=0.5)
    # the narrow Gaussian ripples far more on the strained lattice; the wide C4 hardly
    rest = predict.alias_ripple(narrow, a1, a2)
    assert predict.strained_ripple(narrow, a1, a2, 0.27) > 10 * rest
    assert predict.strained_ripple(wide, a1, a2, 0.27) < 2 * predict.alias_ripple(wide, a1, a2)
    assert predict.strained_ripple(narrow, a1, a2, 0.0) == rest
    # a hexagonal lattice sheared along its rows by 2/sqrt(3) spacings is itself
    whole = np.array([[1.0, 2.0 / math.sqrt(3.0)], [0.0, 1.0]])
    assert predict.alias_ripple(narrow, whole @ a1, whole @ a2) == pytest.approx(rest, rel=1e-3)
    # past a shear of SHEAR_MAX the particles have rearranged: the ripple is held there
    # (and the wave numbers it is summed at stay bounded, however far the flow strains)
    held = predict.strained_ripple(narrow, a1, a2, predict.SHEAR_MAX / math.sqrt(2.0))
    assert predict.strained_ripple(narrow, a1, a2, 1e3) == held
    assert held != predict.strained_ripple(narrow, a1, a2, 0.5 * predict.SHEAR_MAX)


def test_float32_and_sums_floors():
    base = {"initial.depth": "1 + 0.01*cos(2*pi*x)"}
    t64, t32 = terms(plan_of(base)), terms(plan_of({**base, "precision": "float32"}))
    assert t64["float32"] == 0.0 and t32["float32"] > 1e-6
    spectral = terms(plan_of({**base, "kernel.tolerance": 1e-4}))
    assert spectral["sums"] > 100 * terms(plan_of({**base, "kernel.tolerance": 1e-8}))["sums"]


def test_no_prediction_without_an_anomaly_to_be_relative_to():
    assert (
        plan_of({"initial.depth": 1.0, "initial.u": "0.01*sin(2*pi*y)"}).accuracy.predicted_error
        is None
    )
    at_rest = plan_of({"initial.depth": "1 + 0.01*cos(2*pi*x)"}).accuracy.predicted_error
    assert at_rest["depth"]["total"] > 0 and at_rest["velocity"] is None


def test_a_remesh_resets_the_mixing_and_smooths_by_its_masses():
    # the random balanced flow mixes its particles within 2 time units (index about 0.9)
    flow = {
        "initial.preset": "random_balanced",
        "physics.f0": 1.0,
        "time.steps": None,
        "time.t_end": 2.0,
        "kernel.type": "periodic_gaussian",
        "kernel.order": 2,
    }
    plain = plan_of(flow).accuracy.predicted_error
    assert plain["mixing"] > predict.MIXING_CAVEAT and plain["caveats"]
    assert plain["depth"]["terms"]["remesh"] == 0.0
    by = {}
    for masses in ("lattice", "corrected", "interpolate"):
        plan = plan_of({**flow, "remesh.every_time": 0.25, "remesh.masses": masses})
        by[masses] = plan.accuracy.predicted_error
        # the particles are put back on the lattice: what mixes them is a remesh interval
        dt = plan.dt * plan.remesh_every
        assert by[masses]["mixing"] == pytest.approx(
            plain["mixing"] * dt / (plan.dt * plan.steps), rel=0.05
        )
        assert not by[masses]["caveats"]
    # lattice masses smooth the depth by 1 - What per remesh, corrected ones by its square
    lattice, corrected = (by[m]["depth"]["terms"]["remesh"] for m in ("lattice", "corrected"))
    assert lattice > 10 * corrected > 0
    assert by["interpolate"]["depth"]["terms"]["remesh"] == 0.0
    # more remeshes, more smoothing
    often = plan_of({**flow, "remesh.every_time": 0.125, "remesh.masses": "lattice"})
    assert terms(often)["remesh"] == pytest.approx(2 * lattice, rel=0.2)


WAVE = {
    "initial.preset": "inertia_gravity_wave",
    "initial.params": {"amplitude": 1e-5},
    "physics.f0": 1.0,
    "time.steps": None,
    "time.t_end": 1.0,
    "time.scheme": "verlet",
    "particles.count": 16384,
}


def test_dispersion_is_the_lattices_own_and_a_linear_wave_samples_no_ripple():
    c4 = plan_of({**WAVE, "kernel.type": "wendland_c4", "kernel.support": 5})
    kernel = core.make_kernel(c4.kernel, c4.support, **c4.kernel_params)
    k = 2 * math.pi
    a1, a2 = core.lattice_vectors("hex", 1.0, 1.0, *c4.lattice_shape)
    cell = abs(a1[0] * a2[1] - a1[1] * a2[0])
    D = core.dynamical_matrix(kernel, a1, a2, np.array([[k, 0.0]]), cell)[0]
    exact = math.sqrt(1.0 + k * k)
    lattice = abs(math.sqrt(1.0 + D[0, 0]) - exact)
    w = float(np.real(core.spectral.transform(kernel, np.array([k]))[0]))
    continuum = abs(math.sqrt(1.0 + k * k * w) - exact)
    # the C4's aliasing cancels most of its bias at this count: the measured error at t = 1
    # is 0.0010 (make tradeoff), the lattice's phase error 0.0018, the continuum's 0.0049
    assert lattice < 0.5 * continuum
    t = terms(c4)
    T = c4.dt * c4.steps
    # (a travelling wave of the continuum's polarisation: about its phase error)
    assert 0.5 * lattice * T < t["dispersion"] < 1.5 * lattice * T
    # the wave carries its lattice without deforming it (a strain of 1e-5): no disorder
    assert t["disorder"] < 0.1 * t["dispersion"]

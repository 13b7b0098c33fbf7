"""Initial states composed from parts: named constants, presets superposed as anomalies,
and a velocity balanced to the depth spectrally (geostrophic or gradient wind)."""

import math
import pathlib

import numpy as np
import pytest
import yaml

from sphswe_cli import balance, initial
from sphswe_cli.build import build
from sphswe_cli.errors import InputError
from sphswe_cli.plan import make_plan
from sphswe_cli.presets._common import curl
from sphswe_cli.scenario.resolve import resolve

DIPOLE = pathlib.Path(__file__).resolve().parents[2] / "experiments" / "dipole.yaml"

#: the same dipole written out by hand: the two Gaussians of balanced_vortex (radius 0.1
#: of the box, wrapped to the nearest image with mod) in the depth expression
LONG_HAND = {
    "depth": "1 - 0.03*exp(-((mod(x - 0.38 + 0.5, 1) - 0.5)**2 + (mod(y - 0.5 + 0.5, 1) "
    "- 0.5)**2)/0.1**2) + 0.03*exp(-((mod(x - 0.62 + 0.5, 1) - 0.5)**2 + "
    "(mod(y - 0.5 + 0.5, 1) - 0.5)**2)/0.1**2)",
}


def _scene(data):
    sc, params = resolve(data)
    return build(make_plan(sc, params), sc, params).state


def _short_run(data):
    """The dipole without its run keys (the particles are what is compared)."""
    return {k: v for k, v in data.items() if k not in ("time", "output", "loops")} | {
        "time": {"steps": 2}
    }


def test_the_dipole_is_short_and_equals_its_long_hand_form():
    text = DIPOLE.read_text()
    assert len(text.splitlines()) <= 15
    data = yaml.safe_load(text)
    assert set(data["initial"]) == {"constants", "superpose", "balance"}
    short = _short_run(data)
    long = {**short, "initial": {"preset": None, **LONG_HAND, "balance": "gradient_wind"}}
    a, b = _scene(short), _scene(long)
    for name in ("x", "y", "u", "v", "mass", "pv"):
        va, vb = getattr(a, name), getattr(b, name)
        scale = max(float(np.max(np.abs(vb))), 1e-300)
        assert np.max(np.abs(va - vb)) <= 1e-12 * scale, name
    assert np.max(np.hypot(a.u, a.v)) > 0.03  # a flow, not rest


@pytest.mark.parametrize(
    "f0, amplitude, radius",
    [(6.0, 0.03, 0.1), (6.0, -0.03, 0.1), (2.0, -0.1, 0.1), (-4.0, 0.01, 0.08)],
)
def test_the_gradient_wind_balance_of_a_round_vortex_is_the_presets_exact_one(
    f0, amplitude, radius
):
    # the nonlinear balance equation is the divergence of v^2/r + f0 v = c0 h_r: for a
    # round vortex it has the preset's closed-form gradient wind as its solution
    p = {"amplitude": amplitude, "radius": radius, "balance": "gradient_wind"}
    exact, pe = resolve(
        {"physics": {"f0": f0}, "initial": {"preset": "balanced_vortex", "params": p}}
    )
    spec, ps = resolve(
        {
            "physics": {"f0": f0},
            "initial": {"preset": "balanced_vortex", "params": p, "balance": "gradient_wind"},
        }
    )
    _, ve = initial.initial_fields(exact, pe)
    _, vs = initial.initial_fields(spec, ps)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 1, 3000), rng.uniform(0, 1, 3000)
    (ue, we), (us, ws) = ve(x, y), vs(x, y)
    speed = float(np.max(np.hypot(ue, we)))
    assert np.max(np.hypot(us - ue, ws - we)) < 1e-8 * speed  # the grid's tail, 1e-10
    # its curl is the series' own, against the preset's by central differences (1e-8)
    ze, zs = curl(ve, x, y, 1e-5), vs.curl(x, y)
    assert np.max(np.abs(zs - ze)) < 1e-7 * np.max(np.abs(ze))


def test_geostrophic_balance_is_the_closed_form_one():
    sc, _ = resolve(
        {
            "physics": {"f0": 2.0, "c0": 3.0},
            "initial": {
                "preset": None,
                "depth": "1 + 0.05*sin(2*pi*x)*cos(4*pi*y) + 0.02*cos(2*pi*y)",
                "balance": "geostrophic",
            },
        }
    )
    _, vel = initial.initial_fields(sc, None)
    rng = np.random.default_rng(4)
    x, y = rng.uniform(0, 1, 500), rng.uniform(0, 1, 500)
    u, v = vel(x, y)
    g = 3.0 / 2.0
    hx = 0.05 * 2 * np.pi * np.cos(2 * np.pi * x) * np.cos(4 * np.pi * y)
    hy = -0.05 * 4 * np.pi * np.sin(2 * np.pi * x) * np.sin(
        4 * np.pi * y
    ) - 0.02 * 2 * np.pi * np.sin(2 * np.pi * y)
    assert np.max(np.abs(u + g * hy)) < 1e-12 and np.max(np.abs(v - g * hx)) < 1e-12


def test_superposed_presets_add_their_anomalies_and_velocities():
    one = {
        "preset": "balanced_vortex",
        "params": {"amplitude": -0.04, "x0": 0.3, "balance": "geostrophic"},
    }
    two = {"preset": "gaussian_bump", "params": {"amplitude": 0.02, "x0": 0.7, "H": 3.0}}
    sc, params = resolve(
        {"physics": {"f0": 3.0}, "initial": {"params": {"H": 2.0}, "superpose": [one, two]}}
    )
    depth, vel = initial.initial_fields(sc, params)
    parts = []
    for item in (one, two):
        s, p = resolve({"physics": {"f0": 3.0}, "initial": item})
        parts.append(initial.initial_fields(s, p))
    x, y = np.linspace(0, 1, 50), np.linspace(0, 1, 50)[::-1]
    want = 2.0 + (parts[0][0](x, y) - 1.0) + (parts[1][0](x, y) - 3.0)
    assert np.allclose(depth(x, y), want, rtol=0, atol=1e-15)
    u, v = vel(x, y)
    (u1, v1), (u2, v2) = parts[0][1](x, y), parts[1][1](x, y)
    assert np.allclose(u, u1 + u2, atol=1e-15) and np.allclose(v, v1 + v2, atol=1e-15)


def test_constants_are_evaluated_in_order_and_used_by_params_and_expressions():
    sc, _ = resolve(
        {
            "initial": {
                "preset": None,
                "constants": {"A": 0.1, "B": "2*A + Lx", "n": 3},
                "depth": "1 + A*cos(n*2*pi*x/Lx) + 0*B",
            }
        }
    )
    depth, _ = initial.initial_fields(sc, None)
    assert depth(np.array([0.0]), np.array([0.0]))[0] == pytest.approx(1.1, abs=1e-15)
    sc, params = resolve(
        {
            "initial": {
                "preset": "gaussian_bump",
                "constants": {"a": 0.01},
                "params": {"amplitude": "3*a", "x0": "1/4"},
            }
        }
    )
    assert params.amplitude == pytest.approx(0.03) and params.x0 == 0.25


@pytest.mark.parametrize(
    "initial_keys, words",
    [
        ({"constants": {"x": 1.0}}, ["initial.constants", "'x' is taken"]),
        ({"constants": {"A": "B + 1"}}, ["initial.constants.A", "unknown name 'B'"]),
        ({"constants": {"A": "y"}}, ["initial.constants.A", "unknown name 'y'"]),
        ({"constants": {"2a": 1.0}}, ["'2a' is not a name"]),
        ({"params": {"amplitude": "nope"}}, ["initial.params.amplitude", "unknown name"]),
        (
            {"params": {"mode_x": "1.5"}, "preset": "inertia_gravity_wave"},
            ["initial.params.mode_x", "not a whole number"],
        ),
        (
            {"superpose": [{"preset": "balanced_vortx"}]},
            ["initial.superpose[0].preset", "did you mean 'balanced_vortex'"],
        ),
        (
            {"superpose": [{"preset": "gaussian_bump", "params": {"radios": 1}}]},
            ["initial.superpose[0].params.radios"],
        ),
        (
            {"preset": None, "depth": "1", "u": "0", "balance": "geostrophic"},
            ["initial.balance", "initial.u cannot be given"],
        ),
    ],
)
def test_bad_composition_keys_are_named(initial_keys, words):
    data = {"physics": {"f0": 1.0}, "initial": {"preset": "gaussian_bump", **initial_keys}}
    with pytest.raises(InputError) as err:
        sc, params = resolve(data)
        initial.initial_fields(sc, params)
    for w in words:
        assert w in str(err.value), str(err.value)


@pytest.mark.parametrize(
    "f0, depth, words",
    [
        (0.0, "1 + 0.01*cos(2*pi*x)", ["physics.f0 != 0"]),
        # a high beyond f0^2 = 8 c0 A / R^2 (here 40 > 36) has no gradient-wind balance
        (6.0, "1 + 0.05*exp(-((x-0.5)**2 + (y-0.5)**2)/0.01)", ["on a high", "-4"]),
        # a depth with a step at the box's edge cannot be balanced spectrally
        (1.0, "1 + 0.01*x", ["not smooth enough", "write it periodic"]),
    ],
)
def test_a_depth_without_a_balance_is_refused_with_the_reason(f0, depth, words):
    sc, _ = resolve(
        {
            "physics": {"f0": f0},
            "initial": {"preset": None, "depth": depth, "balance": "gradient_wind"},
        }
    )
    with pytest.raises(InputError) as err:
        initial.initial_fields(sc, None)
    msg = str(err.value)
    assert msg.startswith("initial.balance") and all(w in msg for w in words), msg


def test_the_balance_keeps_a_band_that_holds_the_series():
    # a smooth field needs few modes: the evaluation's rounding floor stays low
    vel = balance.balanced_velocity(
        lambda x, y: 1 + 0.01 * np.cos(2 * math.pi * x), "geostrophic", 1.0, 1.0, 1.0, 1.0
    )
    assert vel.grid == (128, 128) and max(vel._half) <= 3
    u, v = vel(np.array([0.25]), np.array([0.0]))
    assert v[0] == pytest.approx(-0.01 * 2 * math.pi, rel=1e-13) and abs(u[0]) < 1e-16


def test_a_composed_state_has_no_analytic_reference():
    from sphswe_cli.solution_error import analytic_solution

    for extra in (
        {"balance": "geostrophic"},
        {"superpose": [{"preset": "gaussian_bump", "params": {}}]},
    ):
        sc, _ = resolve({"physics": {"f0": 1.0}, "initial": {"preset": "balanced_vortex", **extra}})
        with pytest.raises(InputError, match="whose exact solution is not the preset's"):
            analytic_solution(sc.model_dump())

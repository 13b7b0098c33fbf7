"""Every preset's masses and PV labels (docs/model.md §6).

* total mass = integral of the preset's depth field: to 1e-8 relative for ``lattice``
  masses (the lattice is a quadrature rule of the periodic field), exactly for ``equal``;
  for ``interpolate`` the SPH depth equals h0 at every particle to 1e-8;
* masses positive;
* PV labels ``q_k = (zeta0 + f0)/h(X_k)`` against the analytic PV ``(zeta + f0)/h0`` with the
  vorticity written out by hand below: the SPH depth h(X_k) differs from h0 by the lattice
  sum error of the kernel (1.2% for Wendland C2 at 2.5 spacings), so ``lattice`` masses match
  to 2%, and ``interpolate`` masses, where h(X_k) = h0(X_k), to 1e-7.
"""

import math

import numpy as np
import pytest

from sphswe_cli.build import build
from sphswe_cli.initial import box_integral
from sphswe_cli.plan import make_plan
from sphswe_cli.presets import PRESETS
from sphswe_cli.presets._common import offset
from sphswe_cli.scenario.resolve import resolve


def analytic_vorticity(name, sc, p, x, y):
    Lx, Ly, c0, f0 = sc.domain.Lx, sc.domain.Ly, sc.physics.c0, sc.physics.f0
    if name in ("rest", "gaussian_bump"):
        return np.zeros_like(x)
    if name == "inertia_gravity_wave":
        k = 2 * math.pi * p["mode_x"] / Lx  # mode_y = 0 in this test
        return f0 * p["amplitude"] / (p["H"] * k) * k * np.cos(k * x)
    if name == "balanced_vortex":
        R = p["radius"] * min(Lx, Ly)
        dx, dy = offset(x, y, p["x0"] * Lx, p["y0"] * Ly, Lx, Ly)
        r2 = dx**2 + dy**2
        g = np.exp(-r2 / R**2)
        s = -2 * c0 * p["amplitude"] * g / R**2  # c0 h_r / r
        om = 0.5 * (-f0 + np.sqrt(f0**2 + 4 * s))  # v / r, gradient wind
        dom_dr2 = (1.0 / np.sqrt(f0**2 + 4 * s)) * (-s / R**2)  # d(omega)/d(r^2)
        return 2 * om + 2 * r2 * dom_dr2  # (1/r) d(r^2 omega)/dr
    if name == "shear_layer":
        from sphswe_cli.presets.shear_layer import _images

        d = p["thickness"] * Ly
        return sum(
            -p["U"]
            / d
            * (np.cosh((y - s - Ly / 4) / d) ** -2 - np.cosh((y - s - 3 * Ly / 4) / d) ** -2)
            for s in _images(d, Ly)
        )
    raise KeyError(name)


CASES = {
    "rest": {},
    "gaussian_bump": {},
    "inertia_gravity_wave": {"amplitude": 0.05},
    "balanced_vortex": {},
    "shear_layer": {"perturbation": 0.0},
    "random_balanced": {},
}


@pytest.mark.parametrize("masses", ["lattice", "equal", "interpolate"])
@pytest.mark.parametrize("name", list(CASES))
def test_preset_masses_and_pv(name, masses):
    data = {
        "initial": {"preset": name, "params": CASES[name]},
        "particles": {
            "count": 2500,
            "masses": masses,
            "placement": "equal_mass" if masses == "equal" else "lattice",
        },
    }
    if masses == "interpolate":
        # interpolation needs a well-conditioned kernel matrix: the Gaussian of order 2 (the
        # default kernel's is 2e-15; its masses are lattice masses, test_experiments)
        data["kernel"] = {"type": "gaussian"}
    sc, params = resolve(data)
    prep = build(make_plan(sc, params), sc, params)
    ini, st = prep.initial, prep.state
    depth, velocity = PRESETS[name].fields(params, sc)
    total = box_integral(depth, sc.domain.Lx, sc.domain.Ly, n=1024)
    assert np.all(st.mass > 0)
    if masses == "lattice":
        assert st.mass.sum() == pytest.approx(total, rel=1e-8)
    elif masses == "equal":
        assert st.mass.sum() == pytest.approx(total, rel=1e-10)
        assert np.ptp(st.mass) == 0.0
    else:
        assert np.max(np.abs(ini.sph_depth / ini.depth0 - 1)) < 1e-8
    if name == "random_balanced":
        return  # covered by the finite-difference check below
    h0 = depth(st.x, st.y)
    q_exact = (analytic_vorticity(name, sc, sc.initial.params, st.x, st.y) + sc.physics.f0) / h0
    scale = np.max(np.abs(q_exact)) if np.max(np.abs(q_exact)) > 0 else 1.0
    err = np.max(np.abs(st.pv - q_exact)) / scale
    if masses == "interpolate":
        assert err < 1e-7, err
    else:
        assert err < 0.02, err
    if masses == "lattice":
        # the stated reason: the SPH depth's lattice-sum error
        assert np.max(np.abs(ini.sph_depth / h0 - 1)) < 0.02


def test_random_balanced_is_geostrophic_and_nondivergent():
    sc, params = resolve({"initial": {"preset": "random_balanced"}})
    depth, velocity = PRESETS["random_balanced"].fields(params, sc)
    x, y = np.random.default_rng(1).uniform(0, 1, (2, 200))
    e = 1e-5
    u, v = velocity(x, y)
    hx = (depth(x + e, y) - depth(x - e, y)) / (2 * e)
    hy = (depth(x, y + e) - depth(x, y - e)) / (2 * e)
    f0, c0 = sc.physics.f0, sc.physics.c0
    # f0 u_perp = -c0 grad h  <=>  f0 (-v, u) = -c0 (hx, hy)
    assert np.allclose(f0 * v, c0 * hx, atol=1e-8) and np.allclose(-f0 * u, c0 * hy, atol=1e-8)
    div = (
        (velocity(x + e, y)[0] - velocity(x - e, y)[0])
        + (velocity(x, y + e)[1] - velocity(x, y - e)[1])
    ) / (2 * e)
    assert np.max(np.abs(div)) < 1e-8
    speed = np.sqrt(np.mean(u**2 + v**2))
    assert speed == pytest.approx(params.rms_speed, rel=0.3)


def test_gradient_wind_vortex_is_a_steady_state_of_the_continuum():
    sc, params = resolve({"initial": {"preset": "balanced_vortex"}})
    depth, velocity = PRESETS["balanced_vortex"].fields(params, sc)
    r = np.linspace(0.01, 0.3, 50)
    x, y = 0.5 + r, 0.5 + 0 * r
    _, v = velocity(x, y)
    e = 1e-6
    hr = (depth(x + e, y) - depth(x - e, y)) / (2 * e)
    assert np.allclose(v**2 / r + sc.physics.f0 * v, sc.physics.c0 * hr, atol=1e-9)


def test_alternating_masses_keep_the_depth_and_the_total():
    sc, params = resolve(
        {
            "initial": {"preset": "rest", "params": {"H": 2.5}},
            "particles": {"count": 2304, "masses": "alternating", "mass_ratio": 4.0},
            "kernel": {"type": "wendland_c4", "support": 7.0},
        }
    )
    prep = build(make_plan(sc, params), sc, params)
    st, ini = prep.state, prep.initial
    assert st.mass.max() / st.mass.min() == pytest.approx(4.0, rel=1e-12)
    assert st.mass.sum() == pytest.approx(2.5 * sc.domain.Lx * sc.domain.Ly, rel=1e-12)
    # the kernel averages the row pattern out: the depth is uniform to 2e-4
    assert np.max(np.abs(ini.sph_depth / 2.5 - 1)) < 2e-4


def test_alternating_masses_need_an_even_number_of_rows():
    from sphswe_cli.errors import InputError

    sc, params = resolve(
        {
            "particles": {"count": 30, "lattice": "square", "masses": "alternating"},
            "kernel": {"support": 1.5, "min_neighbours": 0},
        }
    )
    with pytest.raises(InputError, match="even number of lattice rows"):
        make_plan(sc, params)

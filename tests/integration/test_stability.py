"""The stability estimate against observed blow-up, and the
rotation's stability map computed from the step matrix (docs/model.md §8)."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from sphswe_cli.core import stability
from tests.helpers import make_scene, periodic_diff

NX = 24  # a multiple of 24: the box's modes contain the Brillouin-zone sample


def growth(dt, f0, scheme="verlet", steps=1500, eps=1e-7):
    """Amplification of a tiny random displacement of the lattice after ``steps``."""
    model, state = make_scene(NX, NX, f0=f0)
    x0 = state.positions()
    rng = np.random.default_rng(5)
    state.x += eps * rng.standard_normal(state.n)
    state.y += eps * rng.standard_normal(state.n)
    core.Stepper(model, state, dt=dt, scheme=scheme).step(steps)
    a = np.abs(periodic_diff(state.positions(), x0, model.Lx, model.Ly)).max()
    return a / eps if np.isfinite(a) else np.inf


def observed_threshold(f0, lo, hi, scheme="verlet"):
    assert growth(lo, f0, scheme) < 1e3 and growth(hi, f0, scheme) > 1e3
    for _ in range(7):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if growth(mid, f0, scheme) > 1e3 else (mid, hi)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def modes():
    model, state = make_scene(NX, NX)
    a1, a2 = core.lattice_vectors("hex", model.Lx, model.Ly, NX, NX)
    return stability.LatticeModes(model.kernel, a1, a2, model.c0, state.mass.sum() / model.area)


@pytest.mark.parametrize("f0", [0.0, 1.4])  # f0 dt* = 0 and about 1.7
def test_estimate_matches_observed_blow_up_of_verlet(modes, f0):
    predicted = modes.largest_stable_dt(f0)
    if f0 == 0.0:
        assert predicted == pytest.approx(2.0 / modes.omega_max, rel=1e-6)
    else:
        assert predicted < 0.95 * 2.0 / modes.omega_max  # rotation lowers the bound
    observed = observed_threshold(f0, 0.6 * predicted, 1.4 * predicted)
    assert observed == pytest.approx(predicted, rel=0.2)
    assert modes.estimate(0.97 * predicted, f0).stable
    assert not modes.estimate(1.05 * predicted, f0).stable


def test_estimate_matches_observed_blow_up_of_an_order_four_scheme(modes):
    predicted = modes.largest_stable_dt(0.0, scheme="yoshida4")
    observed = observed_threshold(
        0.0,
        0.6 * predicted,
        1.4 * predicted,
        scheme="yoshida4",
    )
    assert observed == pytest.approx(predicted, rel=0.2)


@pytest.mark.parametrize(
    "f0_dt,bound", [(0.0, 4.0), (1.0, 3.66), (2.0, 2.57), (3.0, 0.43), (4.0, 4.0), (5.0, 4.0)]
)
def test_longitudinal_map_of_the_design(f0_dt, bound):
    got = stability.longitudinal_bound(f0_dt)
    if f0_dt >= 4.0:
        assert got > 4.0  # back above 4 between the bands
    else:
        assert got == pytest.approx(bound, abs=0.01)


@pytest.mark.parametrize("f0_dt,bound", [(1.0, 3.92), (3.0, 3.22), (6.0, 0.43)])
def test_isotropic_map_of_the_design(f0_dt, bound):
    assert stability.isotropic_bound(f0_dt) == pytest.approx(bound, abs=0.01)


@pytest.mark.parametrize("centre,shape", [(math.pi, "longitudinal"), (2 * math.pi, "isotropic")])
def test_resonance_bands_are_narrow_and_deep(centre, shape):
    bound = stability.longitudinal_bound if shape == "longitudinal" else stability.isotropic_bound
    just_below = bound(centre - 0.002, hi=0.5)
    assert just_below < 0.02  # "about 0.01 near pi" (docs/model.md §8)
    assert bound(centre - 0.3, hi=8.0) > 0.2


def test_lattice_instability_is_not_blamed_on_the_step():
    # the cubic spline with h = 1.5 spacings on a square lattice pairs (docs/model.md §8)
    model, _ = make_scene(NX, NX, lattice="square", kernel="cubic_spline", support=3.0)
    a1, a2 = core.lattice_vectors("square", model.Lx, model.Ly, NX, NX)
    modes = stability.LatticeModes(model.kernel, a1, a2, model.c0, 1.0)
    est = modes.estimate(0.1, 0.0)
    assert modes.min_stiffness < 0 and est.flow_growth > 1.01
    assert est.full_growth > 1.01  # a run sees the lattice grow ...
    assert est.growth <= 1.0 + stability.NEUTRAL_TOL and est.stable  # ... not the step
    # near h = 1.2 spacings it is stable, and Wendland C2 on the hexagonal lattice too
    model, _ = make_scene(NX, NX, lattice="square", kernel="cubic_spline", support=2.4)
    assert stability.LatticeModes(model.kernel, a1, a2, model.c0, 1.0).min_stiffness > 0
    model, _ = make_scene(NX, NX)
    a1, a2 = core.lattice_vectors("hex", model.Lx, model.Ly, NX, NX)
    assert stability.LatticeModes(model.kernel, a1, a2, model.c0, 1.0).min_stiffness > 0


# lattices that are themselves unstable (the exact flow grows somewhere in the zone)
UNSTABLE_LATTICES = [
    ("hex", "wendland_c2", 3.0),
    ("square", "wendland_c2", 2.5),
    ("hex", "imq", 2.5),
    ("hex", "cubic_spline", 3.0),
    ("square", "cubic_spline", 3.0),
]


def branch_growth(scheme, lam, dt):
    """|growth| per step of each single branch ``xi'' = -lam xi`` (lam > 0, no rotation)."""
    D = lam[:, None, None] * np.eye(2)[None]
    return stability.spectral_radius(stability.step_matrices(scheme, D, dt, 0.0))


@pytest.mark.parametrize("scheme", ["verlet", "yoshida4"])
@pytest.mark.parametrize("lattice,kernel,support", UNSTABLE_LATTICES)
def test_largest_stable_dt_keeps_every_stable_branch_neutral(lattice, kernel, support, scheme):
    """On an unstable lattice the step is judged on its stable branches alone: the lattice's
    own growth neither hides a numerically growing branch nor excuses one."""
    model, _ = make_scene(NX, NX, lattice=lattice, kernel=kernel, support=support)
    a1, a2 = core.lattice_vectors(lattice, model.Lx, model.Ly, NX, NX)
    modes = stability.LatticeModes(model.kernel, a1, a2, model.c0, 1.0)
    rate = modes.growth_rate(0.0)
    assert modes.min_stiffness < 0 and rate > 0
    dt = modes.largest_stable_dt(0.0, scheme)
    if scheme == "verlet":
        assert modes.omega_max * dt == pytest.approx(2.0, rel=1e-9)  # Verlet's own limit
    lam = np.linalg.eigvalsh(modes.D).ravel()
    lam = lam[lam > 0]
    tol = stability.NEUTRAL_TOL
    below = branch_growth(scheme, lam, 0.999 * dt)
    above = branch_growth(scheme, lam, 1.001 * dt)
    assert below.max() <= 1.0 + tol < above.max()
    est = modes.estimate(0.999 * dt, 0.0, scheme)
    assert est.stable and est.growth <= 1.0 + tol
    assert not modes.estimate(1.001 * dt, 0.0, scheme).stable
    # the lattice's physical growth is the exact flow's, reported apart from the step's
    assert est.flow_growth == pytest.approx(math.exp(rate * 0.999 * dt), rel=1e-12)
    assert est.full_growth > 1.0 + tol


@pytest.mark.parametrize("ratio", [20, 60])
def test_largest_stable_dt_stops_below_the_first_resonance_band(modes, ratio):
    """Far above omega_max the first resonance band (just below f0 dt = pi) is narrower
    than any uniform scan resolves: 7e-3 rad wide at 20 omega_max, 5e-4 at 60. The
    suggested step must lie below it, found here by brute force at 1e-5 rad."""
    f0 = ratio * modes.omega_max
    suggested = modes.largest_stable_dt(f0)
    window = np.arange(math.pi - 0.01, math.pi + 1e-4, 1e-5)
    bad = [x for x in window if not modes.estimate(x / f0, f0).stable]
    assert bad, "no resonance band found near f0 dt = pi"
    band_start = bad[0]
    assert f0 * suggested < band_start
    assert f0 * suggested > band_start - 2e-5  # and not needlessly small
    for dt in np.linspace(suggested / 300, suggested, 300):
        assert modes.estimate(dt, f0).stable

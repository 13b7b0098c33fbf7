"""Spectral sums (``kernel.evaluation: spectral``): the kernel's Fourier series by NUFFT.

Checked against sums we did not write through the same code: the all-pairs O(N^2) sums of
a compact kernel (``forces.accel_direct``, ``depth_direct``), the direct gathers at points,
and for the periodic Gaussian its image sum in plain numpy. Errors are measured against
the tolerance's contract (:class:`~sphswe_cli.core.spectral.Modes`): the depth within
``tolerance * h_mean``, the acceleration within ``tolerance * c0 h_mean G``.
"""

import math

import numpy as np
import pytest
import xarray as xr

from sphswe_cli import core
from sphswe_cli.core import forces, spectral
from tests.helpers import cli


def _random_state(n, L, seed=1):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, L, (n, 2))
    vel = rng.standard_normal((n, 2))
    return core.State.from_arrays(pos, vel, rng.uniform(0.5, 1.5, n), box=(L, L))


def _lattice_state(L, spacing=1.0, seed=2):
    nx = int(round(L / spacing))
    ny = 2 * int(round(L / (spacing * math.sqrt(3.0))))
    Lx, Ly = core.hex_box(nx, ny, L / nx)
    pos = core.hex_lattice(nx, ny, Lx, Ly)
    pos = pos + 0.02 * np.random.default_rng(seed).standard_normal(pos.shape)
    state = core.State.from_arrays(
        pos, np.zeros_like(pos), np.full(pos.shape[0], 1.0), box=(Lx, Ly)
    )
    return state, Lx, Ly


def _errors(kernel, state, Lx, Ly, tolerance, momentum):
    """Largest spectral-minus-direct errors of the acceleration and the depth, in units of
    the contract's scales."""
    n = state.n
    ax0, ay0, h0 = np.empty(n), np.empty(n), np.empty(n)
    forces.accel_direct(
        state.x,
        state.y,
        state.mass,
        Lx,
        Ly,
        kernel.support,
        kernel.kind,
        kernel.params,
        1.0,
        momentum == "3.7",
        ax0,
        ay0,
    )
    forces.depth_direct(
        state.x, state.y, state.mass, Lx, Ly, kernel.support, kernel.kind, kernel.params, h0
    )
    model = core.Model(
        Lx=Lx,
        Ly=Ly,
        kernel=kernel,
        c0=1.0,
        momentum=momentum,
        evaluation="spectral",
        tolerance=tolerance,
    )
    sums = core.make_sums(model=model, state=state)
    h = np.empty(n)
    ax, ay = sums.acceleration(depth=h, ndens=np.empty(n))
    hbar = state.mass.sum() / (Lx * Ly)
    G = model.spectral_modes(n).grad_scale
    acc = max(np.abs(ax - ax0).max(), np.abs(ay - ay0).max()) / (hbar * G)
    return acc, np.abs(h - h0).max() / hbar, model, sums


@pytest.mark.parametrize("momentum", ["3.6", "3.7"])
def test_spectral_equals_direct_for_a_compact_kernel_on_random_and_lattice_states(momentum):
    kernel = core.make_kernel("wendland_c4", 6.0)
    state = _random_state(1200, 36.0)
    acc, depth, _, _ = _errors(kernel, state, 36.0, 36.0, 1e-6, momentum)
    assert acc < 1e-6 and depth < 1e-6
    assert acc > 1e-10  # the check has teeth: the cut series is not the exact sum
    lattice, Lx, Ly = _lattice_state(30.0)
    acc, depth, _, _ = _errors(kernel, lattice, Lx, Ly, 1e-6, momentum)
    assert acc < 1e-6 and depth < 1e-6


@pytest.mark.slow  # (16 s)
def test_spectral_equals_direct_to_1e_10():
    """800 random particles: with the transform's tail below the quadrature's rounding
    floor counted as zero, the cut fell short here and the gradient's error was 1.36 of the
    tolerance (300 particles in a 16 x 16 box gave 0.37 and let it pass)."""
    kernel = core.make_kernel("wendland_c4", 6.0)
    state = _random_state(800, 30.0)
    acc, depth, _, _ = _errors(kernel, state, 30.0, 30.0, 1e-10, "3.7")
    assert acc < 1e-10 and depth < 1e-10
    lattice, Lx, Ly = _lattice_state(16.0)
    acc, depth, _, _ = _errors(kernel, lattice, Lx, Ly, 1e-10, "3.6")
    assert acc < 1e-10 and depth < 1e-10


def test_spectral_sums_at_points_equal_the_direct_gathers():
    # the truncated Gaussian, the default kernel (whose direct gathers the suite compiles)
    kernel = core.make_kernel("gaussian", 8.0)
    L = 36.0
    state = _random_state(1200, L, seed=5)
    direct = core.Sums(model=core.Model(Lx=L, Ly=L, kernel=kernel, c0=1.0), state=state)
    model = core.Model(Lx=L, Ly=L, kernel=kernel, c0=1.0, evaluation="spectral", tolerance=1e-6)
    sums = core.make_sums(model=model, state=state)
    rng = np.random.default_rng(9)
    px, py = rng.uniform(-L, 2 * L, 500), rng.uniform(-L, 2 * L, 500)  # folded into the box
    hbar = state.mass.sum() / L**2
    G = model.spectral_modes(state.n).grad_scale
    for a, b in zip(sums.grad_depth_at(px, py), direct.grad_depth_at(px, py)):
        assert np.abs(a - b).max() < 1e-6 * hbar * G
    fs = sums.fields_at(px, py, shepard=True)
    fd = direct.fields_at(px, py, shepard=True)
    assert np.abs(fs["depth"] - fd["depth"]).max() < 1e-6 * hbar
    assert np.abs(fs["depth_shepard"] - fd["depth_shepard"]).max() < 1e-5
    for key in ("u", "v", "vorticity"):
        assert np.abs(fs[key] - fd[key]).max() < 1e-4 * np.abs(fd[key]).max(), key
    assert np.allclose(sums.number_density(), direct.number_density(), rtol=1e-5, atol=0)


def _gaussian_images(state, L, width, images=2):
    """The periodic Gaussian's depth and gradient at the particles by its image sum."""
    x, y, m = state.x, state.y, state.mass
    h = np.zeros(state.n)
    gx = np.zeros(state.n)
    gy = np.zeros(state.n)
    for i in range(-images, images + 1):
        for j in range(-images, images + 1):
            dx = x[:, None] - x[None, :] + i * L
            dy = y[:, None] - y[None, :] + j * L
            w = m[None, :] * np.exp(-(dx * dx + dy * dy) / width**2) / (math.pi * width**2)
            h += w.sum(axis=1)
            gx += (-2.0 * dx / width**2 * w).sum(axis=1)
            gy += (-2.0 * dy / width**2 * w).sum(axis=1)
    return h, gx, gy


def test_the_periodic_gaussian_equals_its_converged_image_sum_to_1e_10():
    L, width = 10.0, 1.3
    state = _random_state(300, L, seed=4)
    h0, gx0, gy0 = _gaussian_images(state, L, width)
    h1 = _gaussian_images(state, L, width, images=3)[0]
    assert np.abs(h1 - h0).max() < 1e-14  # the image sum has converged
    kernel = core.make_kernel("periodic_gaussian", 4 * width)
    model = core.Model(Lx=L, Ly=L, kernel=kernel, c0=1.0, evaluation="spectral", tolerance=1e-10)
    h = np.empty(state.n)
    ax, ay = core.make_sums(model=model, state=state).acceleration(depth=h)
    hbar = state.mass.sum() / L**2
    G = model.spectral_modes(state.n).grad_scale
    assert np.abs(h - h0).max() < 1e-10 * hbar
    assert max(np.abs(ax + gx0).max(), np.abs(ay + gy0).max()) < 1e-10 * hbar * G


def test_transforms_of_the_kernels():
    # the tabulated Hankel transform equals its quadrature, and both are 1 at k = 0
    kernel = core.make_kernel("cubic_spline", 2.0)
    k = np.linspace(0.0, 60.0, 777)
    table = spectral.transform(kernel, k)
    assert np.abs(table - spectral.hankel(kernel, k)).max() < 1e-13
    assert abs(table[0] - 1.0) < 1e-13
    # (an independent quadrature checks the table: tests/unit/test_core_transforms.py)
    # the periodic IMQ: 2 pi R exp(-c R k) / k over the area 2 pi c R^2, the mean replaced
    # by 1
    imq = core.make_kernel("periodic_imq", 5.0, R=2.0, c=0.25)
    w = spectral.transform(imq, np.array([0.0, 1.0, 2.0]))
    assert w[0] == 1.0
    assert np.allclose(
        w[1:],
        2
        * math.pi
        * 2.0
        * np.exp(-0.5 * np.array([1.0, 2.0]))
        / np.array([1.0, 2.0])
        / (2 * math.pi * 0.25 * 2.0**2),
        rtol=1e-14,
    )


def test_modes_follow_the_tolerance_and_the_width():
    L = 40.0
    narrow = core.make_kernel("periodic_gaussian", 6.0)
    wide = core.make_kernel("periodic_gaussian", 12.0)
    m6 = spectral.Modes(narrow, L, L, 1e-6, 1600)
    m10 = spectral.Modes(narrow, L, L, 1e-10, 1600)
    assert m10.count > m6.count > spectral.Modes(wide, L, L, 1e-6, 1600).count
    assert m6.shape[0] % 2 == 1 and m6.eps <= 1e-6
    with pytest.raises(ValueError, match="tolerance"):
        spectral.Modes(narrow, L, L, 1.0, 1600)


#: the kernels whose cut the reach tests follow: the default (the periodic Gaussian of order
#: 8, 3.5 spacings wide), the truncated Gaussians of order 2 and 6 and two compact kernels at
#: their default supports (in spacings = box units here)
REACH_KERNELS = [
    ("periodic_gaussian", 6.0, {"width": 3.5, "order": 8}),
    ("gaussian", 6.0, {"width": 1.5}),
    ("gaussian", 6.0, {"width": 1.5, "order": 6}),
    ("wendland_c2", 2.5, {}),
    ("cubic_spline", 2.4, {}),
]


@pytest.mark.parametrize(
    "name,support,params",
    REACH_KERNELS,
    ids=[f"{n}-{p.get('order', 2)}" for n, _, p in REACH_KERNELS],
)
def test_the_cut_does_not_depend_on_how_far_the_tails_are_integrated(name, support, params):
    """576 particles in a 24 x 24 box: the largest mode number kept (``n1``, of ``2 n1 + 1``
    modes a side) is the same to one when the tails' samples reach twice as far, and (where
    the cut lies beyond them) when they reach past the cut itself, so that it is found on
    the samples instead of solved for on the power law. Before the tails ran to infinity
    they stopped at about twice the cut, and the cut followed: the truncated Gaussian of
    order 2 at 1e-6 had ``n1`` 68 with the tails stopped there and 1656 with them 32 times
    further (now 550; no case here moves at all)."""
    L, n = 24.0, 576
    kernel = core.make_kernel(name, support, **params)
    kmin, area = 2 * math.pi / L, L * L / n
    dk = 0.5 / (params["width"] if kernel.periodic else support)  # the samples' step
    top = 128.0 * dk if kernel.periodic else max(128.0 * dk, spectral._tail(kernel).end)

    def n1(K):
        return math.ceil(K * L / (2 * math.pi))

    for tol in (1e-6, 3e-7, 1e-10):
        K, G = spectral._cutoff(kernel, tol, kmin, area)
        K2, G2 = spectral._cutoff(kernel, tol, kmin, area, reach=2.0)
        assert abs(n1(K2) - n1(K)) <= 1 and G2 == G, (tol, n1(K), n1(K2))
        if K > top and K / dk < 4e5:  # the samples past the cut: found, not solved
            K3 = spectral._cutoff(kernel, tol, kmin, area, reach=1.5 * K / top)[0]
            assert abs(n1(K3) - n1(K)) <= 1, (tol, n1(K), n1(K3))


def test_the_tails_beyond_the_samples_are_the_transforms_own_integrals():
    """The closed forms that continue the tails: the periodic kernels' against quadrature of
    their transforms, and a compact kernel's power law against its own samples."""
    from scipy.integrate import quad

    for kernel in (
        core.make_kernel("periodic_gaussian", 6.0, width=1.5),
        core.make_kernel("periodic_gaussian", 6.0, width=3.5, order=8),
        core.make_kernel("periodic_imq", 5.0),
    ):
        for K in (1.0, 3.0, 6.0):
            for m in (1, 2, 3):
                for square in (False, True):

                    def f(k, m=m, square=square, kernel=kernel):
                        w = spectral.transform(kernel, np.array([k]))[0]
                        return k**m * (w * w if square else w)

                    exact = quad(f, K, np.inf, epsabs=0.0, epsrel=1e-12, limit=200)[0]
                    got = spectral._periodic_beyond(kernel, K, m, square)
                    assert got == pytest.approx(exact, rel=1e-9, abs=1e-300), (
                        kernel.name,
                        K,
                        m,
                        square,
                    )
    # the power law's integral equals the trapezoidal rule on its samples to 1e-5
    tail = spectral._tail(core.make_kernel("cubic_spline", 2.4))
    n = tail.values.size
    _, mean, square = tail.samples(40 * n)
    k = tail.dk * np.arange(1, 40 * n + 1)
    for m, f, sq in ((1, mean, False), (2, mean, False), (1, square, True), (3, square, True)):
        part = np.trapezoid((k**m * f)[n:], k[n:]) + tail.beyond(k[-1], m, sq)
        assert part == pytest.approx(tail.beyond(k[n], m, sq), rel=1e-5), (m, sq)


@pytest.mark.parametrize(
    "name,support,params",
    [
        ("wendland_c2", 2.5, {}),
        ("wendland_c4", 5.0, {}),
        ("cubic_spline", 2.4, {}),
        ("gaussian", 6.0, {}),
        ("gaussian", 5.0, {"width": 1.0, "order": 6}),
        ("imq", 5.0, {}),
    ],
)
def test_compact_transforms_fall_like_their_stated_power(name, support, params):
    """Each compact kernel's transform follows the power of :data:`spectral.DECAY_POWER`
    (the cubic spline ``k^-4.5``, Wendland C2 ``k^-5``, C4 ``k^-7``, the truncated kernels
    ``k^-3.5``) where its quadrature ends, and the power law continues it: over the next
    octave, computed here, no ``|What| k^p`` exceeds the law's peak and their mean and root
    mean square are the law's to 5%. (Measured: the largest was 0.979 to 0.9998 of the
    peak, the mean 0.975 to 1.006 of the law's and the root mean square 0.980 to 1.005.)"""
    kernel = core.make_kernel(name, support, **params)
    tail = spectral._tail(kernel)
    assert not tail.fitted and tail.power == spectral.DECAY_POWER[kernel.kind]
    k = np.linspace(tail.end, 2 * tail.end, 2 * tail.values.size + 1)[1:]
    e = np.abs(spectral.hankel(kernel, k)) * k**tail.power
    assert e.max() <= tail.peak, e.max() / tail.peak
    assert e.mean() == pytest.approx(tail.mean, rel=0.05), e.mean() / tail.mean
    assert np.sqrt(np.mean(e * e)) == pytest.approx(tail.rms, rel=0.05)


def test_a_periodic_kernel_needs_spectral_evaluation():
    kernel = core.make_kernel("periodic_imq", 5.0)
    with pytest.raises(ValueError, match="spectral"):
        core.Model(Lx=10.0, Ly=10.0, kernel=kernel, c0=1.0)
    with pytest.raises(ValueError, match="Fourier series"):
        kernel.value(np.array([1.0]))


def test_a_nan_position_gives_nan_sums_not_a_crash():
    L = 20.0
    state = _random_state(400, L)
    kernel = core.make_kernel("periodic_gaussian", 6.0)
    model = core.Model(Lx=L, Ly=L, kernel=kernel, c0=1.0, evaluation="spectral", tolerance=1e-6)
    state.x[7] = np.nan
    ax, ay = core.make_sums(model=model, state=state).acceleration()
    assert np.isnan(ax).all() and np.isnan(ay).all()


def test_spectral_sums_conserve_momentum_and_energy_over_a_short_run():
    L = 20.0
    state = _random_state(400, L)
    state.u *= 0.05
    state.v *= 0.05
    kernel = core.make_kernel("periodic_gaussian", 6.0)
    model = core.Model(
        Lx=L, Ly=L, kernel=kernel, c0=1.0, evaluation="spectral", tolerance=1e-10, momentum="3.6"
    )
    stepper = core.Stepper(model, state, dt=0.05)
    e0 = core.diagnostics(stepper)["E"]
    p0 = core.momentum_mass(state)
    es = []
    for _ in range(10):
        stepper.step(10, depth_at_end=True)
        es.append(core.diagnostics(stepper)["E"])
    # Verlet's energy error is bounded by dt^2 (no drift), momentum exact to the tolerance
    assert np.abs(np.array(es) - e0).max() < 1e-3 * abs(e0)
    assert np.abs(core.momentum_mass(state) - p0).max() < 1e-9 * state.mass.sum()


def test_the_particles_are_kept_in_cell_order_and_the_run_does_not_notice():
    """The spectral sums permute the storage into cells every few steps (the NUFFTs then
    read the particles in memory order): the trajectory is the unpermuted one's, particle
    for particle, to the tolerance, and the storage really is in cell order."""
    L = 40.0
    runs = {}
    for every in (0, 8):
        state = _random_state(2500, L, seed=4)
        state.mass[:] = np.linspace(0.5, 2.0, state.n)  # a misplaced mass would show
        state.u *= 0.3
        state.v *= 0.3
        kernel = core.make_kernel("periodic_gaussian", 4.0)
        model = core.Model(
            Lx=L,
            Ly=L,
            kernel=kernel,
            c0=1.0,
            f0=0.5,
            evaluation="spectral",
            tolerance=1e-10,
            momentum="3.6",
        )
        stepper = core.Stepper(model, state, dt=0.05, reorder_every=every)
        stepper.step(20)
        runs[every] = state, stepper
    plain, _ = runs[0]
    sorted_state, stepper = runs[8]
    assert not np.array_equal(sorted_state.ident, plain.ident)  # it was permuted
    cells, ncx, ncy = stepper.sums.cell_ids()  # (of the last drift, 4 steps after a sort)
    assert ncx * ncy >= 9 and np.mean(np.diff(cells) >= 0) > 0.9
    back = np.argsort(sorted_state.ident)
    for key in ("x", "y", "u", "v", "mass"):
        a, b = getattr(plain, key)[np.argsort(plain.ident)], getattr(sorted_state, key)[back]
        assert np.abs(a - b).max() < 1e-8, key


SPECTRAL_YAML = """\
name: spectral test
particles:
  count: 600
kernel:
  type: periodic_imq
  tolerance: 1.0e-7
time:
  steps: 10
output:
  every_steps: 5
diagnostics:
  every_steps: 5
"""


def test_a_spectral_run_records_its_modes_and_tolerance(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(SPECTRAL_YAML)
    res = cli("run", scenario, "-o", tmp_path / "run")
    assert res.exit_code == 0, res.output
    ds = xr.open_dataset(tmp_path / "run" / "diagnostics.nc")
    assert ds.attrs["evaluation"] == "spectral"
    assert ds.attrs["spectral_tolerance"] == 1e-7
    assert " x " in ds.attrs["spectral_modes"]
    assert "finufft" in ds.attrs["library_versions"]
    assert np.all(np.isfinite(ds["E"].values))


def test_tolerance_without_spectral_evaluation_is_refused(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(SPECTRAL_YAML.replace("periodic_imq", "wendland_c2"))
    res = cli("run", scenario, "-o", tmp_path / "run")
    assert res.exit_code != 0
    assert "kernel.tolerance" in res.output + res.stderr
    assert "Traceback" not in res.output + res.stderr
    assert not (tmp_path / "run").exists()

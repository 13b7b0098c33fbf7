"""The gathers at points (a grid, tracer points) equal all-pairs sums to 1e-12: depth,
velocity, vorticity, hq, the Shepard sum and grad h, at points anywhere (outside the box
too: tracers are unwrapped), for kernels of each shape and both precisions of the
particles."""

import numpy as np
import pytest

from sphswe_cli import core

LX, LY = 10.0, 7.0


def _scene(kernel_name, precision, n=700, seed=5):
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.uniform(0, LX, n), rng.uniform(0, LY, n)])
    vel = rng.standard_normal((n, 2))
    mass = rng.uniform(0.5, 1.5, n)
    kernel = core.make_kernel(
        kernel_name, core.DEFAULT_SUPPORT[kernel_name] * core.mean_spacing(n, LX, LY)
    )
    model = core.Model(Lx=LX, Ly=LY, kernel=kernel, c0=1.0)
    state = core.State.from_arrays(pos, vel, mass, pv=rng.uniform(1, 2, n), box=(LX, LY))
    return model, state.astype(precision, box=(LX, LY))


def _direct(model, state, px, py, volumes):
    """All pairs, minimum image, float64: (h, hu, hv, d_x h, d_y h, d_y(hu), d_x(hv), hq,
    sum vol W) at the points."""
    k = model.kernel
    X, Y = (a.astype(np.float64) for a in (state.x, state.y))
    m, u, v = (a.astype(np.float64) for a in (state.mass, state.u, state.v))
    dx = px[:, None] - X[None, :]
    dy = py[:, None] - Y[None, :]
    dx -= LX * np.round(dx / LX)
    dy -= LY * np.round(dy / LY)
    r = np.hypot(dx, dy)
    W = k.value(r)
    G = k.grad_factor(r)  # grad W = G (dx, dy)
    return np.array(
        [
            W @ m,
            W @ (m * u),
            W @ (m * v),
            (G * dx) @ m,
            (G * dy) @ m,
            (G * dy) @ (m * u),
            (G * dx) @ (m * v),
            W @ (m * state.pv),
            W @ volumes,
        ]
    )


# the kernel formulas of different shape (a root, a quotient, the exponential) from float64
# particles, and float32 particles (the same float64 sums, compiled for float32 inputs) with
# one: every gather costs the suite a compilation
@pytest.mark.parametrize(
    "kernel_name, precision",
    [
        ("wendland_c2", "float64"),
        ("cubic_spline", "float64"),
        ("gaussian", "float64"),
        ("wendland_c2", "float32"),
    ],
)
def test_fields_and_gradients_at_points_equal_the_all_pairs_sums(kernel_name, precision):
    model, state = _scene(kernel_name, precision)
    rng = np.random.default_rng(1)
    # points in the box, on its edges, and unwrapped images far outside it
    px = np.concatenate(
        [rng.uniform(0, LX, 300), [0.0, LX, 0.0, LX - 1e-9], rng.uniform(-3 * LX, 4 * LX, 100)]
    )
    py = np.concatenate(
        [rng.uniform(0, LY, 300), [0.0, 0.0, LY, LY - 1e-9], rng.uniform(-5 * LY, 2 * LY, 100)]
    )
    sums = core.Sums(model=model, state=state)
    ndens = sums.number_density()
    got = sums.fields_at(px, py, shepard=True, ndens=ndens)
    gx, gy = sums.grad_depth_at(px, py)
    ref = _direct(model, state, px, py, (1.0 / ndens).astype(np.float64))
    h, hu, hv, hx, hy, huy, hvx, hq, one = ref
    u, v = hu / h, hv / h
    expect = {
        "depth": h,
        "u": u,
        "v": v,
        "hq": hq,
        "depth_shepard": h / one,
        "vorticity": ((hvx - v * hx) - (huy - u * hy)) / h,
    }
    for name, want in expect.items():
        scale = np.abs(want).max()
        assert np.abs(got[name] - want).max() <= 1e-12 * scale, name
    gscale = np.abs(np.concatenate([hx, hy])).max()
    assert np.abs(gx - hx).max() <= 1e-12 * gscale
    assert np.abs(gy - hy).max() <= 1e-12 * gscale


def test_no_points_and_points_in_one_cell():
    model, state = _scene("wendland_c2", "float64")
    sums = core.Sums(model=model, state=state)
    gx, gy = sums.grad_depth_at(np.zeros(0), np.zeros(0))
    assert gx.size == 0 and gy.size == 0
    assert sums.fields_at(np.zeros(0), np.zeros(0))["depth"].size == 0
    px = np.full(50, 3.3)
    d = sums.fields_at(px, px)["depth"]
    assert np.all(d == d[0])

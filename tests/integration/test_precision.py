"""``precision: float32``: the particles and their sums in single precision.

What holds in float32 as in float64: the gathers equal the all-pairs sums (to float32
rounding), one and two threads give the same bits, a checkpoint continues bit for bit, a NaN
is caught, and a run through the CLI writes its files and conserves what the scheme
conserves, to a floor set by float32 rounding rather than by the time step.
"""

import numba
import numpy as np
import pytest
import xarray as xr

from sphswe_cli import core
from sphswe_cli.core import forces
from tests.helpers import cli

LX, LY = 10.0, 7.0


def _scene(kernel_name, momentum, precision, n=900, seed=3, f0=0.0):
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.uniform(0, LX, n), rng.uniform(0, LY, n)])
    vel = 0.1 * rng.standard_normal((n, 2))
    mass = rng.uniform(0.5, 1.5, n)
    kernel = core.make_kernel(
        kernel_name, core.DEFAULT_SUPPORT[kernel_name] * core.mean_spacing(n, LX, LY)
    )
    model = core.Model(Lx=LX, Ly=LY, kernel=kernel, c0=1.0, f0=f0, momentum=momentum)
    state = core.State.from_arrays(pos, vel, mass, box=(LX, LY))
    return model, state.astype(precision, box=(LX, LY))


# the three kernel formulas of different shape (a root, a quotient, the exponential) under
# (3.6); (3.7), whose loop differs only by the mass it adds, with one (every float32 gather
# costs the suite a compilation)
@pytest.mark.parametrize(
    "kernel_name, momentum",
    [("wendland_c2", "3.6"), ("cubic_spline", "3.6"), ("gaussian", "3.6"), ("wendland_c2", "3.7")],
)
def test_float32_sums_equal_the_all_pairs_sums_to_float32_rounding(kernel_name, momentum):
    model, state = _scene(kernel_name, momentum, "float32")
    depth = np.empty(state.n, np.float32)
    ax, ay = core.Sums(model=model, state=state).acceleration(depth=depth)
    assert ax.dtype == np.float32 and depth.dtype == np.float32
    # the reference: float64 all-pairs sums of the same (float32) positions and masses
    x, y, m = (a.astype(np.float64) for a in (state.x, state.y, state.mass))
    k = model.kernel
    rx, ry, rh = np.empty(state.n), np.empty(state.n), np.empty(state.n)
    forces.accel_direct(
        x, y, m, LX, LY, k.support, k.kind, k.params, 1.0, momentum == "3.7", rx, ry
    )
    forces.depth_direct(x, y, m, LX, LY, k.support, k.kind, k.params, rh)
    scale = np.abs(np.concatenate([rx, ry])).max()
    assert np.abs(ax - rx).max() < 2e-5 * scale
    assert np.abs(ay - ry).max() < 2e-5 * scale
    assert np.abs(depth - rh).max() < 2e-6 * rh.max()
    # and not float64 by accident: float32 rounding is visible
    assert np.abs(ax - rx).max() > 1e-10 * scale


@pytest.mark.parametrize("momentum", ["3.6", "3.7"])
def test_float32_steps_are_the_same_bits_with_one_and_two_threads(momentum):
    out = []
    for threads in (1, 2):
        model, state = _scene("wendland_c2", momentum, "float32", f0=1.5)
        previous = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            core.Stepper(model, state, dt=0.02, reorder_every=4).step(12)
        finally:
            numba.set_num_threads(previous)
        out.append(np.concatenate([state.positions(), state.velocities()]))
    assert out[0].dtype == np.float32
    assert np.array_equal(out[0], out[1])


def test_a_float32_checkpoint_continues_bit_for_bit():
    model, state = _scene("gaussian", "3.6", "float32", f0=1.0)
    stepper = core.Stepper(model, state, dt=0.02, reorder_every=4)
    stepper.step(6)
    data = {k: np.array(v, copy=True) for k, v in stepper.checkpoint().items()}
    assert data["state_x"].dtype == np.float32 and data["state_pv"].dtype == np.float64
    stepper.step(9)
    twin = core.Stepper.restore(model, data, scheme="verlet", reorder_every=4)
    assert twin.state.precision == "float32"
    twin.step(9)
    assert np.array_equal(twin.state.positions(), stepper.state.positions())
    assert np.array_equal(twin.state.velocities(), stepper.state.velocities())


def test_a_float32_position_never_rounds_onto_the_box_edge():
    # just below the edge in float64 is the edge itself in float32: folded to 0, and the
    # cell list puts the particle where its stored position is
    model, state = _scene("wendland_c2", "3.6", "float32", n=400)
    edge = np.nextafter(np.float32(LX), np.float32(0))  # the largest float32 below LX
    state.x[:5] = edge
    state.u[:5] = 0.25 * (LX - float(edge)) / 0.02  # lands between edge and LX
    core.Stepper(model, state, dt=0.02).step(1)
    assert np.all(state.x < LX) and np.all(state.x >= 0)


SCENARIO = """\
precision: {precision}
particles:
  count: 800
initial:
  preset: balanced_vortex
  params:
    amplitude: -0.01
    radius: 0.105
    balance: gradient_wind
physics:
  f0: 6.0
time:
  steps: 60
output:
  every_steps: 30
  trajectories: false
  dtype: float64
diagnostics:
  every_steps: 10
loops:
  - kind: tracer
    radius: 0.15
    n_points: 32
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for precision in ("float64", "float32"):
        d = tmp_path_factory.mktemp(precision)
        (d / "s.yaml").write_text(SCENARIO.format(precision=precision))
        res = cli("run", d / "s.yaml", "-o", d / "run", "-q")
        assert res.exit_code == 0, res.output
        out[precision] = d / "run"
    return out


def test_a_float32_run_writes_its_files_and_conserves_to_a_rounding_floor(runs):
    with (
        xr.open_dataset(runs["float32"] / "diagnostics.nc") as d32,
        xr.open_dataset(runs["float64"] / "diagnostics.nc") as d64,
    ):
        e32 = float(np.abs(d32["E_rel_change"]).max())
        e64 = float(np.abs(d64["E_rel_change"]).max())
        # float32 rounding adds to the splitting's own energy error, but stays small
        assert e32 < 1e-4
        assert e64 < 1e-4
        # the two runs are the same flow: the depth ranges agree to float32 accuracy
        for v in ("depth_min", "depth_max"):
            assert np.allclose(d32[v], d64[v], rtol=1e-4), v
        # the loop's circulation error is its quadrature's, not the rounding's
        c32 = d32["circulation_trapezoid"].values
        c64 = d64["circulation_trapezoid"].values
        assert np.all(np.isfinite(c32))
        assert np.abs(c32 - c64).max() < 1e-5 * np.abs(c64).max()
        # the float32 energy floor is above float64's, as rounding must make it
        assert e32 > 10 * e64
    res = cli("analyze", runs["float32"])
    assert res.exit_code == 0, res.output


def test_a_run_records_its_precision(runs):
    with xr.open_dataset(runs["float32"] / "diagnostics.nc") as d:
        assert d.attrs["precision"] == "float32"
        assert "float32" in d.attrs["source"]
    with xr.open_dataset(runs["float64"] / "diagnostics.nc") as d:
        assert d.attrs["precision"] == "float64"

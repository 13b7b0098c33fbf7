"""Noise control by remeshing (docs/model.md §11): a remesh keeps mass and momentum
exactly, puts the particles on the lattice with the old fields there, a remeshed run
resumes and extends bit for bit, and what a remesh cannot mean is refused."""

import math

import numpy as np
import pytest
import xarray as xr

from sphswe_cli import core, initial, layout
from sphswe_cli.remesh import Remesher, RemeshError
from tests.helpers import cli_subprocess

N = 32  # a 32 x 32 square lattice in the unit box


def _stepper(kernel, width, order, shift=(0.5, 0.3)):
    """A lattice carrying a smooth depth and a swirl, on a spectral periodic Gaussian (the
    default kernel's family) or a direct one."""
    spacing = 1.0 / N
    if kernel == "periodic_gaussian":
        k = core.make_kernel(kernel, 1.0, width=width * spacing, order=order)
        model = core.Model(
            Lx=1.0, Ly=1.0, kernel=k, c0=1.0, f0=6.0, evaluation="spectral", tolerance=1e-10
        )
    else:
        k = core.make_kernel(kernel, 2.5 * spacing)
        model = core.Model(Lx=1.0, Ly=1.0, kernel=k, c0=1.0, f0=6.0)
    # the lattice shifted by a fraction of a spacing: the sites lie between the particles
    sites = initial.lattice_points("square", N, N, 1.0, 1.0)
    pos = np.mod(sites + np.asarray(shift) * spacing, 1.0)
    x, y = pos[:, 0], pos[:, 1]
    depth = 1.0 + 0.05 * np.sin(2 * math.pi * x) * np.cos(2 * math.pi * y)
    vel = np.column_stack([0.1 * np.sin(2 * math.pi * y), 0.1 * np.cos(2 * math.pi * x)])
    state = core.State.from_arrays(pos, vel, depth / N**2, pv=depth, box=(1.0, 1.0))
    return core.Stepper(model, state, dt=1e-3, scheme="verlet")


#: what each mass rule leaves of the depth and the velocity at the sites, on the
#: periodic Gaussian (measured 5e-6, 6e-10 and 1e-12 for the depth); the Wendland kernel's
#: lattice ripple between the old particles (2 %) is no remesh error, and is not bounded
@pytest.mark.parametrize(
    "kernel,width,order,masses,bound",
    [
        ("periodic_gaussian", 3.5, 8, "lattice", 3e-5),
        ("periodic_gaussian", 3.5, 8, "corrected", 3e-9),
        ("periodic_gaussian", 2.0, 4, "corrected", 3e-6),
        ("periodic_gaussian", 2.0, 4, "interpolate", 1e-9),
        ("wendland_c2", None, None, "corrected", None),
    ],
)
def test_a_remesh_keeps_mass_and_momentum_and_the_fields(kernel, width, order, masses, bound):
    st = _stepper(kernel, width, order)
    s = st.state
    sites = initial.lattice_points("square", N, N, 1.0, 1.0)
    before = {k: v.copy() for k, v in st.sums.fields_at(sites[:, 0], sites[:, 1]).items()}
    mass, mom = s.mass.sum(), (s.mass @ s.u, s.mass @ s.v)
    Remesher(st.model, "square", (N, N), masses)(st)
    assert np.array_equal(s.x, sites[:, 0]) and np.array_equal(s.y, sites[:, 1])
    assert np.array_equal(s.ident, np.arange(s.n))
    assert abs(s.mass.sum() / mass - 1) < 1e-14
    assert abs(s.mass @ s.u - mom[0]) < 1e-15 and abs(s.mass @ s.v - mom[1]) < 1e-15
    if bound is None:
        return
    after = st.sums.fields_at(sites[:, 0], sites[:, 1])  # the new particles' own fields
    for key in ("depth", "u", "v"):
        err = np.max(np.abs(after[key] - before[key]))
        assert err < bound * (1.0 if key == "depth" else 100.0), (key, err)


def test_a_remesh_that_would_make_a_negative_mass_is_refused():
    # the order-8 kernel at 3.5 spacings is too ill-conditioned to interpolate on a lattice
    # (masses 'auto' takes 'corrected' for it)
    st = _stepper("periodic_gaussian", 3.5, 8)
    with pytest.raises(RemeshError, match="not positive"):
        Remesher(st.model, "square", (N, N), "interpolate")(st)


REMESHED = """\
name: remeshed vortex
physics:
  f0: 6.0
particles:
  count: 1024
initial:
  preset: balanced_vortex
time:
  steps: {steps}
  scheme: verlet
output:
  trajectories: false
  every_steps: 10
diagnostics:
  every_steps: 5
checkpoint:
  every_steps: 25
  every_minutes: null
remesh:
  every_steps: 20
loops:
  - kind: tracer
    name: ring
    radius: 0.2
    n_points: 64
"""


def _same(a, b):
    for name in (layout.DIAGNOSTICS, layout.GRID, layout.LOOPS):
        with (
            xr.open_dataset(a / name, decode_times=False) as x,
            xr.open_dataset(b / name, decode_times=False) as y,
        ):
            assert x.sizes == y.sizes, name
            for v in list(x.data_vars):
                assert np.array_equal(x[v].values, y[v].values, equal_nan=True), (name, v)


def test_a_remeshed_run_is_extended_bit_for_bit(tmp_path):
    scen = tmp_path / "remeshed.yaml"
    scen.write_text(REMESHED.format(steps=80))
    whole, part = tmp_path / "WHOLE", tmp_path / "PART"
    r = cli_subprocess("run", scen, "-o", whole, "-q", "--threads", 1)
    assert r.returncode == 0, r.stderr
    # stopped at step 40, a remesh step: the checkpoint holds the remeshed particles
    r = cli_subprocess("run", scen, "-o", part, "-q", "--threads", 1, "--set", "time.steps=40")
    assert r.returncode == 0, r.stderr
    r = cli_subprocess("run", "--resume", part, "-q", "--threads", 1, "--set", "time.steps=80")
    assert r.returncode == 0, r.stderr
    _same(whole, part)
    with xr.open_dataset(whole / layout.DIAGNOSTICS) as ds:
        m = ds["mass"].values
        assert np.max(np.abs(m / m[0] - 1)) < 1e-13  # mass kept across four remeshes
        e = np.abs(ds["E_rel_change"].values)
        assert 1e-12 < e.max() < 1e-3  # energy is not: the remeshes move it, a little


@pytest.mark.parametrize(
    "setting,culprit",
    [
        (["--set", "output.trajectories=true"], "output.trajectories"),
        (["--set", "loops=[{kind: particles, radius: 0.2}]"], "loops[0]"),
        (["--set", "remesh.every_steps=500"], "remesh.every_steps=500"),
        (["--set", "remesh.every_time=0.1"], "remesh.every_"),  # both cadences
        (["--set", "remesh.masses=nearest"], "remesh.masses"),
    ],
)
def test_what_a_remesh_cannot_mean_is_refused(tmp_path, setting, culprit):
    scen = tmp_path / "remeshed.yaml"
    scen.write_text(REMESHED.format(steps=80))
    r = cli_subprocess("validate", scen, *setting)
    assert r.returncode == 2, r.stdout
    assert culprit in r.stderr and "Traceback" not in r.stderr

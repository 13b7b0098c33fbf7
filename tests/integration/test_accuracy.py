"""Accuracy with the default settings: the gridded depth shows the flow, not the lattice, and
the balanced vortex reaches 1e-4 at 16,384 particles and converges at fourth order or more
(against a spectral reference)."""

import json
import math
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from tests.helpers import cli

ROOT = Path(__file__).resolve().parents[2]
VORTEX = ROOT / "experiments" / "tradeoff" / "vortex.yaml"
sys.path.insert(0, str(ROOT / "experiments" / "tradeoff"))


def test_a_uniform_depth_on_a_perfect_lattice_grids_uniform(tmp_path):
    # a box that holds a perfect hexagonal lattice of 64 x 64 particles, default settings
    path = tmp_path / "rest.yaml"
    path.write_text(
        f"domain:\n  Lx: 64.0\n  Ly: {64 * math.sqrt(3) / 2!r}\nparticles:\n"
        "  count: 4096\ntime:\n  steps: 1\n"
    )
    assert cli("run", path, "-o", tmp_path / "RUN", "-q").exit_code == 0
    with netCDF4.Dataset(tmp_path / "RUN" / "grid.nc") as ds:
        depth = ds["depth"][0].data.astype(float)
    assert np.ptp(depth) / np.mean(depth) < 1e-6


def test_the_vortex_grids_its_initial_depth(tmp_path):
    from sphswe_cli.presets import PRESETS
    from sphswe_cli.scenario.resolve import load

    assert (
        cli(
            "run",
            VORTEX,
            "-o",
            tmp_path / "RUN",
            "-q",
            "--set",
            "time.steps=1",
            "--set",
            "time.t_end=null",
        ).exit_code
        == 0
    )
    sc, params, _ = load(tmp_path / "RUN")
    depth, _ = PRESETS["balanced_vortex"].fields(params, sc)
    with netCDF4.Dataset(tmp_path / "RUN" / "grid.nc") as ds:
        x, y = ds["x"][:].data, ds["y"][:].data
        grid = ds["depth"][0].data.astype(float)
    exact = depth(*np.meshgrid(x, y))
    a, b = grid - grid.mean(), exact - exact.mean()
    err = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2))
    # interpolated masses make the SPH depth h0 at the particles; the Shepard-normalised grid
    # field adds no smoothing of its own: measured 9.5e-6 at 16,384 particles
    assert err < 3e-5, err


@pytest.mark.slow
def test_the_defaults_reach_1e_4_at_16384_and_converge_at_fourth_order(tmp_path):
    # the fourth-order front (docs/model.md §9): <= 1e-4 at 16,384 particles and order >= 4
    # in the spacing from 4,096 to 16,384 (16x per 4x particles); the 65,536-particle point
    # (3.3e-7 <= 2e-5) is measured by experiments/tradeoff/orders.sh, 40 s more than this
    import spectral

    errors = {}
    for n in (4096, 16384):
        run = tmp_path / f"n{n}"
        assert cli("run", VORTEX, "-o", run, "-q", "--set", f"particles.count={n}").exit_code == 0
        # (64 x 64 modes agree with 128 x 128 to 5e-6 here, a tenth of the error measured)
        spectral.main([str(run), "-o", str(tmp_path / f"ref{n}.nc"), "--n", "64"])
        res = cli("analyze", run, "--reference", tmp_path / f"ref{n}.nc", "--format", "json")
        e = json.loads(res.stdout)["runs"][0]["error"]
        errors[n] = (
            e["depth"]["rel_l2"],
            e["persistence"]["depth"]["rel_l2"],
            e["grid_depth"]["rel_l2"],
        )
    (e4, _, _), (e16, p16, g16) = errors[4096], errors[16384]
    assert p16 == pytest.approx(0.0167, rel=0.02)  # the vortex adjusts by 1.7%
    assert e16 <= 1e-4, errors  # measured 5.8e-5 (against 128 x 128)
    assert e4 / e16 >= 16, errors  # measured 60x (order 5.9)
    assert g16 <= 1.5 * e16, errors  # the gridded depth holds the particles' accuracy


@pytest.mark.parametrize(
    "order, width", [(2, None), (4, None), (6, None), (8, None), (6, 3.0), (8, 3.0)]
)
def test_the_gridded_depth_holds_the_particles_accuracy(tmp_path, order, width):
    # kernels of order 4 and more have negative lobes; the Shepard-normalised grid depth
    # must stay within 1.5x of the particles' own error (measured 0.89x to 0.99x)
    extra = ["--set", f"kernel.width={width}"] if width else []
    run = tmp_path / "RUN"
    assert (
        cli(
            "run",
            ROOT / "experiments" / "demo.yaml",
            "-o",
            run,
            "-q",
            "--set",
            "particles.count=4096",
            "--set",
            "time.t_end=0.25",
            "--set",
            "loops=[]",
            "--set",
            f"kernel.order={order}",
            *extra,
        ).exit_code
        == 0
    )
    res = cli("analyze", run, "--reference", "analytic", "--format", "json")
    e = json.loads(res.stdout)["runs"][0]["error"]
    assert e["grid_depth"]["rel_l2"] <= 1.5 * e["depth"]["rel_l2"], e

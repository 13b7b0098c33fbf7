"""Lattice instabilities: predicted by the lattice's dynamical matrix, observed in runs, and
warned about before a run (the plan's accuracy report)."""

import math

import numpy as np
import pytest

from sphswe_cli import core
from tests.helpers import cli


def observed_growth(lattice, kernel, support, n=24, efolds=12.0, seed=3):
    """Fit the growth rate of a tiny random displacement on a perfect lattice at rest."""
    if lattice == "hex":
        Lx, Ly = core.hex_box(n, n, 1.0)
        pos = core.hex_lattice(n, n, Lx, Ly)
    else:
        Lx = Ly = float(n)
        pos = core.square_lattice(n, n, Lx, Ly)
    N = pos.shape[0]
    k = core.make_kernel(kernel, support * core.mean_spacing(N, Lx, Ly))
    a1, a2 = core.lattice_vectors(lattice, Lx, Ly, n, n)
    modes = core.LatticeModes(k, a1, a2, 1.0, 1.0)
    rate = modes.growth_rate(0.0)
    pos = pos + 1e-9 * np.random.default_rng(seed).standard_normal(pos.shape)
    model = core.Model(Lx=Lx, Ly=Ly, kernel=k, c0=1.0)
    state = core.State.from_arrays(pos, np.zeros_like(pos), np.full(N, Lx * Ly / N), box=(Lx, Ly))
    dt = 0.05 / modes.omega_max
    stepper = core.Stepper(model, state, dt=dt)
    steps = int(efolds / rate / dt / 40) + 1
    t, amp = [], []
    for _ in range(40):
        stepper.step(steps)
        t.append(state.t)
        amp.append(math.log(np.sqrt(np.mean(state.u**2 + state.v**2))))
    half = len(t) // 2
    return rate, float(np.polyfit(t[half:], amp[half:], 1)[0])


@pytest.mark.parametrize(
    "lattice,kernel,support",
    [("hex", "wendland_c2", 3.0), ("square", "wendland_c2", 2.5), ("hex", "imq", 2.5)],
)
def test_predicted_growth_is_observed(lattice, kernel, support):
    predicted, observed = observed_growth(lattice, kernel, support)
    assert predicted > 0
    assert observed == pytest.approx(predicted, rel=0.2), (predicted, observed)


UNSTABLE = [
    ("hex", "wendland_c2", s)
    for s in (2.0, 2.1, 2.2, 2.9, 3.0, 3.1, 3.2, 3.8, 3.9, 4.0, 4.1, 4.8, 4.9, 5.0)
] + [("square", "wendland_c2", 2.5), ("hex", "imq", 2.5)]


@pytest.mark.parametrize("lattice,kernel,support", UNSTABLE)
def test_the_warning_fires_for_unstable_lattices(tmp_path, lattice, kernel, support):
    res = cli(
        "validate",
        _rest(tmp_path),
        "--set",
        f"particles.lattice={lattice}",
        "--set",
        f"kernel.type={kernel}",
        "--set",
        f"kernel.support={support}",
    )
    assert res.exit_code == 0, res.output
    assert "is linearly unstable" in res.stderr, res.stderr


def _rest(tmp_path):
    p = tmp_path / "rest.yaml"
    p.write_text("particles:\n  count: 4096\ntime:\n  steps: 200\n")
    return p


def test_no_warning_for_the_defaults(tmp_path):
    from pathlib import Path

    experiments = Path(__file__).resolve().parents[2] / "experiments"
    for path in sorted(experiments.glob("*.yaml")) + [experiments / "tradeoff" / "vortex.yaml"]:
        res = cli("validate", path)
        assert res.exit_code == 0, res.output
        assert "warning" not in res.stderr, (path.name, res.stderr)


def test_strict_turns_warnings_into_exit_2(tmp_path):
    path = _rest(tmp_path)
    args = ("--set", "particles.lattice=square", "--set", "kernel.type=wendland_c2")
    res = cli("run", path, "-o", tmp_path / "RUN", "--strict", *args)
    assert res.exit_code == 2 and "is linearly unstable" in res.stderr
    assert not (tmp_path / "RUN").exists() and not (tmp_path / "RUN.partial").exists()
    res = cli("run", path, "-o", tmp_path / "RUN", "-q", *args)
    assert res.exit_code == 0 and "warning: the square lattice" in res.stderr  # even with -q
    import netCDF4

    with netCDF4.Dataset(tmp_path / "RUN" / "diagnostics.nc") as ds:
        assert "is linearly unstable" in ds.getncattr("warnings")

"""Warnings that mean what they say: every preset at its defaults, with each kernel that
can hold a small anomaly (the periodic kernels and the cut Gaussian), passes
``sphswe validate --strict``, but for the cut Gaussian on the shear layer, which it does not
resolve; the compact kernels and the cut IMQ draw only the warnings that their measured
ripple, lattice instability, cut-off or width earn on every preset (docs/model.md §8)."""

import pytest

from sphswe_cli.presets import PRESETS
from tests.helpers import cli

CLEAN = ("periodic_gaussian", "periodic_imq", "gaussian")
#: the warnings a compact or cut kernel may draw at its defaults, each a measured fact
EARNED = (
    "ripples the depth by",
    "is linearly unstable",
    "is cut where it is still",
    "still holds a feature to",
)


def _validate(tmp_path, preset, kernel):
    scen = tmp_path / f"{preset}.yaml"
    res = cli("init", preset, "-o", scen)
    assert res.exit_code == 0, res.output
    return cli("validate", scen, "--strict", "--set", f"kernel.type={kernel}")


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("kernel", CLEAN)
def test_every_preset_passes_strict_with_the_kernels_that_hold_it(tmp_path, preset, kernel):
    res = _validate(tmp_path, preset, kernel)
    if (preset, kernel) == ("shear_layer", "gaussian"):  # its layer of 3.2 spacings
        assert res.exit_code == 2 and "still holds a feature to" in res.stderr, res.stderr
        return
    assert res.exit_code == 0, res.stderr


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("kernel", ["wendland_c2", "wendland_c4", "cubic_spline", "imq"])
def test_the_other_kernels_draw_only_earned_warnings(tmp_path, preset, kernel):
    res = _validate(tmp_path, preset, kernel)
    warnings = [line for line in res.stderr.splitlines() if line.startswith("sphswe: warning")]
    assert res.exit_code in (0, 2) and "Traceback" not in res.stderr
    assert (res.exit_code == 2) == bool(warnings)
    for w in warnings:
        assert any(e in w for e in EARNED), w
        assert "cost more than the direct ones" not in w

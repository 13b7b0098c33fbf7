"""The plan's physical scales, with units, and the warnings they earn: g given in the
wrong unit, a feature the kernel does not resolve, an expression that does not join across
the periodic edges (docs/running.md)."""

import json

from tests.helpers import cli

VORTEX = """\
domain:
  Lx: 2000.0
  Ly: 2000.0
  length_unit: km
physics:
  c0: {c0}
  f0: 1.0e-4
initial:
  preset: balanced_vortex
"""


def _plan(tmp_path, text, *sets):
    scen = tmp_path / "s.yaml"
    scen.write_text(text)
    res = cli("validate", scen, *sum((["--set", s] for s in sets), []))
    assert res.exit_code == 0, res.output
    js = cli("validate", scen, "--json", *sum((["--set", s] for s in sets), []))
    return res.stderr, json.loads(js.stdout)["plan"]


def test_validate_prints_the_scales_with_units(tmp_path):
    err, plan = _plan(tmp_path, VORTEX.format(c0=0.00981))
    s = plan["scales"]
    c = (0.00981 * 1.0) ** 0.5  # km s-1: sqrt(g H), H the mean depth (1 km less the low)
    assert abs(s["wave_speed"][0] / c - 1) < 2e-3 and s["wave_speed"][1] == "km s-1"
    assert abs(s["deformation_radius"][0] - s["wave_speed"][0] / 1e-4) < 1e-9 * c / 1e-4
    assert s["inertial_period"] == [2 * 3.141592653589793 / 1e-4, "s"]
    # the vortex of radius R = 200 km: its depth's feature 1.17 R, its velocity's about 0.6 R
    assert s["feature_length"][1] in ("km (depth)", "km (u)", "km (v)")
    assert 0.5 * 200.0 < s["feature_length"][0] < 1.2 * 200.0
    assert "scales.deformation_radius: " in err and " km\n" in err
    assert "looks like g" not in err


def test_g_in_the_wrong_unit_is_warned_naming_the_number(tmp_path):
    err, _ = _plan(tmp_path, VORTEX.format(c0=9.81))
    assert "physics.c0=9.81 looks like g in m s-2" in err and "0.009807 km s-2" in err


def test_a_feature_the_kernel_does_not_resolve_is_warned_about(tmp_path):
    # the shear layer, 0.05 of the box thick, at 576 particles: 1.2 spacings, where the
    # default kernel holds 1.5
    scen = tmp_path / "shear.yaml"
    assert cli("init", "shear_layer", "-o", scen).exit_code == 0
    res = cli("validate", scen, "--set", "particles.count=576")
    assert "the initial u has a feature 0.0501 m long (1.2 mean spacings" in res.stderr
    res = cli("validate", scen)  # 4,096 particles: 3.2 spacings, resolved
    assert "has a feature" not in res.stderr


def test_an_expression_that_does_not_join_across_the_edges_is_warned_about(tmp_path):
    text = 'initial:\n  preset: null\n  depth: "1 + 0.01*tanh({x})"\n'
    err, _ = _plan(tmp_path, text.format(x="x"))
    assert (
        "initial.depth: the expression does not join across the box's x edges: it "
        "jumps by 0.00762" in err
    )
    err, _ = _plan(tmp_path, text.format(x="sin(2*pi*x)"))  # periodic
    assert "does not join" not in err


def test_the_lattice_warning_suggests_a_setting_that_it_checked(tmp_path):
    import re

    scen = tmp_path / "shear.yaml"
    assert cli("init", "shear_layer", "-o", scen).exit_code == 0
    for kernel in ("cubic_spline", "wendland_c2"):
        res = cli("validate", scen, "--set", f"kernel.type={kernel}", "--set", "kernel.support=3")
        if "linearly unstable" not in res.stderr:
            continue
        said = re.search(
            r"cluster; (kernel\.support=([\d.]+)|the default kernel \((\w+) at "
            r"([\d.]+) spacings\)) is stable on this lattice \(checked",
            res.stderr,
        )
        assert said, res.stderr
        sets = (
            ["--set", f"kernel.type={kernel}", "--set", f"kernel.support={said[2]}"]
            if said[2]
            else []
        )
        again = cli("validate", scen, *sets)
        assert again.exit_code == 0 and "linearly unstable" not in again.stderr, again.stderr
        break
    else:
        raise AssertionError("no kernel drew the lattice warning")

"""YAML 1.2 reading, the safe expression evaluator and the generated reference page."""

import pathlib
import re

import numpy as np
import pytest

from sphswe_cli.scenario import yaml12
from sphswe_cli.scenario.expressions import Expression, ExpressionError
from sphswe_cli.scenario.reference import render

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_yaml_1_2_core_schema():
    d = yaml12.load("a: 1e-3\nb: yes\nc: 3\nd: true\ne: ~\nf: 0x10\ng: .inf\nh: '3.6'\n")
    assert d == {
        "a": 0.001,
        "b": "yes",
        "c": 3,
        "d": True,
        "e": None,
        "f": 16,
        "g": float("inf"),
        "h": "3.6",
    }


def test_yaml_dump_round_trips_floats_exactly():
    rng = np.random.default_rng(0)
    data = {"v": [float(x) for x in rng.standard_normal(50) * 10.0 ** rng.integers(-300, 300, 50)]}
    data["w"] = [1e22, 1e-5, 0.1, 3.0, -0.0]
    assert yaml12.load(yaml12.dump(data)) == data


def test_expression_evaluates_numpy_math():
    e = Expression(
        "1 + 0.1*exp(-((x-Lx/2)**2 + (y-Ly/2)**2)/0.01) + where(x < 0.5, 1, 0)",
        {"Lx": 1.0, "Ly": 1.0},
    )
    out = e(np.array([0.5, 0.0]), np.array([0.5, 0.0]))
    assert out == pytest.approx([1.1, 2.0 + 0.1 * np.exp(-50)])


def test_expressions_have_erf_and_mod():
    """A smooth front (erf, checked against math.erf) and periodic wrapping (mod)."""
    import math

    e = Expression("erf((x - 0.5) / 0.1) + mod(y - 0.75, Ly)", {"Lx": 1.0, "Ly": 1.0})
    x, y = np.array([0.5, 0.6, 0.2]), np.array([0.75, 0.25, 1.0])
    want = [math.erf((a - 0.5) / 0.1) + (b - 0.75) % 1.0 for a, b in zip(x, y)]
    assert e(x, y) == pytest.approx(want, abs=1e-15)
    with pytest.raises(ExpressionError, match="mod"):
        Expression("mod(x, 1, x)")(np.zeros(2), np.zeros(2))


@pytest.mark.parametrize(
    "text,words",
    [
        ("__import__('os').system('true')", "not allowed"),
        ("x.__class__", "attribute access"),
        ("(lambda: 1)()", "not allowed"),
        ("x[0]", "Subscript"),
        ("open('f')", "'open' is not allowed"),
        ("sin(x, out=x)", "keyword"),
        ("'a' + 'b'", "only numbers"),
        ("np.sin(x)", "attribute access"),
        ("[x for x in y]", "ListComp"),
        ("x if y else 0", "IfExp"),
        ("x & y", "BitAnd"),
        ("1 < x < 2", "single"),
        ("True + x", "only numbers"),
    ],
)
def test_expression_refuses_everything_else(text, words):
    with pytest.raises(ExpressionError, match=None) as err:
        Expression(text)(np.zeros(2), np.zeros(2))
    assert words in str(err.value)


def test_expression_non_finite_values_are_refused():
    with pytest.raises(ExpressionError, match="non-finite"):
        Expression("1/x")(np.array([0.0]), np.array([0.0]))


def test_reference_page_is_generated_from_the_schema():
    page = (ROOT / "docs" / "scenario.md").read_text()
    assert page == render() + "\n", "docs/scenario.md is stale: run 'make docs'"
    for key in (
        "`physics.c0`",
        "`time.dt`",
        "`output.every_time`",
        "`kernel.support`",
        "### `balanced_vortex`",
    ):
        assert key in page
    # every table row has its four cells on one line (no unescaped pipe, no line break in
    # a default), and the preset defaults read as dotted keys
    rows = [line for line in page.splitlines() if line.startswith("| `")]
    assert len(rows) > 80
    for row in rows:
        assert len(re.findall(r"(?<!\\)\|", row)) == 5, row
    assert "Preset defaults: `physics.f0: 1.0`, `time.steps: 400`" in page
    assert "| `output.particle_fields` |" in page and "`[x, y, u, v, depth]`" in page


@pytest.mark.parametrize("thickness", [0.02, 0.05, 0.25, 1.0])
def test_shear_layer_is_periodic_and_balanced_at_every_thickness(thickness):
    from sphswe_cli.presets import shear_layer
    from sphswe_cli.scenario.resolve import resolve

    sc, params = resolve(
        {
            "physics": {"f0": 2.0, "c0": 1.5},
            "initial": {"preset": "shear_layer", "params": {"thickness": thickness}},
        }
    )
    depth, velocity = shear_layer.fields(params, sc)
    y = np.linspace(0.0, sc.domain.Ly, 4001)
    x = np.full_like(y, 0.3)
    h, (u, v) = depth(x, y), velocity(x, y)
    dy = y[1] - y[0]
    shifted = depth(x, y + sc.domain.Ly), velocity(x, y + sc.domain.Ly)
    for f, g in ((h, shifted[0]), (u, shifted[1][0]), (v, shifted[1][1])):  # one period on
        assert np.max(np.abs(f - g)) < 1e-12
    # geostrophic balance of the mean jets: f0 u = -c0 dh/dy (second-order differences)
    u_mean = velocity(np.zeros_like(y), y)[0]
    dhdy = np.gradient(h, dy)
    assert (
        np.max(np.abs(sc.physics.f0 * u_mean + sc.physics.c0 * dhdy)[1:-1])
        < 1e-4 * sc.physics.f0 * params.U
    )
    assert abs(h[:-1].mean() - params.H) < 1e-12

"""Bad input, end to end through the CLI: exit 2, a message naming the key or value, no
traceback, and no run directory created or changed."""

import pytest

from tests.helpers import SMALL, cli, tree

NOT_A_MAPPING = "- a\n- b\n"

CASES = [
    # id, scenario text (None: the small valid one), extra args, expected words
    ("malformed-yaml", "domain: [1, 2\n", [], ["malformed YAML", "line"]),
    ("not-a-mapping", NOT_A_MAPPING, [], ["mapping of sections"]),
    ("unknown-section", SMALL + "physic:\n  c0: 1\n", [], ["physic", "did you mean 'physics'"]),
    (
        "unknown-key",
        SMALL + "physics:\n  c00: 1\n",
        [],
        ["physics.c00", "did you mean 'physics.c0'"],
    ),
    ("wrong-type-text", SMALL + "physics:\n  c0: abc\n", [], ["physics.c0", "'abc'"]),
    ("wrong-type-bool", SMALL + "domain:\n  Lx: true\n", [], ["domain.Lx", "True"]),
    ("quoted-number", SMALL + "physics:\n  f0: '1.0'\n", [], ["physics.f0", "'1.0'"]),
    ("negative-dt", None, ["--set", "time.dt=-1e-3"], ["time.dt", "greater than 0"]),
    ("zero-dt", None, ["--set", "time.dt=0"], ["time.dt", "greater than 0"]),
    ("zero-c0", None, ["--set", "physics.c0=0"], ["physics.c0", "greater than 0"]),
    ("negative-c0", None, ["--set", "physics.c0=-2"], ["physics.c0", "-2"]),
    (
        "negative-spacing",
        None,
        ["--set", "particles.count=null", "--set", "particles.spacing=-0.1"],
        ["particles.spacing", "-0.1"],
    ),
    (
        "zero-spacing",
        None,
        ["--set", "particles.count=null", "--set", "particles.spacing=0"],
        ["particles.spacing"],
    ),
    (
        "count-and-spacing",
        None,
        ["--set", "particles.spacing=0.05"],
        ["particles.count", "particles.spacing"],
    ),
    (
        "support-too-large",
        None,
        ["--set", "kernel.type=gaussian", "--set", "kernel.support=12"],
        ["kernel.support=12", "half the shorter box side"],
    ),
    (
        "too-few-neighbours",
        None,
        ["--set", "kernel.support=1.2"],
        ["kernel.support=1.2", "neighbours"],
    ),
    (
        "unknown-preset",
        None,
        ["--set", "initial.preset=gausian_bump"],
        ["gausian_bump", "did you mean 'gaussian_bump'"],
    ),
    (
        "unknown-preset-param",
        None,
        ["--set", "initial.preset=gaussian_bump", "--set", "initial.params.amplitudee=0.2"],
        ["initial.params.amplitudee", "did you mean 'initial.params.amplitude'"],
    ),
    (
        "bad-expression",
        SMALL + "initial:\n  preset: null\n  depth: '1 +'\n",
        [],
        ["initial.depth", "cannot parse"],
    ),
    (
        "forbidden-import",
        SMALL + "initial:\n  preset: null\n  depth: \"__import__('os')\"\n",
        [],
        ["initial.depth", "'__import__' is not allowed"],
    ),
    (
        "attribute-access",
        SMALL + "initial:\n  preset: null\n  depth: '1 + x.real'\n",
        [],
        ["initial.depth", "attribute access", ".real"],
    ),
    (
        "unknown-name",
        SMALL + "initial:\n  preset: null\n  depth: '1 + z'\n",
        [],
        ["initial.depth", "unknown name 'z'"],
    ),
    (
        "negative-depth",
        SMALL + "initial:\n  preset: null\n  depth: '-1 + 0*x'\n",
        [],
        ["initial depth must be positive"],
    ),
    (
        "preset-and-expression",
        SMALL + "initial:\n  preset: rest\n  depth: '1'\n",
        [],
        ["initial", "not both"],
    ),
    (
        "bad-set-path",
        None,
        ["--set", "physics.c00=1"],
        ["physics.c00", "did you mean 'physics.c0'"],
    ),
    ("bad-set-value", None, ["--set", "time.dt=abc"], ["time.dt", "'abc'"]),
    ("set-without-equals", None, ["--set", "time.dt"], ["KEY=VALUE"]),
    ("set-into-a-value", None, ["--set", "physics.c0.x=1"], ["physics.c0", "not a section"]),
    ("bad-momentum", None, ["--set", "momentum=3.8"], ["momentum", "'3.8'"]),
    ("jitter-too-large", None, ["--set", "particles.jitter=0.7"], ["particles.jitter", "0.7"]),
    (
        "width-for-wendland",
        None,
        ["--set", "kernel.type=wendland_c2", "--set", "kernel.width=1"],
        ["kernel.width", "gaussian"],
    ),
    (
        "every-time-not-whole",
        None,
        [
            "--set",
            "time.dt=0.01",
            "--set",
            "output.every_steps=null",
            "--set",
            "output.every_time=0.015",
        ],
        ["output.every_time=0.015", "whole number of steps"],
    ),
    (
        "dt-beyond-stability",
        None,
        ["--set", "time.dt=1.0"],
        ["dt=1", "unstable", "largest stable dt"],
    ),
    (
        "expression-20000-terms",
        SMALL + "initial:\n  preset: null\n  depth: '1" + "+1e-6*x" * 20000 + "'\n",
        [],
        ["initial.depth", "longer than the 10000 allowed"],
    ),
    (
        "expression-too-deep",
        SMALL + "initial:\n  preset: null\n  depth: '1" + "+x" * 450 + "'\n",
        [],
        ["initial.depth", "nests 452 levels deep"],
    ),
    (
        "time-unit-unknown",
        None,
        ["--set", "domain.time_unit=foo"],
        ["domain.time_unit", "'foo' is not a UDUNITS unit"],
    ),
    (
        "time-unit-a-length",
        None,
        ["--set", "domain.time_unit=m"],
        ["domain.time_unit", "not a time"],
    ),
    (
        "length-unit-a-time",
        None,
        ["--set", "domain.length_unit=s"],
        ["domain.length_unit", "not a length"],
    ),
    (
        "unit-a-product",
        None,
        ["--set", "domain.time_unit=10 s"],
        ["domain.time_unit", "single unit"],
    ),
    ("dt-infinite", None, ["--set", "time.dt=1e400"], ["time.dt", "finite"]),
    ("c0-nan", None, ["--set", "physics.c0=.nan"], ["physics.c0", "finite"]),
    ("f0-overflow", None, ["--set", "physics.f0=1e308"], ["physics.f0", "overflow"]),
    (
        "count-beyond-memory",
        None,
        ["--set", "particles.count=1000000000000"],
        ["particles.count", "GiB"],
    ),
    (
        "dt-in-resonance-band",
        None,
        [
            "--set",
            "time.dt=0.015",
            "--set",
            "physics.f0=206.67",
            "--set",
            "kernel.type=wendland_c2",
            "--set",
            "time.scheme=verlet",
        ],
        ["unstable", "f0*dt = 3.1", "resonance band", "largest stable dt"],
    ),
    (
        "too-strong-high",
        None,
        ["--set", "initial.preset=balanced_vortex", "--set", "initial.params.amplitude=5"],
        ["gradient-wind"],
    ),
    ("bad-threads", None, ["--threads", "0"], ["--threads 0"]),
    ("missing-file", "MISSING", [], ["does not exist"]),
    (
        "tracer-loop-with-3.7",
        SMALL + "momentum: '3.7'\nloops:\n  - kind: tracer\n",
        [],
        ["loops[0]", "tracer loop needs momentum '3.6'", "(3.7)"],
    ),
    (
        "loops-with-rk4",
        SMALL + "loops:\n  - kind: particles\n",
        ["--set", "time.scheme=rk4"],
        ["loops", "splitting scheme", "rk4"],
    ),
    (
        "loop-shape-without-size",
        SMALL + "loops:\n  - shape: rectangle\n",
        [],
        ["loops.0", "rectangle", "size"],
    ),
    (
        "unknown-loop-key",
        SMALL + "loops:\n  - radus: 0.1\n",
        [],
        ["loops.0.radus", "did you mean 'loops.0.radius'"],
    ),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_exit_2_names_the_problem_and_writes_nothing(tmp_path, case):
    _, text, extra, words = case
    path = tmp_path / "scenario.yaml"
    if text != "MISSING":
        path.write_text(SMALL if text is None else text)
    run = tmp_path / "RUN"
    res = cli("run", path, "-o", run, "-q", *extra)
    assert res.exit_code == 2, (res.output, res.exception)
    assert "Traceback" not in res.output
    msg = res.stderr
    assert msg.startswith("sphswe: error: ") and msg.count("\n") == 1  # one paragraph
    for w in words:
        assert w in msg, (w, msg)
    assert not run.exists() and not (tmp_path / "RUN.partial").exists()


def test_bad_input_also_fails_validate(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(SMALL + "physics:\n  c00: 1\n")
    res = cli("validate", path)
    assert res.exit_code == 2 and "did you mean 'physics.c0'" in res.stderr
    assert res.stdout == ""


def test_existing_run_is_not_touched_without_overwrite(tmp_path, small_yaml):
    run = tmp_path / "RUN"
    assert cli("run", small_yaml, "-o", run, "-q").exit_code == 0
    before = tree(run)
    res = cli("run", small_yaml, "-o", run, "-q", "--set", "physics.c0=2")
    assert res.exit_code == 2 and "already exists" in res.stderr and "--overwrite" in res.stderr
    assert tree(run) == before
    again = cli("run", small_yaml, "-o", run, "-q", "--overwrite", "--set", "physics.c0=2")
    assert again.exit_code == 0 and tree(run) != before


@pytest.mark.parametrize("where", ["parent-is-a-file", "grandparent-is-a-file"])
def test_unwritable_output_is_refused(tmp_path, small_yaml, where):
    # (missing parent folders are created: tests/cli/test_run.py; read-only: test_disk.py)
    (tmp_path / "file").write_text("x")
    out = (
        tmp_path / "file" / "RUN"
        if where == "parent-is-a-file"
        else tmp_path / "file" / "sub" / "RUN"
    )
    res = cli("run", small_yaml, "-o", out, "-q")
    assert res.exit_code == 2 and "cannot write" in res.stderr and "Traceback" not in res.output
    assert not out.exists()


def test_init_refuses_to_overwrite_and_unknown_preset(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("keep")
    res = cli("init", "rest", "-o", p)
    assert res.exit_code == 2 and "exists" in res.stderr and p.read_text() == "keep"
    res = cli("init", "vortex")
    assert res.exit_code == 2 and "unknown preset" in res.stderr

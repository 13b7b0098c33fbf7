"""Hostile input names its culprit: a key given twice, an expression that would write into
its coordinates, a number that overflows while the run is planned, text the files cannot
hold. Each is refused with exit 2 and a one-paragraph message naming the key (and, for a
duplicate, both of its lines), no traceback, and nothing written."""

import numpy as np
import pytest
import yaml

from sphswe_cli.scenario import yaml12
from tests.helpers import SMALL, cli

EXPRESSIONS = SMALL + "initial:\n  preset: null\n  depth: '1 + 0.1*sin(2*pi*x)'\n"
LOOPS = """\
loops:
- kind: particles
  radius: 0.2
- kind: particles
  shape: ellipse
  semi_axes: [0.2, 0.1]
  angle: 0.3
"""


def refused(tmp_path, text, *args, words=(), command="run"):
    """Run ``command`` on the scenario ``text`` (None: no file, ``args`` name it); assert
    exit 2, one paragraph naming every one of ``words``, no traceback, nothing written.
    Returns the message."""
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    out = tmp_path / "RUN"
    extra = ["-o", out, "-q"] if command == "run" else []
    res = cli(command, path, *extra, *args)
    assert res.exit_code == 2, (res.output, res.exception)
    assert "Traceback" not in res.output
    msg = res.stderr
    assert msg.startswith("sphswe: error: ") and msg.count("\n") == 1, msg  # one paragraph
    for w in words:
        assert w in msg, (w, msg)
    assert not out.exists() and not (tmp_path / "RUN.partial").exists()
    if command == "run":
        assert res.stdout == ""
    return msg


def _balanced_vortex_with_loops():
    res = cli("init", "balanced_vortex")
    assert res.exit_code == 0, res.output
    assert "loops: []\n" in res.stdout
    return res.stdout.replace("loops: []\n", LOOPS)


def _block_keys(text):
    """``(line index, column, dotted path)`` of every key of a block mapping in ``text``
    (flow mappings, written on one line, are left out)."""
    out = []
    stack = [(yaml.compose(text, Loader=yaml12.Loader12), ())]
    while stack:
        node, path = stack.pop()
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                if node.flow_style:
                    continue
                out.append((key.start_mark.line, key.start_mark.column, path + (key.value,)))
                stack.append((value, path + (key.value,)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, path + (i,)) for i, item in enumerate(node.value))
    return sorted(out)


def test_a_duplicate_key_at_every_depth_is_refused_naming_both_lines(tmp_path):
    text = _balanced_vortex_with_loops()
    lines = text.splitlines(keepends=True)
    keys = _block_keys(text)
    depths = {len(path) for _, _, path in keys}
    assert depths == {1, 2, 3}, depths  # sections, their keys, initial.params and loop keys
    assert ("loops", 1, "semi_axes") in {p for _, _, p in keys}
    (tmp_path / "ok.yaml").write_text(text)
    assert cli("validate", tmp_path / "ok.yaml").exit_code == 0
    for i, col, path in keys:
        # the key's own line, again, right after it: for a key whose value is a block
        # (a section, a list) only its header, which then holds null
        copy = " " * col + lines[i][col:]
        bad = "".join(lines[: i + 1] + [copy] + lines[i + 1 :])
        refused(
            tmp_path,
            bad,
            command="validate",
            words=[f"duplicate key {yaml12.dotted(path)!r}", f"lines {i + 1} and {i + 2}"],
        )
    # and a run of one of them writes nothing
    i, col, path = next(k for k in keys if k[2] == ("loops", 1, "semi_axes"))
    bad = "".join(lines[: i + 1] + [" " * col + lines[i][col:]] + lines[i + 1 :])
    refused(tmp_path, bad, words=["'loops[1].semi_axes'", f"lines {i + 1} and {i + 2}"])


@pytest.mark.parametrize(
    "text,args,words",
    [
        # a flow mapping in the file: one line, so the columns too
        (
            SMALL + "initial:\n  preset: gaussian_bump\n  params: {H: 1.0, width: 0.1, H: 2.0}\n",
            [],
            ["'initial.params.H'", "line 12, columns 12 and 32"],
        ),
        # 1 and 0x1 are the same integer key
        (
            SMALL + "initial:\n  preset: gaussian_bump\n  params:\n    1: a\n    0x1: b\n",
            [],
            ["'initial.params.0x1'", "lines 13 and 14"],
        ),
        # in a --set value that is a flow mapping: the --set item and the key's full path
        (
            SMALL,
            [
                "--set",
                "initial.preset=gaussian_bump",
                "--set",
                "initial.params={amplitude: 0.1, amplitude: 0.2}",
            ],
            [
                "--set 'initial.params={amplitude: 0.1, amplitude: 0.2}'",
                "'initial.params.amplitude'",
                "columns 2 and 18",
            ],
        ),
        (
            SMALL,
            ["--set", "loops=[{kind: particles, radius: 0.1, radius: 0.2}]"],
            ["'loops[0].radius'", "--set 'loops="],
        ),
    ],
)
def test_duplicate_keys_in_flow_mappings_and_set_values(tmp_path, text, args, words):
    refused(tmp_path, text, *args, words=words)


def test_the_same_key_set_twice_on_the_command_line_is_last_wins(tmp_path, small_yaml):
    res = cli("validate", small_yaml, "--set", "time.steps=3", "--set", "time.steps=5")
    assert res.exit_code == 0, res.output
    assert yaml12.load(res.stdout)["time"]["steps"] == 5


def test_duplicate_keys_in_a_sweep_file_and_its_base(tmp_path):
    (tmp_path / "base.yaml").write_text(SMALL + "time:\n  steps: 4\n")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        "base: base.yaml\ngrid:\n  product:\n    physics.f0: [1.0, 2.0]\n    physics.f0: [3.0]\n"
    )
    res = cli("sweep", sweep, "-o", tmp_path / "OUT")
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    assert "duplicate key 'grid.product.physics.f0' (lines 4 and 5)" in res.stderr
    assert not (tmp_path / "OUT").exists()
    sweep.write_text("base: base.yaml\ngrid:\n  product:\n    physics.f0: [1.0, 2.0]\n")
    (tmp_path / "base.yaml").write_text(SMALL + "particles:\n  count: 500\n")
    res = cli("sweep", sweep, "-o", tmp_path / "OUT")
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    assert "duplicate key 'particles'" in res.stderr and "lines 2 and 10" in res.stderr
    assert not (tmp_path / "OUT").exists()


@pytest.mark.parametrize(
    "key,expression,words",
    [
        ("depth", "1 + 0*sin(x, x)", ["sin() takes 1 argument, 2 given"]),
        (
            "depth",
            "1 + 0*minimum(x, 0, x)",
            ["minimum() takes 2 arguments, 3 given", "output array"],
        ),
        ("depth", "1 + 0*hypot(x, y, y)", ["hypot() takes 2 arguments"]),
        ("u", "0*sin(x, out=x)", ["keyword arguments (out=)"]),
        ("v", "0*exp(x, where=x > 0)", ["keyword arguments (where=)"]),
        ("depth", "1 + 0*where(x < 0.5, 1, 2, x)", ["where() takes 3 arguments, 4 given"]),
        ("depth", "1 + 0*sin(*x)", ["Starred is not allowed"]),
    ],
)
def test_an_expression_cannot_write_into_its_coordinates(tmp_path, key, expression, words):
    text = EXPRESSIONS.replace(
        "  depth: '1 + 0.1*sin(2*pi*x)'\n",
        "  depth: '1 + 0.1*sin(2*pi*x)'\n" if key != "depth" else "",
    )
    text += f"  {key}: '{expression}'\n"
    refused(tmp_path, text, words=[f"initial.{key}:", *words])


def test_expressions_see_read_only_coordinates_and_leave_the_callers_arrays_alone():
    from sphswe_cli.scenario.expressions import Expression, _read_only

    x, y = np.linspace(0.0, 1.0, 5), np.zeros(5)
    before = x.copy()
    out = Expression("1 + sin(x) + y")(x, y)
    assert np.array_equal(x, before) and x.flags.writeable and out.flags.writeable
    view = _read_only(x)
    with pytest.raises(ValueError, match="read-only"):
        np.sin(view, out=view)
    assert np.array_equal(x, before)


BIG_INT = "18446744073709551616"  # 2**64


@pytest.mark.parametrize(
    "text,args,words",
    [
        (SMALL, ["--set", "time.cfl=1e308"], ["time.cfl=1e+308", "overflow"]),
        (SMALL, ["--set", "time.cfl=5e-324"], ["time.cfl=4.94066e-324", "dt=0.0"]),
        (SMALL, ["--set", "kernel.width=1e-300"], ["kernel.width=1e-300"]),
        (
            SMALL,
            ["--set", "kernel.type=gaussian", "--set", "kernel.width=1e-30"],
            ["kernel.width=1e-30", "normalised"],
        ),
        (
            SMALL,
            ["--set", "kernel.type=gaussian", "--set", "kernel.width=0.1"],
            ["kernel.width=0.1", "so narrow"],
        ),
        (SMALL, ["--set", "kernel.width=1e-30"], ["kernel.width=1e-30", "Fourier modes"]),
        (SMALL, ["--set", "kernel.width=1e6"], ["kernel.width=1e+06", "flat"]),
        (
            SMALL.replace("  steps: 20\n", f"  steps: {BIG_INT}\n"),
            [],
            [f"time.steps: {BIG_INT} is an integer beyond 64 bits"],
        ),
        (SMALL, ["--set", f"time.steps={BIG_INT}"], ["--set time.steps", "beyond 64 bits"]),
        (
            SMALL,
            ["--set", f"initial.params={{H: {BIG_INT}}}"],
            ["--set initial.params.H", "beyond 64 bits"],
        ),
        (
            SMALL,
            ["--set", "particles.interpolate_tolerance=1e-300"],
            ["particles.interpolate_tolerance=1e-300", "rounding"],
        ),
        (SMALL, ["--set", "kernel.type=imq", "--set", "kernel.c=1e308"], ["kernel.c=1e+308"]),
        (SMALL, ["--set", "kernel.type=imq", "--set", "kernel.c=1e20"], ["kernel.c=1e+20", "flat"]),
        (SMALL, ["--set", "kernel.type=imq", "--set", "kernel.c=1e3"], ["kernel.c=1000", "flat"]),
        (
            SMALL,
            ["--set", "kernel.type=imq", "--set", "kernel.c=1e-20"],
            ["kernel.c=1e-20", "so narrow"],
        ),
        (
            SMALL,
            ["--set", "kernel.type=imq", "--set", "kernel.c=1e4", "--set", "precision=float32"],
            ["kernel.c=10000", "float32 rounding"],
        ),
        (
            SMALL,
            ["--set", "kernel.type=periodic_imq", "--set", "kernel.c=1e20"],
            ["kernel.c=1e+20", "flat across the box"],
        ),
        (
            SMALL,
            ["--set", "kernel.type=periodic_gaussian", "--set", "kernel.width=1e3"],
            ["kernel.width=1000", "flat across the box"],
        ),
        (
            SMALL,
            ["--set", "kernel.type=periodic_gaussian", "--set", "kernel.support=1e15"],
            ["kernel.support=1e+15", "longer side"],
        ),
        (
            SMALL,
            ["--set", "kernel.evaluation=spectral", "--set", "kernel.support=1e15"],
            ["kernel.support=1e+15", "longer side"],
        ),
        (SMALL, ["--set", "physics.f0=1e308"], ["physics.f0=1e+308", "overflow"]),
        (SMALL, ["--set", "domain.Lx=5e-324"], ["domain.Lx=4.94066e-324", "overflow"]),
        (SMALL, ["--set", "domain.Lx=1e308"], ["domain.Lx", "sides are too unequal"]),
        (
            SMALL,
            ["--set", "particles.count=null", "--set", "particles.spacing=1e308"],
            ["particles.spacing=1e+308", "overflow"],
        ),
        (
            SMALL,
            ["--set", "time.steps=null", "--set", "time.t_end=1e308"],
            ["time.t_end=1e+308", "steps"],
        ),
        # a depth whose energy underflows (the run would divide by an initial energy of 0)
        (
            SMALL,
            ["--set", "initial.params.H=1e-200", "--set", "particles.masses=lattice"],
            ["initial.params.H=1e-200", "energy underflows"],
        ),
        (
            SMALL,
            ["--set", "initial.params.H=1e200"],
            ["initial.params.H=1e+200", "energy overflows"],
        ),
        (
            SMALL,
            ["--set", "initial.preset=balanced_vortex", "--set", "initial.params.radius=1e-308"],
            ["initial.params.radius=1e-308"],
        ),
        (
            SMALL + LOOPS,
            ["--set", "loops=[{kind: particles, radius: 1e30}]"],
            ["loops[0].radius=1e+30"],
        ),
    ],
)
def test_every_overflow_names_the_key_that_produced_it(tmp_path, text, args, words):
    refused(tmp_path, text, *args, words=words, command="validate")
    if args == ["--set", "time.cfl=1e308"]:  # and a run writes nothing
        refused(tmp_path, text, *args, words=words)


def test_an_unreachable_interpolate_tolerance_is_named_not_the_kernel():
    from sphswe_cli import core, initial

    n = 20
    pos = core.square_lattice(n, n, 1.0, 1.0)
    model = core.Model(Lx=1.0, Ly=1.0, kernel=core.make_kernel("gaussian", 4.0 / n), c0=1.0)
    target = np.ones(pos.shape[0])
    with pytest.raises(initial.InitialStateError) as err:  # below the schema's bound
        initial.interpolated_masses(model, pos, target, target / pos.shape[0], 1e-300)
    msg = str(err.value)
    assert "particles.interpolate_tolerance=1e-300" in msg and "rounding floor" in msg


@pytest.mark.parametrize(
    "text,args,words",
    [
        (
            SMALL.replace("name: small test", 'name: "\\ud800"'),
            [],
            ["name:", "'\\ud800'", "surrogate"],
        ),
        (SMALL, ["--set", "name=a\udcff"], ["name:", "surrogate"]),  # a byte that was not UTF-8
        (
            SMALL + 'loops:\n- kind: particles\n  name: "loop \\udc80"\n',
            [],
            ["loops[0].name:", "surrogate"],
        ),
        (
            SMALL + 'initial:\n  preset: gaussian_bump\n  params:\n    "\\ud83d": 1\n',
            [],
            ["initial.params:", "the key '\\ud83d'"],
        ),
        (SMALL.replace("name: small test", 'name: "a\\0b"'), [], ["name:", "NUL"]),
    ],
)
def test_text_the_files_cannot_hold_is_refused_naming_the_key(tmp_path, text, args, words):
    refused(tmp_path, text, *args, words=words, command="validate")
    refused(tmp_path, text, *args, words=words)


def test_a_line_break_the_reader_folds_round_trips_through_the_stored_scenario(tmp_path):
    # NEL (U+0085) written as it is would read back as a space: the run would differ
    data = {"name": "a\x85b", "loops": [{"name": "x\n\x85y "}]}
    assert yaml12.load(yaml12.dump(data)) == data


@pytest.mark.parametrize(
    "key,typo,meant",
    [
        ("kernel.type", "periodic_gausian", "periodic_gaussian"),
        ("time.scheme", "blanes_moan", "blanes_moan4"),
        ("remesh.masses", "corected", "corrected"),
    ],
)
def test_a_misspelt_choice_gets_a_did_you_mean(small_yaml, key, typo, meant):
    res = cli("validate", small_yaml, "--set", f"{key}={typo}")
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert f"{key}: input should be" in res.stderr and f"did you mean {meant!r}?" in res.stderr

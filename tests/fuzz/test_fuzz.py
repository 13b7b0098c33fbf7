"""Fuzzing the scenario input paths with hypothesis, end to end through the CLI.

Random YAML documents, mutated valid scenarios, random ``--set`` strings and random
expressions must never give a traceback, run code, write a file other than the named output,
hang or allocate without bound: every example exits 0 or 2 (3 for a run that goes unstable),
exit 2 with a one-line message. Each example runs in its own empty working directory, in a
worker process under a watchdog and an address-space cap (see ``harness.py``): ``sphswe
validate`` must leave that directory exactly as it was, ``sphswe run`` may only create its
``-o`` directory.

Example counts scale with ``SPHSWE_FUZZ_SCALE`` (``make fuzz`` sets 10).
"""

import copy
import json
import math
from fractions import Fraction

import pytest
import yaml
from hypothesis import currently_in_test_context, event, example, given, note
from hypothesis import strategies as st

from tests.fuzz.harness import (
    ALL_FIELD_NAMES,
    DOTTED_KEYS,
    FIELD_CHOICES,
    LITERAL_CHOICES,
    PRESET_NAMES,
    PRESET_PARAMS,
    SECTION_FIELDS,
    SENTINEL,
    TOP_KEYS,
    check_files,
    check_result,
    fuzz_settings,
    sandbox,
)
from tests.helpers import SMALL, tree

# the strategies' reprs (which hypothesis builds for its reports) are long, and harmless
pytestmark = pytest.mark.filterwarnings("ignore:Generating overly large repr")

# --------------------------------------------------------------------------------------
# valid scenarios to start from

#: every section set, a preset with parameters, two loops; runs in a fraction of a second
FULL = {
    "name": "fuzz base",
    "domain": {"Lx": 1.0, "Ly": 1.0, "length_unit": "m", "time_unit": "s"},
    "physics": {"c0": 1.0, "f0": 0.5},
    "particles": {
        "lattice": "hex",
        "count": 400,
        "jitter": 0.0,
        "placement": "lattice",
        "masses": "auto",
    },
    "kernel": {"type": "gaussian", "support": 6.0, "min_neighbours": 6.0},
    "momentum": "3.6",
    # (a bump wider than the kernel resolves at 400 particles: 4 spacings)
    "initial": {"preset": "gaussian_bump", "params": {"amplitude": 0.1, "width": 0.25}},
    "time": {"scheme": "verlet", "cfl": 0.25, "steps": 5},
    "output": {
        "every_steps": 5,
        "grid_size": [8, 8],
        "dtype": "float32",
        "particle_fields": ["u", "v", "depth"],
    },
    "diagnostics": {"every_steps": 1, "enstrophy": True},
    "checkpoint": {"every_steps": 5, "keep": 2},
    "loops": [
        {
            "name": "c",
            "kind": "tracer",
            "shape": "circle",
            "radius": 0.2,
            "n_points": 64,
            "max_points": 256,
        },
        {"kind": "particles", "shape": "rectangle", "size": [0.4, 0.3]},
    ],
    "seed": 1,
}
#: initial expressions instead of a preset, t_end and every_time instead of steps
EXPR = {
    "name": "fuzz expressions",
    "particles": {"count": 400},
    "kernel": {"type": "gaussian", "support": 5.0},
    "initial": {
        "preset": None,
        "depth": "1 + 0.1*sin(2*pi*x/Lx)",
        "u": "0.01*cos(2*pi*y/Ly)",
        "v": 0.0,
    },
    "time": {"dt": 0.01, "steps": None, "t_end": 0.05},
    "output": {"every_steps": None, "every_time": 0.05},
    "diagnostics": {"every_steps": 1},
    "loops": [{"kind": "particles", "shape": "ellipse", "semi_axes": [0.2, 0.1]}],
}
BASES = {"full": FULL, "expressions": EXPR, "small": yaml.safe_load(SMALL)}


def dump(doc):
    """YAML text of a document (PyYAML's safe dumper, no line folding)."""
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=math.inf)


# --------------------------------------------------------------------------------------
# values

EXTREMES = [
    0,
    1,
    -1,
    3,
    4,
    5,
    8,
    400,
    10**12,
    2**63,
    -(2**63),
    10**30,
    10**400,
    0.0,
    -0.0,
    0.5,
    1e-9,
    1e-300,
    5e-324,
    1e308,
    -1e308,
    1.7976931348623157e308,
    math.inf,
    -math.inf,
    math.nan,
    "",
    " ",
    "null",
    "~",
    "1e3",
    "3.6",
    "3.7",
    "abc",
    "x",
    "\n",
    "\x00",
    "é",
    "0x10",
    True,
    False,
    None,
    [],
    {},
    [1, 2],
    [0, 0],
    [2, 10**9],
    [[0, 0]],
]
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(),
    st.text(max_size=16),
    st.sampled_from(EXTREMES),
    st.sampled_from(LITERAL_CHOICES),
)
KEYS = st.one_of(st.sampled_from(ALL_FIELD_NAMES), st.text(max_size=12))
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
    max_leaves=12,
)


def _section_strategy(name):
    keys = st.sampled_from(SECTION_FIELDS[name])
    if name == "initial":
        params = st.dictionaries(st.sampled_from(PRESET_PARAMS) | KEYS, VALUES, max_size=4)
        fixed = {"preset": st.sampled_from(PRESET_NAMES) | VALUES, "params": params}
        return st.fixed_dictionaries({}, optional=fixed) | st.dictionaries(keys, VALUES)
    section = st.dictionaries(keys, VALUES, max_size=6)
    return st.lists(section, max_size=3) if name == "loops" else section


#: documents shaped like scenarios: real sections holding real keys with random values
SHAPED = st.fixed_dictionaries(
    {},
    optional={
        k: (_section_strategy(k) if k in SECTION_FIELDS else VALUES) | VALUES for k in TOP_KEYS
    },
)


def alias_bomb(depth, width, where):
    """A YAML document whose anchors expand to ``width ** depth`` leaves at ``where``
    (a dotted key), a few hundred bytes of text."""
    lines = ["lol:", f"  - &a0 [{', '.join(['1'] * width)}]"]
    for i in range(1, depth + 1):
        lines.append(f"  - &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    *sections, key = where.split(".")
    for n, s in enumerate(sections):
        lines.append("  " * n + f"{s}:")
    lines.append("  " * len(sections) + f"{key}: *a{depth}")
    return "\n".join(lines) + "\n"


YAML_TOKENS = [
    "a",
    "name",
    "domain",
    "Lx",
    ":",
    ": ",
    "- ",
    "\n",
    "  ",
    "[",
    "]",
    "{",
    "}",
    ",",
    "'",
    '"',
    "&x ",
    "*x",
    "? ",
    "|",
    ">",
    "#",
    "!!str ",
    "!!int ",
    "!!float ",
    "!!binary ",
    "!!set ",
    "!!omap ",
    "!!python/object/apply:os.system ",
    "!!python/name:os.system",
    f"['touch {SENTINEL}']",
    "%YAML 1.2\n",
    "---\n",
    "...\n",
    "1e400",
    ".nan",
    "0x",
    "0o7",
    "1",
    "-",
    "\t",
    "\\",
    "\x85",
    "\ufeff",
]
CODE_TAGS = [
    f"!!python/object/apply:os.system ['touch {SENTINEL}']\n",
    f"name: !!python/object/apply:os.system ['touch {SENTINEL}']\n",
    f"name: !!python/object/new:subprocess.Popen [['touch', '{SENTINEL}']]\n",
    "name: !!python/name:os.system\n",
    f"initial: {{preset: null, depth: !!python/object/apply:eval [\"open('{SENTINEL}', 'w')\"]}}\n",
]

#: YAML spellings of scalars that a dumper never writes
RAW_SCALARS = [
    "0x" + "f" * 4000,
    "0o" + "7" * 5000,
    "9" * 5000,
    "1e99999",
    "-1e99999",
    "1e-99999",
    ".inf",
    "-.Inf",
    ".NaN",
    "0x",
    "0o8",
    "08",
    "+1",
    "1_000",
    "0b101",
    "1.",
    ".5",
    "1e3",
    "+.5e-3",
    "-0",
    "-0.0",
    "Null",
    "NULL",
    "True",
    "yes",
    "off",
    "~",
    "''",
    '""',
    "[]",
    "{}",
    "!!null ''",
    "!!bool true",
    "!!int '3'",
    "!!float '1'",
    "!!str 3",
    "!!binary aGk=",
    "!!timestamp 2001-12-14",
    "2001-12-14",
    "12:30:00",
    "=",
    "<<",
    "{<<: {a: 1}}",
    "&x 1",
    "*x",
    "|\n  text",
    ">-\n  a\n  b",
]


def raw_at_key(key, raw):
    """The small valid scenario with the raw YAML scalar ``raw`` at the dotted ``key``."""
    *sections, last = key.split(".")
    block = "".join("  " * n + f"{s}:\n" for n, s in enumerate(sections))
    return (
        SMALL.replace("time:\n  steps: 20\n", "")
        + block
        + "  " * len(sections)
        + f"{last}: {raw}\n"
    )


YAML_DOCUMENTS = st.one_of(
    st.builds(raw_at_key, st.sampled_from(DOTTED_KEYS), st.sampled_from(RAW_SCALARS)),
    VALUES.map(dump),
    SHAPED.map(dump),
    st.text(max_size=200),
    st.lists(st.sampled_from(YAML_TOKENS), max_size=40).map("".join),
    st.sampled_from(CODE_TAGS),
    st.builds(
        alias_bomb,
        st.integers(1, 6),
        st.integers(1, 10),
        st.sampled_from(
            [
                "name",
                "seed",
                "momentum",
                "time.steps",
                "domain.Lx",
                "kernel.type",
                "initial.params",
                "initial.depth",
                "output.grid_size",
                "loops",
                "nosuchsection.key",
            ]
        ),
    ),
)


# --------------------------------------------------------------------------------------
# running one example


def _validate(worker, text, extra=(), build=False):
    """``sphswe validate`` on ``text`` in a fresh directory: the checks of every example and
    no file written at all; returns the :class:`~tests.fuzz.harness.Outcome`."""
    with sandbox() as d:
        (d / "s.yaml").write_text(text, encoding="utf-8")
        before = tree(d)
        args = ["validate", "s.yaml", *(["--build"] if build else []), *extra]
        res = worker.invoke(d, *args)
        if currently_in_test_context():
            event(f"exit {res.exit_code}")  # --hypothesis-show-statistics shows the mix
        check_result(res, args, {0, 2}, len(text) + sum(len(a) for a in extra))
        check_files(d, before)
    return res


def test_the_base_scenarios_are_valid(worker):
    """The scenarios the mutations start from validate (exit 0) and draw no warnings, so a
    mutated example that fails does so because of its mutation."""
    for name, doc in BASES.items():
        res = _validate(worker, dump(doc), extra=["--strict"])
        assert res.exit_code == 0, (name, res.stderr)


# --------------------------------------------------------------------------------------
# 1. random YAML documents


@fuzz_settings(300)
@given(text=YAML_DOCUMENTS)
@example(text=alias_bomb(6, 10, "name"))
@example(text=alias_bomb(6, 10, "time.steps"))
@example(text=raw_at_key("seed", "0x" + "f" * 4000))
@example(text=raw_at_key("checkpoint.every_minutes", "0x" + "f" * 4000))
@example(text="[" * 2000 + "]" * 2000)
@example(text=CODE_TAGS[0])
def test_random_yaml_documents(worker, text):
    """Any text as a scenario file (random YAML values, scenario-shaped documents with
    random values, raw text, YAML token soup, Python-object tags that would create the
    sentinel, alias bombs): ``sphswe validate`` exits 0 or 2 with one error line, no
    traceback, bounded output, and writes nothing."""
    note(f"scenario file:\n{text}")
    _validate(worker, text)


# --------------------------------------------------------------------------------------
# 2. mutated valid scenarios


def _paths(node, prefix=()):
    """Every key path in a document, the root ``()`` first."""
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _at(doc, path):
    for part in path:
        doc = doc[part]
    return doc


INTS_LIKE = st.one_of(
    st.sampled_from([v for v in EXTREMES if type(v) is int]), st.integers(-10, 10**6)
)
FLOATS_LIKE = st.one_of(
    st.sampled_from([v for v in EXTREMES if type(v) is float]),
    st.floats(),
    st.floats(-10.0, 10.0),
    st.floats(0.0, 1e-6),
    INTS_LIKE,
)
FACTORS = st.sampled_from([0.5, 2.0, 10.0, 1e3, 1e-3, -1.0, 1e100, 1e-100])


def _like(key, value):
    """Values of the same kind as ``value`` at ``key`` (another number for a number, one of
    the field's choices for a choice), so that an edited scenario often stays valid and
    reaches the planner and the core."""
    if isinstance(value, bool):
        return st.booleans()
    if isinstance(value, int):
        # exact: an int beyond a float's range (an extreme) times a factor is still an int
        return INTS_LIKE | FACTORS.map(lambda f: int(Fraction(value) * Fraction(f)))
    if isinstance(value, float):
        return FLOATS_LIKE | FACTORS.map(lambda f: value * f)
    if isinstance(value, str):
        return st.sampled_from(FIELD_CHOICES.get(key, LITERAL_CHOICES)) | st.text(max_size=8)
    if isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value):
        return st.lists(_like(key, value[0]), min_size=len(value), max_size=len(value))
    return VALUES


def _leaf(value):
    return not isinstance(value, (dict, list)) or (
        bool(value) and all(isinstance(v, (int, float)) for v in value)
    )


@st.composite
def mutated(draw, doc, max_ops=4):
    """A copy of ``doc`` with 1 to ``max_ops`` random edits: a value replaced by one of its
    kind (a number by another number, extremes included) or by any value, a key or list
    item deleted, or a key or item inserted."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, max_ops))):
        paths = _paths(doc)[1:]
        op = draw(st.sampled_from(["tweak", "tweak", "tweak", "replace", "delete", "insert"]))
        leaves = [p for p in paths if _leaf(_at(doc, p))]
        if op == "tweak" and leaves:
            path = draw(st.sampled_from(leaves))
            key = next((k for k in reversed(path) if isinstance(k, str)), "")
            parent = _at(doc, path[:-1])
            parent[path[-1]] = copy.deepcopy(draw(_like(key, parent[path[-1]])))
            continue
        if op in ("replace", "delete") and paths:
            path = draw(st.sampled_from(paths))
            parent = _at(doc, path[:-1])
            if op == "replace":
                parent[path[-1]] = copy.deepcopy(draw(VALUES))
            else:
                del parent[path[-1]]
            continue
        path = draw(
            st.sampled_from([p for p in [(), *paths] if isinstance(_at(doc, p), (dict, list))])
        )
        node = _at(doc, path)
        value = copy.deepcopy(draw(VALUES))  # sampled lists are shared objects
        if isinstance(node, dict):
            node[draw(KEYS)] = value
        else:
            node.insert(draw(st.integers(0, len(node))), value)
    return doc


def _with(base, path, value):
    """``base`` with one value set at the key path ``path`` (an explicit example)."""
    doc = copy.deepcopy(base)
    _at(doc, path[:-1])[path[-1]] = value
    return doc


@pytest.mark.slow  # (27 s: make slow; the other fuzz tests run in make test)
@fuzz_settings(300)
@given(doc=st.one_of([mutated(BASES[name]) for name in sorted(BASES)]))
@example(doc=_with(FULL, ("seed",), 10**400))
@example(doc=_with(FULL, ("name",), "a\nb: [\n#"))
@example(doc=_with(FULL, ("physics", "c0"), 1e308))
@example(doc=_with(_with(FULL, ("physics", "f0"), 1e308), ("time", "cfl"), 1e308))
@example(doc=_with(_with(FULL, ("time", "dt"), 1e308), ("time", "cfl"), None))
def test_mutated_scenarios(worker, doc):
    """A valid scenario with random edits at random key paths: ``sphswe validate`` exits 0
    or 2 with one error line, no traceback, and writes nothing; when it exits 0, the
    resolved YAML it prints validates again to the very same text (it reproduces the
    scenario exactly)."""
    text = dump(doc)
    note(f"scenario file:\n{text}")
    res = _validate(worker, text)
    if res.exit_code == 0:
        again = _validate(worker, res.stdout)
        assert again.exit_code == 0 and again.stdout == res.stdout, (
            f"the resolved scenario does not reproduce itself:\n{res.stdout}\n---\n"
            f"{again.stdout or again.stderr}"
        )


# --------------------------------------------------------------------------------------
# 3. random --set strings


def _render(value):
    """A value as a user would type it after ``KEY=`` (YAML 1.2 spelling)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        return (".inf" if value > 0 else "-.inf") if math.isinf(value) else repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    try:
        return json.dumps(value, allow_nan=False)  # JSON is YAML 1.2 flow style
    except ValueError:  # a non-finite float inside
        return yaml.safe_dump(value, default_flow_style=True, width=math.inf).strip()


def flow_bomb(depth, width):
    """One flow-style YAML value whose anchors expand to ``width ** depth`` leaves."""
    items = [f"&a0 [{', '.join(['1'] * width)}]"]
    items += [f"&a{i} [{', '.join([f'*a{i - 1}'] * width)}]" for i in range(1, depth + 1)]
    return f"[{', '.join(items)}]"


def _typo(key):
    return key[:-1] if len(key) > 1 else key + "x"


SET_KEYS = st.one_of(
    st.sampled_from(DOTTED_KEYS),
    st.sampled_from(DOTTED_KEYS).map(_typo),
    st.sampled_from(DOTTED_KEYS).map(lambda k: k + ".x"),
    st.sampled_from(
        [
            "initial.params",
            "loops.0.radius",
            "loops.0",
            "name.x",
            ".",
            "..",
            "a..b",
            " physics.c0 ",
            "initial.preset",
            "initial.params.H",
            "initial.params.__class__",
            "__class__",
            "__dict__.x",
        ]
    ),
    st.lists(st.text(max_size=6), min_size=1, max_size=4).map(".".join),
    st.text(max_size=20),
)
SET_VALUES = st.one_of(
    st.text(max_size=30),
    VALUES.map(_render),
    st.sampled_from(PRESET_NAMES + LITERAL_CHOICES),
    st.sampled_from(
        [
            "",
            " ",
            "null",
            "~",
            "1e400",
            "-1e400",
            ".nan",
            "0x" + "f" * 40,
            "9" * 5000,
            "[1, 2",
            "{a: 1",
            "*a",
            "&a 1",
            "!!binary aGk=",
            "- 1",
            "a: b",
            "# comment",
            "'quoted'",
            '"1.0"',
            "[1, [2, [3]]]",
            f"!!python/object/apply:os.system ['touch {SENTINEL}']",
            f"__import__('os').system('touch {SENTINEL}')",
            "\x00",
            "\n",
        ]
    ),
    st.builds(flow_bomb, st.integers(1, 6), st.integers(1, 10)),
)
SET_ITEMS = st.one_of(
    st.builds(lambda k, v: f"{k}={v}", SET_KEYS, SET_VALUES),
    st.builds(lambda k, v: f" {k} = {v} ", SET_KEYS, SET_VALUES),
    st.builds(lambda k, v: f"{k}{v}", SET_KEYS, SET_VALUES),
    st.sampled_from(PRESET_NAMES + ["nosuchpreset", "null", ""]).map(
        lambda p: f"initial.preset={p}"
    ),
)


@fuzz_settings(300)
@given(base=st.sampled_from(sorted(BASES)), items=st.lists(SET_ITEMS, min_size=1, max_size=4))
@example(base="small", items=["time.steps=" + flow_bomb(6, 10)])
@example(base="small", items=["seed=0x" + "f" * 4000])
@example(base="small", items=["a\nb=1"])
@example(
    base="small",
    items=[f"initial.depth=__import__('os').system('touch {SENTINEL}')", "initial.preset=null"],
)
def test_random_set_overrides(worker, base, items):
    """Random ``--set KEY=VALUE`` strings (real key paths, typos, paths into values, random
    text; values of every type, unparseable YAML, alias bombs, code) on a valid scenario:
    ``sphswe validate`` exits 0 or 2 with one error line, no traceback, and writes nothing."""
    note(f"--set items: {items!r}")
    _validate(worker, dump(BASES[base]), extra=[f"--set={item}" for item in items])


# --------------------------------------------------------------------------------------
# 4. random expressions

ALLOWED_FUNCTIONS = [
    "sin",
    "cos",
    "tan",
    "arcsin",
    "arccos",
    "arctan",
    "arctan2",
    "sinh",
    "cosh",
    "tanh",
    "exp",
    "log",
    "log10",
    "sqrt",
    "abs",
    "hypot",
    "minimum",
    "maximum",
    "where",
    "floor",
    "sign",
    "erf",
    "mod",
]
FORBIDDEN_FUNCTIONS = [
    "__import__",
    "open",
    "eval",
    "exec",
    "compile",
    "getattr",
    "globals",
    "vars",
    "print",
    "input",
    "breakpoint",
    "float",
    "int",
    "len",
    "range",
    "max",
    "pow",
    "np.sin",
    "numpy.exp",
    "os.system",
    "x.__class__",
]
#: each of these would create the sentinel file if it were run
CODE = [
    f"__import__('os').system('touch {SENTINEL}')",
    f"open('{SENTINEL}', 'w')",
    f"eval(\"__import__('os').system('touch {SENTINEL}')\")",
    f'exec(\'open("{SENTINEL}", "w")\')',
    f"os.system('touch {SENTINEL}')",
    f"getattr(__import__('os'), 'system')('touch {SENTINEL}')",
    f"(lambda: open('{SENTINEL}', 'w'))()",
    f"[open('{SENTINEL}', 'w') for _ in [1]]",
    f"{{open('{SENTINEL}', 'w')}}",
    f"sin(open('{SENTINEL}', 'w'))",
    f"x if open('{SENTINEL}', 'w') else y",
    f'f\'{{open("{SENTINEL}", "w")}}\'',
    f"(sentinel := open('{SENTINEL}', 'w'))",
    f"sin.__globals__['__builtins__']['open']('{SENTINEL}', 'w')",
    "x.__class__.__mro__[-1].__subclasses__()",
    f"__builtins__.open('{SENTINEL}', 'w')",
    f"exp(1)[0].__init__.__globals__['os'].system('touch {SENTINEL}')",
    f"1 + 0*x; __import__('os').system('touch {SENTINEL}')",
    f"1\n__import__('os').system('touch {SENTINEL}')",
]
NUMBERS = st.one_of(
    st.integers(0, 10**6).map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(
        [
            "0",
            "0.0",
            "1",
            "2",
            "0.5",
            "1e308",
            "1e-308",
            "1e400",
            "5e-324",
            "9" * 400,
            "0x1F",
            "0b101",
            "0o17",
            "1_000",
            "1j",
            ".5",
            "1.",
            "1e",
            "10**400",
            "2**1000",
            "True",
            "None",
            "'1'",
            "b'1'",
            "...",
        ]
    ),
)
GOOD_NAMES = st.sampled_from(["x", "y", "Lx", "Ly", "pi", "e", "c0", "f0"])
BAD_NAMES = st.sampled_from(
    [
        "z",
        "np",
        "os",
        "sys",
        "nan",
        "inf",
        "__builtins__",
        "__name__",
        "__import__",
        "open",
        "eval",
        SENTINEL,
    ]
)
ATOMS = st.one_of(NUMBERS, GOOD_NAMES, GOOD_NAMES, BAD_NAMES, st.sampled_from(CODE))
BINARY = ["+", "-", "*", "/", "**", "%"]
BAD_BINARY = ["//", "@", "<<", ">>", "&", "|", "^", " and ", " or ", "==", "!=", " is ", " in "]
COMPARE = ["<", "<=", ">", ">="]


def _extend(inner):
    """One more level of the grammar over ``inner`` (a single composite strategy, so that
    the strategy's repr grows linearly with the depth, not exponentially)."""

    @st.composite
    def node(draw):
        kind = draw(
            st.sampled_from(
                [
                    "binop",
                    "binop",
                    "paren",
                    "unary",
                    "call",
                    "call",
                    "where",
                    "compare",
                    "attribute",
                    "subscript",
                ]
            )
        )
        a = draw(inner)
        if kind in ("binop", "paren"):
            op, b = draw(st.sampled_from(BINARY * 3 + BAD_BINARY)), draw(inner)
            return f"{a} {op} {b}" if kind == "binop" else f"({a}{op}{b})"
        if kind == "unary":
            return draw(st.sampled_from(["-", "+", "~", "not "])) + a
        if kind == "call":
            name = draw(st.sampled_from(ALLOWED_FUNCTIONS * 2 + FORBIDDEN_FUNCTIONS))
            more = draw(st.lists(inner, max_size=2))
            return f"{name}({', '.join([a, *more][: draw(st.integers(0, 1 + len(more)))])})"
        if kind == "where":
            op = draw(st.sampled_from(COMPARE))
            return f"where({a} {op} {draw(inner)}, {draw(inner)}, {draw(inner)})"
        if kind == "compare":
            ops = draw(
                st.lists(st.sampled_from(COMPARE * 2 + ["==", "!="]), min_size=1, max_size=2)
            )
            return a + "".join(f" {op} {draw(inner)}" for op in ops)
        return f"({a}).real" if kind == "attribute" else f"{a}[0]"

    return node()


GRAMMAR = st.recursive(ATOMS, _extend, max_leaves=25)
SIMPLE = st.one_of(NUMBERS, GOOD_NAMES)


def long_expression(terms, ops, n):
    """``n`` terms (cycling through ``terms``) joined by ``ops``: a very wide expression."""
    out = [terms[0]]
    for i in range(1, n):
        out.append(f" {ops[i % len(ops)]} {terms[i % len(terms)]}")
    return "".join(out)


def deep_expression(kind, depth, atom):
    """``atom`` nested ``depth`` deep in one way: a very deep expression."""
    return {
        "parens": "(" * depth + atom + ")" * depth,
        "calls": "sin(" * depth + atom + ")" * depth,
        "minus": "-" * depth + atom,
        "power": "x**" * depth + atom,
        "sums": "(1 + " * depth + atom + ")" * depth,
        "where": "where(x < 0.5, " * depth + atom + ", 1)" * depth,
    }[kind]


EXPRESSIONS = st.one_of(
    GRAMMAR,
    st.sampled_from(CODE),
    st.builds(
        long_expression,
        st.lists(SIMPLE, min_size=1, max_size=4),
        st.lists(st.sampled_from(BINARY), min_size=1, max_size=3),
        st.integers(1, 6000),
    ),
    st.builds(
        deep_expression,
        st.sampled_from(["parens", "calls", "minus", "power", "sums", "where"]),
        st.integers(1, 3000),
        SIMPLE,
    ),
    st.sampled_from(
        [
            "1 + 0.1*sin(2*pi*x/Lx)",
            "where(x < 0.5, 1, 2)",
            "1 + 0*x",
            "exp(-((x-Lx/2)**2 + (y-Ly/2)**2)/0.01)",
            "-1 + 0*x",
            "0",
            "1/0",
            "log(0*x)",
            "sqrt(-1)",
            "x % 0",
            "(-1)**0.5",
            "where(x)",
            "where()",
            "hypot(x)",
            "arctan2()",
            "1e308*1e308",
            "minimum(x, y, x)",
        ]
    ),
    st.floats(),
    st.integers(),
)


@fuzz_settings(300)
@given(
    expr=EXPRESSIONS,
    target=st.sampled_from(["depth", "u", "v"]),
    route=st.sampled_from(["file", "set"]),
    build=st.integers(0, 3).map(lambda i: i == 0),
)
@example(expr="where(x)", target="depth", route="file", build=False)
@example(expr="-" * 5000 + "1", target="depth", route="file", build=False)
@example(expr="1+" * 5000 + "1", target="u", route="file", build=False)
@example(expr="(" * 1000 + "x" + ")" * 1000, target="depth", route="set", build=False)
@example(expr="9" * 5000, target="v", route="file", build=True)
@example(expr=CODE[0], target="depth", route="file", build=True)
@example(expr=1e306, target="depth", route="file", build=False)
@example(expr="1.8432433090564467e-179", target="depth", route="file", build=True)
def test_random_expressions(worker, expr, target, route, build):
    """Random expressions for initial.depth, u or v (preset null), from a grammar of
    numbers, names, operators and calls (allowed and forbidden ones, attribute access,
    code that would create the sentinel), very wide and very deep ones, given in the file or
    with ``--set``: ``sphswe validate`` (a quarter with ``--build``) exits 0 or 2 with one
    error line, no traceback, runs no code and writes nothing."""
    note(f"initial.{target} = {expr!r} (via {route}, build={build})")
    base = SMALL + "initial:\n  preset: null\n"
    if route == "file":
        given_text = json.dumps(expr) if isinstance(expr, str) else repr(expr)
        text = (
            base + ("" if target == "depth" else "  depth: '1'\n") + f"  {target}: {given_text}\n"
        )
        _validate(worker, text, build=build)
    else:
        _validate(
            worker, base + "  depth: '1'\n", extra=[f"--set=initial.{target}={expr}"], build=build
        )


# --------------------------------------------------------------------------------------
# 5. tiny mutated scenarios, built and run


def _tiny(doc):
    """Keep a mutated scenario tiny enough to run: at most 400 particles (no spacing) and
    5 steps (no t_end); every other edit stays."""
    p = doc.get("particles")
    if isinstance(p, dict):
        p.pop("spacing", None)
        c = p.get("count")
        if isinstance(c, int) and not isinstance(c, bool) and c > 400:
            p["count"] = 400
    t = doc.get("time")
    if isinstance(t, dict):
        t.pop("t_end", None)
        s = t.get("steps", 5)
        if not isinstance(s, int) or isinstance(s, bool) or s > 5:
            t["steps"] = 5
    o = doc.get("output")
    if isinstance(o, dict) and o.get("every_time") is not None:
        o.pop("every_time")
        o["every_steps"] = 5
    return doc


@fuzz_settings(50, deadline_s=60.0)
@given(
    doc=st.one_of(mutated(FULL, max_ops=3), mutated(EXPR, max_ops=3)).map(_tiny),
    command=st.sampled_from(["run", "validate --build"]),
)
@example(
    doc=_with(
        FULL, ("loops", 0), {"kind": "tracer", "shape": "ellipse", "semi_axes": [1e300, 1e-300]}
    ),
    command="run",
)
@example(
    doc=_with(FULL, ("loops", 1), {"kind": "particles", "shape": "circle", "radius": 1e300}),
    command="validate --build",
)
@example(
    doc=_with(
        EXPR, ("loops", 0), {"kind": "particles", "shape": "ellipse", "semi_axes": [1e4, 0.1]}
    ),
    command="validate --build",
)
@example(doc=_with(FULL, ("output", "particle_fields"), ["u", "u"]), command="run")
def test_mutated_tiny_scenarios_build_and_run(worker, doc, command):
    """Mutated tiny scenarios (at most 400 particles, 5 steps) built (``validate --build``)
    or run into ``-o RUN``: exit 0, 2 or 3 (unstable), no traceback, bounded memory; the
    run creates nothing but RUN (and nothing at all on exit 2), ``validate`` nothing."""
    text = dump(doc)
    note(f"scenario file:\n{text}")
    with sandbox() as d:
        (d / "s.yaml").write_text(text, encoding="utf-8")
        before = tree(d)
        if command == "run":
            args = ["run", "s.yaml", "-o", "RUN", "-q"]
            res = worker.invoke(d, *args, watchdog_s=120.0)
            event(f"run: exit {res.exit_code}")
            check_result(res, args, {0, 2, 3}, len(text))
            check_files(d, before, allowed={"RUN"})
            made = (d / "RUN").is_dir()
            assert made == (res.exit_code != 2), f"exit {res.exit_code}, RUN made: {made}"
            assert not (d / "RUN.partial").exists()
        else:
            args = ["validate", "s.yaml", "--build"]
            res = worker.invoke(d, *args, watchdog_s=120.0)
            event(f"validate --build: exit {res.exit_code}")
            check_result(res, args, {0, 2}, len(text))
            check_files(d, before)

"""What ``sphswe analyze`` prints for a person: one run as a short vertical report, several
as a table of the varied keys and the headline figures, each line within 100 characters;
``--columns all`` keeps every column (docs/analyze.md)."""

import pytest

from sphswe_cli.analyze import REPORT_WIDTH
from tests.helpers import cli

SCENARIO = """\
particles:
  count: 256
initial:
  preset: balanced_vortex
time:
  steps: 6
output:
  every_steps: 3
loops:
  - name: cyclone
    kind: tracer
    radius: 0.15
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("report")
    scen = base / "s.yaml"
    scen.write_text(SCENARIO)
    out = []
    for i, support in enumerate((5.0, 6.0, 7.0, 8.0)):
        run = base / f"r{i}"
        res = cli("run", scen, "-o", run, "-q", "--set", f"kernel.support={support}")
        assert res.exit_code == 0, res.output
        out.append(run)
    return out


def test_one_run_is_a_vertical_report_within_the_width(runs):
    res = cli("analyze", runs[0], "--reference", runs[1])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert max(map(len, lines)) <= REPORT_WIDTH, res.stdout
    heads = [line.split("  ")[0] for line in lines if not line.startswith(" ")]
    for head in ("run", "status", "energy E", "momenta", "mass", "loop cyclone", "quality", "cost"):
        assert head in heads, res.stdout
    assert any(h.startswith("error vs ") for h in heads) and "reference" in heads
    assert "healthy" in res.stdout and "(persistence)" in res.stdout


def test_several_runs_are_a_table_of_the_varied_keys_within_the_width(runs):
    res = cli("analyze", *runs)
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert max(map(len, lines)) <= REPORT_WIDTH, res.stdout
    assert lines[0] == f"runs in {runs[0].parent}/"
    header = lines[1].split()
    assert header[:3] == ["run", "kernel.support", "status"]
    assert "E_max_rel_change" in header and "loop0_max_rel_change" in header
    assert [line.split()[0] for line in lines[3:7]] == ["r0", "r1", "r2", "r3"]
    assert lines[-1].startswith("(") and "--columns all" in lines[-1]


def test_columns_all_gives_every_column_as_before(runs):
    full = cli("analyze", *runs, "--columns", "all").stdout.splitlines()[0].split()
    csv = cli("analyze", *runs, "--format", "csv").stdout.splitlines()[0].split(",")
    assert full == csv and "momentum_mass_max_change" in full and "loop0_points" in full
    one = cli("analyze", runs[0], "--columns", "all").stdout.splitlines()[0].split()
    assert one[:2] == ["run", "status"] and "particle_steps_per_s" in one

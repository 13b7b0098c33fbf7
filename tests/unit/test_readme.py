"""The README's library example, and the API page's examples, run as printed
(docs/api.md)."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
API = ROOT / "docs" / "api.md"

SMALL = """\
particles:
  count: 256
initial:
  preset: balanced_vortex
time:
  steps: 10
output:
  every_steps: 5
"""


def _blocks(path):
    return re.findall(r"```python\n(.*?)```", path.read_text(), re.S)


def test_readme_python_example_runs():
    blocks = _blocks(README)
    assert blocks
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    d = namespace["core"].diagnostics(namespace["stepper"])
    assert d["step"] == 100 and abs(d["momentum_mass"]).max() < 1e-12


def test_the_api_page_runs_as_printed(tmp_path, monkeypatch):
    core_example, layers, reading = _blocks(API)
    assert core_example == _blocks(README)[0]  # the README shows the page's first example
    monkeypatch.chdir(tmp_path)
    (tmp_path / "vortex.yaml").write_text(SMALL)
    namespace = {}
    exec(compile(layers, "docs/api.md", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "runs" / "v" / "diagnostics.nc").exists()
    exec(
        compile(reading.replace("runs/demo", "runs/v"), "docs/api.md", "exec"),  # noqa: S102
        {},
    )


def test_the_readme_is_one_page_and_every_docs_page_is_reachable():
    assert len(README.read_text().splitlines()) <= 150
    index = (ROOT / "docs" / "index.md").read_text()
    assert "(docs/index.md)" in README.read_text()
    for page in sorted((ROOT / "docs").glob("*.md")):
        if page.name != "index.md":
            assert f"]({page.name})" in index, page.name
    for target in re.findall(r"\]\(([^)#\s]+)", README.read_text() + index):
        if not target.startswith("http"):
            base = ROOT if (ROOT / target).exists() else ROOT / "docs"
            assert (base / target).exists(), target

"""The README's library example runs as printed."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    d = namespace["core"].diagnostics(namespace["stepper"])
    assert d["step"] == 100 and abs(d["momentum_mass"]).max() < 1e-12

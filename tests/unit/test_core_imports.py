"""The core knows nothing of YAML, netCDF, xarray or click (STYLE.md). The spectral module
alone may import finufft and scipy (its NUFFTs and the Bessel function of its Hankel
transforms), inside the functions that need them, so that importing the core loads
neither."""

import ast
import json
import pathlib
import subprocess
import sys

CORE = pathlib.Path(__file__).resolve().parents[2] / "sphswe_cli" / "core"


def test_core_sources_import_only_numpy_numba_and_math():
    for path in CORE.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [] if node.level else [node.module.split(".")[0]]
            else:
                continue
            allowed = {"numpy", "numba", "math", "functools", "inspect", "os", "zlib"}
            if path.name == "spectral.py":
                allowed |= {"finufft", "scipy"}
            assert set(names) <= allowed, (path.name, names)


def test_importing_core_loads_nothing_beyond_numba():
    # numba itself may pull in yaml or scipy when they are installed; the core must add
    # nothing of its own beyond what numpy and numba load.
    code = (
        "import sys, json; import numpy, numba, math; before = set(sys.modules); "
        "import sphswe_cli.core; "
        "print(json.dumps(sorted({m.split('.')[0] for m in set(sys.modules) - before})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    added = set(json.loads(out.stdout))
    assert added <= {"sphswe_cli"}, added
    for heavy in ("click", "netCDF4", "xarray", "finufft"):
        assert heavy not in added

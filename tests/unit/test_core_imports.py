"""The core knows nothing of YAML, netCDF, xarray or click: it imports numpy, numba, math
and a few of the standard library's modules, all at module level. The transforms and the
spectral sums also import scipy.special (the Bessel function of the Hankel transforms, the
incomplete gamma functions of the tails), and the spectral sums finufft, inside the one
function that needs it, so that importing the core does not load it."""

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
            allowed = {"numpy", "numba", "math", "functools", "inspect", "os", "typing", "zlib"}
            if path.name in ("spectral.py", "transforms.py"):
                allowed |= {"scipy"}
            if path.name == "spectral.py":
                allowed |= {"finufft"}
            assert set(names) <= allowed, (path.name, names)


def test_importing_core_loads_nothing_beyond_numba_and_scipy_special():
    # numba itself may pull in yaml or scipy when they are installed, and scipy.special
    # (a dependency of the package, which its expressions load too) some of the standard
    # library; the core must add nothing of its own beyond what those load.
    code = (
        "import sys, json; import numpy, numba, math, scipy.special; "
        "before = set(sys.modules); import sphswe_cli.core; "
        "print(json.dumps(sorted({m.split('.')[0] for m in set(sys.modules) - before})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    added = set(json.loads(out.stdout))
    assert added <= {"sphswe_cli"}, added
    for heavy in ("click", "netCDF4", "xarray", "finufft"):
        assert heavy not in added

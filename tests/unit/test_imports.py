"""The package's import structure: no cycle among its modules, and imports at module level
(docs/design.md), but for the optional libraries loaded where they are used."""

import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "sphswe_cli"
#: imported where they are used: optional, or heavy and needed by one path only
LAZY = ("finufft", "matplotlib", "dask", "distributed", "dask_jobqueue", "psutil")
#: the package's own ``open_run`` loads the run readers on first use, so that importing the
#: package (and the core with it) loads neither netCDF4 nor xarray
EXCEPTIONS = {("__init__.py", "sphswe_cli.runs")}


def _modules():
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name, path, modules):
    """``[(target module, inside a function, source line)]`` of the package's own modules
    and of the LAZY libraries that ``name`` imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []

    def visit(node, inside):
        for child in ast.iter_child_nodes(node):
            deeper = inside or isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
            )
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    mod = ".".join(base + ([child.module] if child.module else []))
                else:
                    mod = child.module
                for alias in child.names:  # a submodule, or a name of the module
                    sub = f"{mod}.{alias.name}"
                    found.append((sub if sub in modules else mod, inside, child.lineno))
            elif isinstance(child, ast.Import):
                found.extend((a.name, inside, child.lineno) for a in child.names)
            visit(child, deeper)

    visit(ast.parse(path.read_text()), False)
    return [
        (t, inside, line)
        for t, inside, line in found
        if t in modules or t.split(".")[0] in LAZY or inside
    ]


def test_imports_are_at_module_level_but_for_the_optional_libraries():
    modules = _modules()
    inner = []
    for name, path in sorted(modules.items()):
        rel = str(path.relative_to(PACKAGE))
        for target, inside, line in _imports(name, path, modules):
            if inside and target.split(".")[0] not in LAZY and (rel, target) not in EXCEPTIONS:
                inner.append(f"{rel}:{line} imports {target} inside a function")
    inner = sorted(set(inner))
    assert not inner, "\n".join(inner)


def test_no_module_of_the_package_imports_itself_back():
    modules = _modules()
    graph = {
        name: {t for t, _, _ in _imports(name, path, modules) if t in modules and t != name}
        for name, path in modules.items()
    }
    # every import of a submodule runs its packages' __init__ first: the edges to a package
    # that ``from . import x`` makes are real only where the package imports back
    cycles, state, stack = [], {}, []

    def walk(node):  # depth-first, colouring: a grey node met again closes a cycle
        state[node] = "grey"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "grey":
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                walk(nxt)
        stack.pop()
        state[node] = "black"

    for name in sorted(graph):
        if name not in state:
            walk(name)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)

"""One way down: no module outside the core touches a private name of the core, and every
list of names (kernels, schemes, momentum forms, files, fields, loop kinds) exists once."""

import ast
import pathlib

from sphswe_cli import core, layout
from sphswe_cli.scenario import schema

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / "sphswe_cli"
OUTSIDE_CORE = [p for p in PACKAGE.rglob("*.py") if "core" not in p.relative_to(PACKAGE).parts]


def _core_names_used(path, package=PACKAGE):
    """``(module, name)`` for every name taken from the core in ``path``."""
    tree = ast.parse(path.read_text())
    depth = len(path.relative_to(package).parts) - 1  # how deep below sphswe_cli
    aliases = set()
    used = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:  # relative: resolve against the package
                if node.level - 1 > depth:
                    continue
                base = ["sphswe_cli"] + list(path.relative_to(package).parts[:-1])
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([mod] if mod else []))
            if mod == "sphswe_cli":
                aliases |= {a.asname or a.name for a in node.names if a.name == "core"}
            elif mod.startswith("sphswe_cli.core"):
                used += [(mod, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("sphswe_cli.core"):
                    used.append((a.name, "*module*"))
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
        ):
            used.append(("sphswe_cli.core", node.attr))
    return used


def test_nothing_outside_the_core_uses_a_private_name_of_it():
    bad = []
    for path in OUTSIDE_CORE:
        for mod, name in _core_names_used(path):
            if mod != "sphswe_cli.core" or name not in core.__all__:
                bad.append((str(path.relative_to(PACKAGE)), mod, name))
    assert not bad, bad


def test_the_check_sees_a_private_import(tmp_path):
    # the checker itself: a module that reaches into core.forces is caught
    (tmp_path / "sub").mkdir()
    fake = tmp_path / "sub" / "probe.py"
    fake.write_text(
        "from ..core.forces import accelerations\nfrom .. import core\ncore.neighbours\n"
    )
    found = _core_names_used(fake, package=tmp_path)
    assert ("sphswe_cli.core.forces", "accelerations") in found
    assert ("sphswe_cli.core", "neighbours") in found and "neighbours" not in core.__all__


def _string_lists(path):
    """Every tuple, list or set literal of strings in a module, as a set of its strings."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            vals = [
                e.value
                for e in node.elts
                if isinstance(e, ast.Constant) and isinstance(e.value, str)
            ]
            if len(vals) >= 2:
                yield set(vals)


def _string_constants(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.value


NAME_LISTS = {
    "kernels": (set(core.KERNELS), "core/kernels.py"),
    "schemes": (set(core.SCHEMES), "core/integrators.py"),
    "momentum forms": (set(core.MOMENTUM_FORMS), "core/model.py"),
    "loop kinds": (set(core.LOOP_KINDS), "core/loops.py"),
    "particle fields": (set(layout.PARTICLE_FIELDS) - {"x", "y", "u", "v"}, "layout.py"),
    "grid fields": ({"vorticity", "hq"}, "layout.py"),
    "files": (set(layout.RUN_FILES), "layout.py"),
}


def test_each_list_of_names_exists_once():
    for what, (names, home) in NAME_LISTS.items():
        for path in PACKAGE.rglob("*.py"):
            rel = str(path.relative_to(PACKAGE))
            if rel == home:
                continue
            for found in _string_lists(path):
                assert len(found & names) < 2, f"{rel} repeats the list of {what}: {found}"


def test_file_names_are_written_once():
    for name in layout.RUN_FILES + (layout.CHECKPOINTS,):
        homes = [
            str(p.relative_to(PACKAGE))
            for p in PACKAGE.rglob("*.py")
            if name in _string_constants(p)
        ]
        assert homes == ["layout.py"], (name, homes)


def test_the_schema_offers_the_registries():
    assert schema.KERNEL_TYPES == tuple(core.KERNELS)
    assert schema.SCHEMES == tuple(core.SCHEMES)
    fields = schema.Scenario.model_fields
    assert fields["momentum"].default == core.MOMENTUM_FORMS[0]
    out = schema.Output.model_fields
    assert out["particle_fields"].default == list(layout.PARTICLE_FIELDS)
    assert out["grid_fields"].default == list(layout.GRID_FIELDS)


def test_presets_do_not_import_the_scenario_package():
    # the scenario layer reads the presets; the presets need only the Section base
    for path in (PACKAGE / "presets").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("scenario"), path.name
                assert "scenario" not in {a.name for a in node.names}, path.name

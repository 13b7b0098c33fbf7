"""Fuzzing the output paths of ``sphswe run``: no path, with or without ``--overwrite`` or
``--skip-existing``, may delete or change a file that sphswe did not write.

Each example gets a sandbox laid out as a user's folder: the working directory ``work/``
holds the scenario, a ``thesis.tex``, a folder of data, a folder that is a finished run, a
symbolic link to the data and a dangling one; beside it a ``notes.txt``. The output path is
drawn from those names, ``.``, ``..`` and empty components, relative or absolute, with or
without a trailing slash. After the call every decoy file must be there with its contents,
the exit code must be 0 or 2, and nothing but the named run may have appeared.
"""

import os
import shutil
from pathlib import Path

import pytest
from hypothesis import assume, example, given, note
from hypothesis import strategies as st

from tests.fuzz.harness import check_result, fuzz_settings, sandbox

SCENARIO = """\
particles:
  count: 150
time:
  steps: 2
output:
  every_steps: 1
"""

#: decoy files (relative to the sandbox) and their contents
DECOYS = {
    "notes.txt": "the user's notes\n",
    "work/thesis.tex": "\\documentclass{article}\n",
    "work/data/a.txt": "measurements\n",
    "work/data/sub/b.txt": "more\n",
}
COMPONENTS = [
    ".",
    "..",
    "",
    "data",
    "sub",
    "a.txt",
    "thesis.tex",
    "scenario.yaml",
    "done",
    "link",
    "dangling",
    "new",
    "work",
    "notes.txt",
    "checkpoints",
    "diagnostics.nc",
    "done.partial",
]


@pytest.fixture(scope="module")
def finished_run(worker, tmp_path_factory):
    """A finished run, copied into every sandbox as ``work/done``."""
    d = tmp_path_factory.mktemp("paths")
    (d / "scenario.yaml").write_text(SCENARIO)
    res = worker.invoke(d, "run", "scenario.yaml", "-o", "done", "-q")
    assert res.exit_code == 0, res.stderr
    return d / "done"


def _lay_out(root, finished):
    for rel, text in DECOYS.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    work = root / "work"
    (work / "scenario.yaml").write_text(SCENARIO)
    shutil.copytree(finished, work / "done")
    os.symlink("data", work / "link")
    os.symlink("nowhere", work / "dangling")
    return work


def _all(root):
    """Every path under ``root``, symbolic links not followed."""
    out = set()
    for d, dirs, files in os.walk(root):
        out.update(Path(d) / n for n in dirs + files)
    return out


def _intact(root):
    for rel, text in DECOYS.items():
        p = root / rel
        assert p.is_file() and p.read_text() == text, f"{rel} was deleted or changed"
    assert (root / "work" / "scenario.yaml").read_text() == SCENARIO, "the scenario changed"
    assert os.readlink(root / "work" / "link") == "data"
    assert os.readlink(root / "work" / "dangling") == "nowhere"


PATHS = st.builds(
    lambda absolute, parts, slash: (
        ("{ROOT}/" if absolute else "") + "/".join(parts) + ("/" if slash else "")
    ),
    st.booleans(),
    st.lists(st.sampled_from(COMPONENTS), min_size=0, max_size=4),
    st.booleans(),
)
FLAGS = st.sampled_from(
    [(), ("--overwrite",), ("--skip-existing",), ("--overwrite", "--skip-existing")]
)


@fuzz_settings(60, deadline_s=60.0)
@given(path=PATHS, flags=FLAGS)
@example(path="", flags=("--overwrite",))
@example(path=".", flags=("--overwrite",))
@example(path="..", flags=("--overwrite",))
@example(path="{ROOT}", flags=("--overwrite",))
@example(path="data", flags=("--overwrite",))
@example(path="link", flags=("--overwrite",))
@example(path="dangling", flags=())
@example(path="done", flags=("--overwrite",))
@example(path="done/", flags=("--skip-existing",))
@example(path="data/sub/..", flags=("--overwrite",))
@example(path="thesis.tex", flags=("--overwrite",))
def test_no_output_path_loses_a_file(worker, finished_run, path, flags):
    """Any output path, with any of the flags that replace or skip a run: exit 0 or 2, one
    error line and no traceback, every decoy intact, nothing created but the named run."""
    with sandbox() as root:
        work = _lay_out(root, finished_run)
        text = path.replace("{ROOT}", str(root))
        target = os.path.normpath(os.path.join(work, text)) if text else str(work)
        # stay in the sandbox (or name one of its ancestors, which must be refused)
        assume(target.startswith(str(root)) or str(root).startswith(target))
        note(f"-o {text!r} {' '.join(flags)}")
        before = _all(root)
        args = ["run", "scenario.yaml", "-o", text, "-q", *flags]
        res = worker.invoke(work, *args, watchdog_s=60.0)
        check_result(res, args, {0, 2}, len(text))
        _intact(root)
        new = _all(root) - before
        made = Path(os.path.realpath(target))
        stray = [p for p in new if not (made == p or made in p.parents or p in made.parents)]
        assert not stray, f"-o {text!r}: created {sorted(map(str, stray))[:5]}"
        if res.exit_code == 0:
            assert (made / "sphswe-run.json").is_file(), "a run without its marker"

"""The figures of `sphswe analyze --plot` (docs/analyze.md): thin, dark, named loops and
`--no-loops`; field figures at t = 0 and at the end (and minus the reference); movies that
last at least 5 s."""

import shutil
import subprocess

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import to_rgb

from sphswe_cli import analyze as an
from tests.helpers import SMALL, cli

VORTEX = (
    SMALL
    + """\
initial:
  preset: balanced_vortex
loops:
  - kind: tracer
    radius: 0.2
    name: cyclone
  - kind: particles
    radius: 0.1
"""
)

FIELD_FIGURES = ("depth", "vorticity", "pv")


@pytest.fixture(scope="module")
def vortex(tmp_path_factory):
    d = tmp_path_factory.mktemp("vortex")
    (d / "v.yaml").write_text(VORTEX)
    res = cli("run", d / "v.yaml", "-o", d / "RUN", "-q")
    assert res.exit_code == 0, res.output
    return d / "RUN"


@pytest.fixture
def drawn(monkeypatch):
    """What each figure holds when it is saved: {name: [per axes: {"lines", "texts",
    "title", "meshes"}], name + ".legend": [labels]}."""
    seen = {}
    save = an._save

    def record(fig, path, formats=("png",)):
        name = path.name.rsplit("_", 1)[-1]
        panels = []
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                continue
            panels.append(
                {
                    "lines": [
                        (ln.get_label(), ln.get_linewidth(), to_rgb(ln.get_color()))
                        for ln in ax.get_lines()
                    ],
                    "texts": [t.get_text() for t in ax.texts],
                    "title": ax.get_title(),
                    "meshes": [
                        np.asarray(m.get_array())
                        for m in ax.collections
                        if m.__class__.__name__ == "QuadMesh"
                    ],
                }
            )
            legend = ax.get_legend()
            if legend is not None:
                seen[name + ".legend"] = [t.get_text() for t in legend.get_texts()]
        seen[name] = panels
        return save(fig, path, formats)

    monkeypatch.setattr(an, "_save", record)
    return seen


def loop_lines(panel, names=("cyclone", "loop1")):
    return [ln for ln in panel["lines"] if ln[0] in names]


def test_loops_are_thin_dark_and_named(vortex, tmp_path, drawn):
    res = cli("analyze", vortex, "--plot", tmp_path / "p")
    assert res.exit_code == 0, res.output
    for name in FIELD_FIGURES:
        maps = [p for p in drawn[name] if p["meshes"]]
        assert len(maps) >= 2, name  # t = 0 and the end
        for panel in maps:
            lines = loop_lines(panel)
            assert {ln[0] for ln in lines} == {"cyclone", "loop1"}, (name, panel["lines"])
            for _, width, rgb in lines:
                assert width <= 1.0
                assert max(rgb) <= 0.3, rgb  # dark (black or a dark grey), never white
            # each loop labelled with its name on the map itself
            assert {"cyclone", "loop1"} <= set(panel["texts"])
    legend = drawn["circulation.legend"]
    assert "cyclone (trapezoid)" in legend and "cyclone (left)" in legend
    assert not any(label.startswith("loop 0") for label in legend)


def test_no_loops_draws_the_field_figures_without_them(vortex, tmp_path, drawn):
    res = cli("analyze", vortex, "--plot", tmp_path / "p", "--no-loops")
    assert res.exit_code == 0, res.output
    names = {p.name for p in (tmp_path / "p").iterdir()}
    assert {f"RUN_{n}.png" for n in FIELD_FIGURES} <= names
    for name in FIELD_FIGURES:
        for panel in drawn[name]:
            assert not loop_lines(panel) and "cyclone" not in panel["texts"]
    # the circulation figure is the loops' own: it stays
    assert "cyclone (trapezoid)" in drawn["circulation.legend"]
    res = cli("analyze", vortex, "--no-loops")
    assert res.exit_code == 2 and "--no-loops" in res.stderr and "Traceback" not in res.output


def test_field_figures_show_the_start_and_the_end(vortex, tmp_path, drawn):
    res = cli("analyze", vortex, "--plot", tmp_path / "p")
    assert res.exit_code == 0, res.output
    with xr.open_dataset(vortex / "grid.nc") as g:
        times = g["time"].values
        first, last = g["vorticity"].values[0], g["vorticity"].values[-1]
    assert not np.allclose(first, last)  # the flow moved: the panels differ
    maps = [p for p in drawn["vorticity"] if p["meshes"]]
    assert len(maps) == 2
    assert maps[0]["title"].startswith("t = 0 ")
    assert maps[1]["title"].startswith(f"t = {times[-1]:.4g}")
    assert np.allclose(maps[0]["meshes"][0].reshape(first.shape), first)
    assert np.allclose(maps[1]["meshes"][0].reshape(last.shape), last)
    for name in FIELD_FIGURES:
        assert sum(1 for p in drawn[name] if p["meshes"]) == 2, name


def test_against_a_reference_each_field_figure_has_a_difference_panel(vortex, tmp_path, drawn):
    res = cli("analyze", vortex, "--reference", "analytic", "--plot", tmp_path / "p")
    assert res.exit_code == 0, res.output
    for name in FIELD_FIGURES:
        maps = [p for p in drawn[name] if p["meshes"]]
        assert len(maps) == 3, name
        assert maps[2]["title"].startswith("run - reference at t = ")
        assert not loop_lines(maps[2])  # the loops are drawn over the run's maps only
    # the gradient-wind vortex is steady: the difference is the run's departure from t = 0
    # of the exact field, which is the initial grid field up to the run's error
    with xr.open_dataset(vortex / "grid.nc") as g:
        depth = g["depth"].values
    diff = [p for p in drawn["depth"] if p["meshes"]][2]["meshes"][0].reshape(depth[-1].shape)
    assert np.max(np.abs(diff)) > 0
    assert np.max(np.abs(diff)) < np.ptp(depth[0])


def test_movie_timing_lasts_five_seconds_in_whole_centiseconds():
    for frames in (1, 2, 3, 7, 10, 11, 24, 26, 49, 50, 51, 400):
        rate, hold = an.movie_timing(frames)
        assert frames * hold / rate >= an.MOVIE_MIN_SECONDS, frames
        assert rate in an.MOVIE_RATES and (1000 // rate) * rate == 1000
        if hold > 1:  # held only when even the slowest rate is too fast
            assert frames / min(an.MOVIE_RATES) < an.MOVIE_MIN_SECONDS
    assert an.movie_timing(400) == (10, 1)  # enough frames: the full rate, nothing held


def gif_seconds(path):
    from PIL import Image

    total = 0
    with Image.open(path) as im:
        for i in range(getattr(im, "n_frames", 1)):
            im.seek(i)
            total += im.info.get("duration", 0)
    return total / 1000


def test_a_movie_of_few_frames_lasts_at_least_five_seconds(vortex, tmp_path):
    with xr.open_dataset(vortex / "grid.nc") as g:
        assert g.sizes["time"] == 3  # 3 frames at 10 a second would last 0.3 s
    for field in ("vorticity", "particles"):
        res = cli("analyze", vortex, "--plot", tmp_path / field, "--movie", field)
        assert res.exit_code == 0, res.output
        (movie,) = [p for p in (tmp_path / field).iterdir() if p.suffix in (".gif", ".mp4")]
        assert "s" in res.stderr and movie.name in res.stderr  # the note says how long
        if movie.suffix == ".gif":
            seconds = gif_seconds(movie)
        else:
            if shutil.which("ffprobe") is None:
                pytest.skip("an MP4 without ffprobe to measure it")
            seconds = float(
                subprocess.run(
                    [
                        "ffprobe",
                        "-v",
                        "error",
                        "-show_entries",
                        "format=duration",
                        "-of",
                        "csv=p=0",
                        str(movie),
                    ],
                    capture_output=True,
                    text=True,
                ).stdout
            )
        assert seconds >= 5.0, (movie, seconds)  # (at 10 frames a second: 0.3 s)

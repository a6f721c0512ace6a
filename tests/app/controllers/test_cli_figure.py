"""``python -m app`` in headless figure mode, and its one-line exit-2 errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomllib
from PIL import Image

from app.__main__ import main
from app.model.state import Substitution

REPO = Path(__file__).resolve().parents[3]


def _run(*args, timeout=120):
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb"}
    return subprocess.run(
        [sys.executable, "-m", "app", *map(str, args)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.slow  # the viewer in a subprocess
def test_figure_mode_writes_files_of_the_requested_size_and_exits_0(tmp_path, mesh_file):
    shot, win, ws = tmp_path / "view.png", tmp_path / "window.png", tmp_path / "ws.json"
    r = _run(
        mesh_file,
        "--cell-size",
        "0.1",
        "--peak",
        "1",
        "--accept",
        "--size",
        "320x240",
        "--screenshot",
        shot,
        "--scale",
        "2",
        "--transparent",
        "--grab-window",
        win,
        "--save-workspace",
        ws,
    )
    assert r.returncode == 0, r.stderr
    img = Image.open(shot)
    assert img.size == (640, 480) and img.mode == "RGBA"
    alpha = np.asarray(img)[..., 3]
    assert 0.2 < (alpha == 0).mean() < 0.99  # transparent background, a scene
    grab = Image.open(win)
    assert grab.size[0] > 320 and grab.size[1] > 240  # the panels are in it too
    doc = json.loads(ws.read_text())
    assert doc["parameters"]["cell_size"] == 0.1 and len(doc["accepted"]) == 1
    assert abs(Substitution.from_dict(doc["accepted"][0]).primitive.radius - 1.0) < 0.01

    again = tmp_path / "again.png"  # the workspace gives the same view
    r = _run("--workspace", ws, "--size", "320x240", "--screenshot", again, "--scale", "2", "--transparent")
    assert r.returncode == 0, r.stderr
    a, b = (np.asarray(Image.open(p), dtype=np.int16) for p in (shot, again))
    assert np.abs(a - b).mean() < 1.0


@pytest.mark.slow  # the viewer in a subprocess
def test_missing_mesh_exits_2_with_one_line(tmp_path):
    r = _run(tmp_path / "nope.obj", "--screenshot", tmp_path / "x.png")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "nope.obj" in lines[0] and "no such file" in lines[0]
    assert "Traceback" not in r.stderr and not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["{bad}", "--screenshot", "{out}"], "bad.obj"),
        (["{mesh}", "--scale", "9", "--screenshot", "{out}"], "--scale"),
        (["{mesh}", "--scale", "2"], "need --screenshot"),
        (["{mesh}", "--cell-size", "-1", "--screenshot", "{out}"], "positive"),
        (["{mesh}", "--cell-size", "1e-5", "--screenshot", "{out}"], "GiB"),
        (["{mesh}", "--peak", "500", "--screenshot", "{out}"], "--peak 500"),
        (["{mesh}", "--workspace", "{missing}", "--screenshot", "{out}"], "no such file"),
        (["{mesh}", "--export", "{mesh}"], "overwrite"),
    ],
)
def test_bad_input_exits_2_with_one_line(qapp, tmp_path, mesh_file, capsys, argv, expect):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    names = {"bad": bad, "mesh": mesh_file, "out": tmp_path / "o.png", "missing": tmp_path / "none.json"}
    code = main([a.format(**names) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and expect in err[0], err
    assert not (tmp_path / "o.png").exists()


def test_console_script_is_declared():
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["hough-simplify"] == "app.__main__:main"


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_figure_mode_width_makes_a_figure_of_that_physical_size(qapp, tmp_path, mesh_file, capsys):
    """Defect 6: --size 1200x800 gave a 16.7 x 11.1 in PDF page; --width 7in gives a 7 in page
    and a PNG of 7 x dpi pixels; a bad length is refused in one line."""
    import re

    pdf, png = tmp_path / "fig.pdf", tmp_path / "fig.png"
    assert main([str(mesh_file), "--screenshot", str(pdf), "--width", "7in", "--size", "400x300", "--legend"]) == 0
    box = re.search(rb"/MediaBox \[\s*0 0 ([0-9.]+) ([0-9.]+)\s*\]", pdf.read_bytes())
    assert box and float(box.group(1)) == pytest.approx(504.0, abs=0.5)
    argv = [str(mesh_file), "--screenshot", str(png), "--width", "8.9cm", "--dpi", "200", "--size", "400x300"]
    assert main(argv) == 0
    assert abs(Image.open(png).size[0] - 8.9 / 2.54 * 200) <= 1
    capsys.readouterr()
    assert main([str(mesh_file), "--screenshot", str(png), "--width", "wide"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "3.5in" in err[0], err


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_figure_mode_no_highlight_leaves_the_candidates_faces_out(qapp, tmp_path, mesh_file):
    """Defect 6: the next candidate's highlighted faces showed in the normals and sphere
    figures, with no flag to hide them."""
    shown, bare = tmp_path / "shown.svg", tmp_path / "bare.svg"
    argv = [str(mesh_file), "--legend", "--width", "3.5in", "--size", "320x240", "--screenshot"]
    assert main([*argv, str(shown)]) == 0
    assert main([*argv, str(bare), "--no-highlight"]) == 0
    assert "highlighted faces" in shown.read_text() and "highlighted faces" not in bare.read_text()


def test_a_workspace_rebuilds_a_figure_by_physical_size_alone(qapp, tmp_path, mesh_file):
    """The gallery's workspaces rebuilt its figures at the window's pixel size: --width, --dpi
    and --no-highlight were not saved, so ``--workspace figN.workspace.json --screenshot`` gave
    another figure than the gallery's."""
    ws, first, again = tmp_path / "ws.json", tmp_path / "first.png", tmp_path / "again.png"
    argv = [str(mesh_file), "--size", "320x240", "--legend", "--width", "3.5in", "--dpi", "150", "--no-highlight"]
    assert main([*argv, "--screenshot", str(first), "--save-workspace", str(ws)]) == 0
    figure = json.loads(ws.read_text())["view"]["figure"]
    assert figure["width"] == pytest.approx(3.5) and figure["dpi"] == 150 and figure["highlight"] is False
    assert main(["--workspace", str(ws), "--screenshot", str(again)]) == 0
    a, b = Image.open(first), Image.open(again)
    assert a.size == b.size and a.size[0] == 525 and b.info["dpi"][0] == pytest.approx(150, abs=1)
    assert np.abs(np.asarray(a, int) - np.asarray(b, int)).max(-1).mean() < 2  # the same figure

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
    assert abs(doc["accepted"][0]["radius"] - 1.0) < 0.01

    again = tmp_path / "again.png"  # the workspace gives the same view
    r = _run("--workspace", ws, "--size", "320x240", "--screenshot", again, "--scale", "2", "--transparent")
    assert r.returncode == 0, r.stderr
    a, b = (np.asarray(Image.open(p), dtype=np.int16) for p in (shot, again))
    assert np.abs(a - b).mean() < 1.0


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

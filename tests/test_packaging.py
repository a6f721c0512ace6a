"""`pip install .` installs the core alone: its CLI runs a detection, and neither Qt nor VTK is there."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from houghcore import synthetic

REPO = Path(__file__).resolve().parents[1]
GUI = ("PySide6", "shiboken6", "vtk", "vtkmodules", "pyvista", "pyvistaqt", "qtpy", "superqt", "matplotlib")


@pytest.mark.slow
def test_a_core_only_install_detects_and_has_no_gui_package(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(REPO / "houghcore", src / "houghcore", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md", "constraints.txt"):
        shutil.copy(REPO / name, src / name)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py, exe = venv / "bin" / "python", venv / "bin" / "houghcore"
    pip = subprocess.run(
        [
            str(py),
            "-m",
            "pip",
            "install",
            "-q",
            "--disable-pip-version-check",
            "-c",
            str(src / "constraints.txt"),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert pip.returncode == 0, pip.stderr[-2000:]

    ball = synthetic.icosphere(radius=2.0, subdivisions=3)
    mesh_path = tmp_path / "ball.obj"
    trimesh.Trimesh(ball.vertices, ball.faces, process=False).export(mesh_path)
    out = subprocess.run(
        [str(exe), "detect", str(mesh_path), "--json"], capture_output=True, text=True, timeout=600, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout)
    assert len(found["spheres"]) == 1 and abs(found["spheres"][0]["radius"] - 2.0) < 0.05

    probe = f"import importlib.util as u, json\nprint(json.dumps([m for m in {GUI!r} if u.find_spec(m) is not None]))"
    present = subprocess.run([str(py), "-c", probe], capture_output=True, text=True, timeout=120)
    assert json.loads(present.stdout) == [], present.stderr
    # the figures need the plot extra: without it, one line and exit 2, no traceback
    report = subprocess.run(
        [str(exe), "report", str(mesh_path), "-o", str(tmp_path / "rep")],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert report.returncode == 2 and "Traceback" not in report.stderr
    assert "matplotlib" in report.stderr and len(report.stderr.strip().splitlines()) == 1

"""What the viewer's start-up leaves for later, checked in a fresh process (no timings here:
benchmarks/bench_viewer.py ``--startup`` times it): the first frame of a mesh is drawn before
matplotlib's pyplot, figure and Agg backend, numba and scipy are imported; the criterion plot's canvas
comes after the frame of the first candidates."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

_SCRIPT = r"""
import json, sys, time
from PySide6.QtWidgets import QApplication

app = QApplication([])
from app.views.main_window import create_window

HEAVY = ("matplotlib.figure", "matplotlib.backends.backend_qtagg", "matplotlib.backend_bases", "numba", "scipy")
win = create_window()
seen = {}
render = win.scene.render


def spy():
    render()
    if "first" not in seen and win.controller.ctx.loaded is not None:
        seen["first"] = sorted(m for m in HEAVY if m in sys.modules)
        seen["pyplot"] = type(sys.modules["matplotlib.pyplot"]).__name__
        seen["agg"] = type(sys.modules["matplotlib.backends.backend_agg"]).__name__
    if "candidates" not in seen and win.state.peaks:
        seen["candidates"] = win.plot.materialized()


win.scene.render = spy
win.show()
win.controller.open(sys.argv[1])
end = time.monotonic() + 100
while time.monotonic() < end and not ("candidates" in seen and win.plot.materialized()):
    app.processEvents()
    time.sleep(0.005)
seen["plot"] = win.plot.materialized()
win.controller.shutdown()
print(json.dumps(seen))
"""


@pytest.mark.slow  # the viewer in a subprocess
def test_the_first_frame_comes_before_pyplot_numba_and_the_criterion_plot(mesh_file):
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb", "PYTHONPATH": str(REPO)}
    r = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(mesh_file)], cwd=REPO, env=env, capture_output=True, text=True, timeout=150
    )
    assert r.returncode == 0, r.stderr
    seen = json.loads(r.stdout.strip().splitlines()[-1])
    assert seen["first"] == []  # none of them imported for the mesh's first frame
    assert seen["pyplot"] == "_Deferred"  # pyvista's import of it, not run yet
    assert seen["agg"] == "_DeferredAgg"  # pyvista's charts' canvas: backend_bases, text, patches not run yet
    assert seen["candidates"] is False  # the first candidates drawn before the plot's canvas
    assert seen["plot"] is True  # which follows

"""The viewer never misleads: defects a user reported, one test (or two) each.

Shortcuts whatever has focus, stale errors cleared, unsaved edits asked about, a prompt
close during a vote, the camera fitted to each mesh and its up axis, dialogs that remember,
and a clamped cube size that says so.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest
from qtpy.QtCore import Qt

REPO = Path(__file__).resolve().parents[3]


def _focus(qtbot, w, widget):
    w.activateWindow()
    qtbot.waitUntil(lambda: w.isActiveWindow(), timeout=2000)
    widget.setFocus()
    qtbot.waitUntil(lambda: widget.hasFocus(), timeout=2000)


# -- 1. shortcuts ------------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_letter_shortcuts_work_while_the_cube_size_box_has_focus(qtbot, mesh_file, make_window):
    w = make_window(mesh_file)
    st, box = w.state, w.params.box
    _focus(qtbot, w, box)
    qtbot.keyClick(box, Qt.Key.Key_N)
    assert st.peak_index == 1
    qtbot.keyClick(box, Qt.Key.Key_P)
    assert st.peak_index == 0
    qtbot.keyClick(box, Qt.Key.Key_A)
    assert len(st.accepted) == 1
    qtbot.keyClick(box, Qt.Key.Key_R)
    assert len(st.rejected) == 1
    assert box.hasFocus()
    box.lineEdit().selectAll()  # digits still go into the box
    qtbot.keyClicks(box, "0.25")
    assert box.lineEdit().text() == "0.25"


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_letter_shortcuts_work_while_the_kind_selector_has_focus(qtbot, mesh_file, make_window):
    w = make_window(mesh_file)
    st, combo = w.state, w.peaks.kind
    _focus(qtbot, w, combo)
    qtbot.keyClick(combo, Qt.Key.Key_N)
    assert st.peak_index == 1 and st.kind == "sphere"
    spin = w.peaks.spin  # the current-row spinner too
    _focus(qtbot, w, spin)
    qtbot.keyClick(spin, Qt.Key.Key_P)
    assert st.peak_index == 0
    _focus(qtbot, w, combo)
    qtbot.keyClick(combo, Qt.Key.Key_A)
    assert len(st.accepted) == 1 and st.kind == "sphere"


# -- 2. stale errors ----------------------------------------------------------------------
def test_an_error_clears_on_the_next_success_and_never_reaches_a_window_grab(
    tmp_path, mesh_file, monkeypatch, make_window
):
    import app.views.actions as actions
    import app.views.scene.screenshot as screenshot
    from app.views.dialogs import ExportDialog, ExportOptions

    w = make_window(mesh_file)
    out = tmp_path / "out"
    out.mkdir()
    answer = {}
    monkeypatch.setattr(actions.QFileDialog, "getSaveFileName", lambda *a, **k: (answer["path"], ""))
    answer["path"] = str(out / "table.txt")  # not a Table I format: an error
    w.actions_["save_table"].trigger()
    assert "Table I is written as" in w.state.error and "c62828" in w.message.styleSheet()
    monkeypatch.setattr(ExportDialog, "ask", classmethod(lambda cls, *a, **k: ExportOptions(str(out / "m.obj"))))
    w.actions_["export"].trigger()  # a success
    assert w.state.error == "" and w.message.text().startswith("Wrote m.obj")
    assert "c62828" not in w.message.styleSheet()
    seen = []
    real = screenshot.grab_window

    def spy(widget, path, **kw):
        seen.append((w.message.text(), w.message.styleSheet()))
        return real(widget, path, **kw)

    monkeypatch.setattr(screenshot, "grab_window", spy)
    w.state.error = "stale failure"
    w.actions_["save_table"].setEnabled(True)
    answer["path"] = str(out / "t.md")
    w.actions_["save_table"].trigger()  # a success again
    assert w.state.error == "" and w.message.text() == "Wrote t.md"
    answer["path"] = str(out / "window.png")
    w.actions_["grab"].trigger()
    assert (out / "window.png").is_file()
    assert seen and "stale failure" not in seen[0][0] and "c62828" not in seen[0][1]
    assert w.message.text() == "Wrote window.png"


# -- 4. closing during a vote -------------------------------------------------------------
def test_closing_during_a_vote_cancels_at_once_without_a_traceback(qtbot, mesh_file, monkeypatch, capfd, make_window):
    from app.controllers import jobs, workers

    started, release = threading.Event(), threading.Event()

    def slow(*args, **kwargs):  # a vote: no yield to stop at
        started.set()
        release.wait(30)
        return []

    monkeypatch.setattr(jobs, "engine_states", slow)
    w = make_window(synchronous=False)
    w.open_path(mesh_file)
    qtbot.waitUntil(started.is_set, timeout=20000)
    assert w.state.busy.startswith("Finding")
    w.close()  # returns with the vote still held: it waited for nothing
    assert not w.isVisible() and w.state.busy == ""
    assert workers.abandoned_running() and not release.is_set()
    release.set()  # the vote ends, unseen
    qtbot.waitUntil(lambda: not workers.abandoned_running(), timeout=10000)
    qtbot.wait(100)  # its late signals are delivered (to no one)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Signal source has been deleted" not in err, err


_QUIT_SCRIPT = textwrap.dedent("""
    import sys, threading, time
    from app.controllers import jobs
    import app.views.main_window as mw

    from app.controllers import workers

    def slow(*args, **kwargs):          # a vote that takes a minute, with no yield
        time.sleep(60)
        print("the vote ended", flush=True)
        return []

    jobs.engine_states = slow
    real = mw.MainWindow.closeEvent

    def watched(self, event):
        real(self, event)
        print(f"closed, vote running: {workers.abandoned_running()}", flush=True)

    mw.MainWindow.closeEvent = watched
    from qtpy.QtCore import QTimer
    from qtpy.QtWidgets import QApplication

    def poll():
        w = next((w for w in QApplication.topLevelWidgets() if isinstance(w, mw.MainWindow)), None)
        if w is not None and w.state.busy.startswith("Finding"):
            print("voting", flush=True)
            QTimer.singleShot(200, w.close)
        else:
            QTimer.singleShot(50, poll)

    QTimer.singleShot(0, poll)
    from app.__main__ import main
    sys.exit(main([sys.argv[1], "--no-restore"]))
""")


@pytest.mark.slow  # the viewer in a subprocess
def test_the_viewer_quits_promptly_during_a_vote(tmp_path, mesh_file):
    home = tmp_path / "home"
    home.mkdir()
    env = {
        **os.environ,
        "QT_QPA_PLATFORM": "xcb",
        "HOME": str(home),
        "XDG_CONFIG_HOME": str(home / ".config"),
        "XDG_DATA_HOME": str(home / ".local"),
        "HOUGH_SIMPLIFY_AUTOSAVE_DIR": str(tmp_path / "autosave"),
        "PYTHONPATH": str(REPO),
    }
    r = subprocess.run(
        [sys.executable, "-c", _QUIT_SCRIPT, str(mesh_file)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "voting" in r.stdout
    assert "closed, vote running: True" in r.stdout, r.stdout  # the window closed without waiting
    assert "the vote ended" not in r.stdout, r.stdout  # and the process ended before the vote
    assert "Traceback" not in r.stderr and "Signal source" not in r.stderr, r.stderr
    assert not list((tmp_path / "autosave").glob("session-*.json"))  # a clean exit


# -- 3. unsaved edits ---------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_open_and_quit_ask_before_dropping_unsaved_substitutions(tmp_path, mesh_file, monkeypatch, make_window):
    from qtpy.QtCore import QTimer
    from qtpy.QtWidgets import QApplication, QMessageBox

    import app.views.actions as actions

    w = make_window(mesh_file, confirm_unsaved=True)
    assert not w.controller.files.unsaved_edits()
    w.controller.edits.accept()
    assert w.controller.files.unsaved_edits()
    other = tmp_path / "other.obj"
    other.write_bytes(Path(mesh_file).read_bytes())
    seen = []

    def click_cancel():  # the real QMessageBox, answered Cancel
        box = QApplication.activeModalWidget()
        seen.append(box.objectName() if box is not None else None)
        if box is not None:
            box.button(QMessageBox.StandardButton.Cancel).click()

    QTimer.singleShot(200, click_cancel)
    w.open_path(other)
    assert seen == ["unsaved_dialog"]
    assert w.state.mesh_path == str(mesh_file) and len(w.state.accepted) == 1
    answers = []
    monkeypatch.setattr(type(w), "ask_unsaved", lambda self, doing: answers.append(doing) or "cancel")
    w.close()
    assert w.isVisible() and answers == ["quitting"]  # Cancel keeps the window
    monkeypatch.setattr(type(w), "ask_unsaved", lambda self, doing: "save")
    ws = tmp_path / "saved.workspace.json"
    monkeypatch.setattr(actions.QFileDialog, "getSaveFileName", lambda *a, **k: (str(ws), ""))
    w.open_path(other)  # Save: a workspace, then the open
    assert ws.is_file() and w.state.mesh_path == str(other) and w.state.accepted == ()
    w.controller.edits.accept()
    monkeypatch.setattr(type(w), "ask_unsaved", lambda self, doing: "discard")
    w.close()
    assert not w.isVisible()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_no_question_without_unsaved_edits_or_when_bypassed(tmp_path, mesh_file, monkeypatch, make_window):
    from app.views.dialogs import ExportDialog, ExportOptions

    asked = []
    w = make_window(confirm_unsaved=True)
    monkeypatch.setattr(type(w), "ask_unsaved", lambda self, doing: asked.append(doing) or "cancel")
    w.open_path(mesh_file)
    w.controller.edits.accept()
    monkeypatch.setattr(ExportDialog, "ask", classmethod(lambda cls, *a, **k: ExportOptions(str(tmp_path / "m.obj"))))
    w.actions_["export"].trigger()  # exported: nothing unsaved
    assert not w.controller.files.unsaved_edits()
    w.controller.edits.accept()
    w.controller.edits.undo()  # back to what was exported
    w.open_path(mesh_file)
    assert asked == []
    w.controller.edits.accept()
    w.confirm_unsaved = False  # tests and figure mode
    w.close()
    assert asked == [] and not w.isVisible()


# -- 7. a clamped cube size ---------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_typed_cube_size_below_the_minimum_is_clamped_and_said_so(qtbot, mesh_file, monkeypatch, make_window):
    import houghcore.vote.grid as grid

    # a small machine: the box's minimum (the smallest interactive grid) stays a light vote
    monkeypatch.setattr(grid, "memory_budget", lambda: 8 * 4 * 160**3)
    w = make_window(mesh_file)
    st, box = w.state, w.params.box
    lo = box.minimum()
    _focus(qtbot, w, box)
    box.lineEdit().selectAll()
    typed = lo / 4
    qtbot.keyClicks(box, box.textFromValue(typed))
    qtbot.keyClick(box, Qt.Key.Key_Return)
    shown = w.message.text()
    assert f"s = {float(box.textFromValue(typed)):.6g} is beyond the smallest cube size; clamped to {lo:.6g}" in shown
    # the smallest size of the box makes a grid too large for memory here: then refused too, and said so
    if "refused" in shown:
        assert st.error == shown and st.cell_size == pytest.approx(box.value(), rel=1e-4) and st.cell_size > lo
    else:
        assert st.cell_size == pytest.approx(lo)
    # a cube size that fits: clamped and used
    w.params._redraw_range((0.05, 0.5))
    lo = box.minimum()
    box.lineEdit().selectAll()
    qtbot.keyClicks(box, box.textFromValue(lo / 2))
    qtbot.keyClick(box, Qt.Key.Key_Return)
    assert box.value() == pytest.approx(lo) and st.cell_size == pytest.approx(lo)
    assert st.error == "" and "clamped to" in w.message.text()


# -- 5. camera -----------------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_each_opened_mesh_gets_its_own_camera_and_the_up_axis_is_kept(qtbot, tmp_path, mesh_file, make_window):
    from houghcore import synthetic as S
    from houghcore.io.export import write_obj

    w = make_window(mesh_file)
    cam = w.scene.plotter.renderer.camera
    cam.zoom(4.0)
    cam.azimuth = 70  # the user moved the camera
    small = S.icosphere((50.0, -20.0, 10.0), 0.01, 2)
    path = tmp_path / "small.obj"
    write_obj(path, small.vertices, small.faces, number_format="%.9g")
    w.open_path(path)
    np.testing.assert_allclose(cam.focal_point, (50.0, -20.0, 10.0), atol=1e-3)
    dist = np.linalg.norm(np.subtract(cam.position, cam.focal_point))
    assert dist < 0.2, dist  # fitted to a 0.02-wide mesh
    d = np.subtract(cam.position, cam.focal_point) / dist
    np.testing.assert_allclose(d, np.ones(3) / np.sqrt(3), atol=1e-6)  # the default view again
    np.testing.assert_allclose(cam.up, (0, 0, 1), atol=1e-6)
    w.actions_["up_y"].trigger()  # View > Up axis > Y up
    assert w.state.up_axis == "y" and w.actions_["up_y"].isChecked() and not w.actions_["up_z"].isChecked()
    np.testing.assert_allclose(cam.up, (0, 1, 0), atol=1e-6)
    w.controller.display.camera_preset("+x")
    np.testing.assert_allclose(cam.up, (0, 1, 0), atol=1e-6)
    ws = tmp_path / "ws.json"
    w.controller.files.save_workspace(ws)
    import json

    assert json.loads(ws.read_text())["view"]["up_axis"] == "y"
    w2 = make_window(settings_dir=tmp_path / "second")
    w2.open_path(ws)
    assert w2.state.up_axis == "y" and w2.actions_["up_y"].isChecked()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_plate_opened_after_another_mesh_is_not_clipped_when_the_docks_settle(
    qtbot, tmp_path, mesh_file, make_window
):
    """Defect 8: plate_holes was clipped at both sides at start-up and when opened after the
    cow: the camera was fitted before the docks widened. Pixels of the 3-D view."""
    from qtpy.QtWidgets import QApplication

    from houghcore import synthetic as S
    from houghcore.io.export import write_obj

    plate = S.box((0.0, 0.0, 0.0), (12.0, 4.0, 0.3), 1)
    path = tmp_path / "plate.obj"
    write_obj(path, plate.vertices, plate.faces, number_format="%.9g")
    w = make_window(mesh_file)
    w.open_path(path)
    view = w.scene.widget
    before = view.width()
    docks = [w.docks["peaks"], w.docks["plot"]]
    w.resizeDocks(docks, [d.width() + 150 for d in docks], Qt.Orientation.Horizontal)  # the docks widen
    qtbot.waitUntil(lambda: view.width() < before - 200, timeout=3000)
    for _ in range(3):
        qtbot.wait(30)
        QApplication.processEvents()
    img = w.scene.screenshot(None).astype(int)[..., :3]
    x1 = int(round(w.scene.model_viewport()[2] * img.shape[1]))
    cols = np.flatnonzero((np.abs(img[:, :x1] - 255).sum(-1) > 30).any(axis=0))
    assert cols[0] > 0 and cols[-1] < x1 - 1, (cols[0], cols[-1], x1)  # both sides shown
    assert cols[-1] - cols[0] > 0.6 * x1  # fitted, not tiny


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_y_up_obj_stands_up_a_flat_stl_lies_flat_and_a_chosen_axis_is_kept(qtbot, tmp_path, make_window):
    """Defect 9: a Y-up OBJ such as the cow opened lying on its side (no up-axis guess)."""
    import trimesh

    from houghcore import synthetic as S
    from houghcore.io.export import write_obj

    def ellipsoid(ext):
        ico = S.icosphere((0.0, 0.0, 0.0), 1.0, 2)
        return ico.vertices * (np.asarray(ext) / 2.0), ico.faces

    animal = tmp_path / "animal.obj"  # long in x, standing in y, narrow in z: the cow's shape
    write_obj(animal, *ellipsoid((10.4, 6.4, 3.4)), number_format="%.9g")
    tray = tmp_path / "tray.stl"  # a CAD part lying in XZ (as 1002_tray_bottom.STL)
    trimesh.Trimesh(*ellipsoid((30.0, 1.0, 30.0))).export(tray)
    plate = tmp_path / "plate.stl"  # a CAD part lying in XY (as plate_holes.STL)
    trimesh.Trimesh(*ellipsoid((20.0, 30.0, 1.2))).export(plate)
    w = make_window(animal)
    cam = w.scene.plotter.renderer.camera
    assert w.state.up_axis == "y" and w.actions_["up_y"].isChecked()
    np.testing.assert_allclose(cam.up, (0, 1, 0), atol=1e-6)
    assert "Y up" in w.state.status and "View > Up axis" in w.state.status
    w.open_path(plate)
    assert w.state.up_axis == "z"
    np.testing.assert_allclose(cam.up, (0, 0, 1), atol=1e-6)
    w.open_path(tray)
    assert w.state.up_axis == "y"
    w.actions_["up_z"].trigger()  # the user's choice ...
    w.open_path(animal)
    assert w.state.up_axis == "z"  # ... is kept for the next mesh
    np.testing.assert_allclose(cam.up, (0, 0, 1), atol=1e-6)


@pytest.mark.slow  # the viewer in a subprocess
def test_figure_mode_up_flag(tmp_path, mesh_file):
    import json

    ws = tmp_path / "ws.json"
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb"}
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            str(mesh_file),
            "--up",
            "y",
            "--camera",
            "isometric",
            "--save-workspace",
            str(ws),
            "--size",
            "200x160",
        ],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    doc = json.loads(ws.read_text())
    assert doc["view"]["up_axis"] == "y"
    np.testing.assert_allclose(doc["camera"]["view_up"], (0, 1, 0), atol=1e-6)


# -- 6. dialogs remember ------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_dialogs_remember_folder_and_options_and_never_default_beside_the_mesh(
    tmp_path, mesh_file, monkeypatch, make_window
):
    from qtpy.QtWidgets import QDialog

    import app.views.actions as actions
    from app.views.dialogs import ScreenshotDialog

    w = make_window(mesh_file)
    mesh_dir = str(Path(mesh_file).parent)
    asked = []
    out = tmp_path / "figures"
    out.mkdir()
    monkeypatch.setattr(
        actions.QFileDialog,
        "getSaveFileName",
        lambda parent, title, default, *a: asked.append(default) or (str(out / "t.md"), ""),
    )
    w.actions_["save_table"].trigger()
    assert os.path.dirname(asked[0]) != mesh_dir  # documents or home, not beside the input
    assert os.path.basename(asked[0]) == "two_spheres.table.md"
    w.actions_["save_table"].trigger()
    assert os.path.dirname(asked[1]) == str(out)  # the last export folder
    shown = []

    def run(dlg):
        shown.append((dlg.path.edit.text(), dlg.transparent.isChecked(), dlg.scale.currentIndex()))
        dlg.transparent.setChecked(True)
        dlg.scale.setCurrentIndex(1)
        dlg.path.edit.setText(str(out / "view.png"))
        return QDialog.DialogCode.Accepted

    monkeypatch.setattr(ScreenshotDialog, "exec", run)
    w.actions_["screenshot"].trigger()
    w.actions_["screenshot"].trigger()
    assert shown[0] == (str(out / "two_spheres.png"), False, 0)
    assert shown[1][1:] == (True, 1)  # the options of last time
    assert (out / "view.png").is_file()

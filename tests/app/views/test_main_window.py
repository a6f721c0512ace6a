"""The whole window with the real 3-D view on Xvfb: shortcuts, peaks, busy indicator, drops."""

from __future__ import annotations

import time

import numpy as np
import pytest
from qtpy.QtCore import QMimeData, QPointF, Qt, QUrl
from qtpy.QtGui import QDropEvent

from app.views.main_window import BUSY_DELAY_MS, PULSE_MS, PULSE_STEPS


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_shortcuts_accept_undo_redo_change_the_shown_faces(qtbot, mesh_file, make_window):
    w = make_window(mesh_file)
    st, scene = w.state, w.scene
    n0 = len(scene.shown_faces())
    assert n0 == st.mesh.n_faces == 1280 + 320 + 6 * 16 * 2
    w.activateWindow()
    qtbot.waitUntil(lambda: w.isActiveWindow(), timeout=2000)
    faces = len(st.candidate.faces)
    qtbot.keyClick(w, Qt.Key.Key_A)
    assert len(st.accepted) == 1
    assert len(scene.shown_faces()) == n0 - faces
    assert w.substitutions.lists["accepted"].count() == 1
    assert w.stats.value("faces", "after") == f"{n0 - faces:,}"
    qtbot.keyClick(w, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert st.accepted == () and len(scene.shown_faces()) == n0
    assert w.substitutions.lists["accepted"].count() == 0
    qtbot.keyClick(w, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
    assert len(st.accepted) == 1 and len(scene.shown_faces()) == n0 - faces
    qtbot.keyClick(w, Qt.Key.Key_R)  # reject the next peak
    assert len(st.rejected) == 1 and w.substitutions.lists["rejected"].count() == 1


def test_choosing_a_peak_updates_candidate_layer_and_plot(mesh_file, make_window):
    w = make_window(mesh_file)
    st = w.state
    i = next(k for k, r in enumerate(st.peaks) if r.status == "sphere" and abs(r.radius - 0.6) < 0.01)
    w.peaks.table.selectRow(i)
    assert st.peak_index == i
    fit = st.candidate
    b = np.asarray(w.scene.layer_dataset("candidate").bounds).reshape(3, 2)
    np.testing.assert_allclose(b.mean(axis=1), fit.primitive.center, atol=1e-3)
    np.testing.assert_allclose(b[:, 1] - b[:, 0], 2 * fit.primitive.radius, rtol=0.02)
    assert w.plot.shown is st.curve is not None
    assert "r = 0.6" in w.plot.ax.get_title()
    assert w.actions_["accept"].isEnabled()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_busy_indicator_after_delay_and_cancel(qtbot, mesh_file, make_window):
    w = make_window(mesh_file, synchronous=False)
    qtbot.waitUntil(lambda: bool(w.state.peaks) and not w.state.busy, timeout=15000)  # prefetches too
    peaks, good = w.state.peaks, w.state.cell_size

    def slow():
        for _ in range(200):
            time.sleep(0.02)
            yield ("progress",)

    w.controller.runner.submit("analysis", slow, label="Voting")
    assert w.state.busy == "Voting"
    # short work shows nothing: the indicator waits for a single-shot timer of BUSY_DELAY_MS
    # (checked on the timer, not by sleeping, so a loaded machine cannot make this flaky)
    assert not w.progress.isVisible()
    assert w._busy_timer.isActive() and w._busy_timer.interval() == BUSY_DELAY_MS
    qtbot.waitUntil(lambda: w.cancel_button.isVisible(), timeout=2000)
    qtbot.mouseClick(w.cancel_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: not w.progress.isVisible(), timeout=2000)
    assert w.state.busy == "" and w.state.peaks == peaks and w.state.cell_size == good
    w.state.error = "something failed"
    assert w.message.text() == "something failed" and "c62828" in w.message.styleSheet()
    w.controller.shutdown()


def test_work_without_counts_steps_its_bar_slowly_not_with_qts_animation(qtbot, make_window):
    """Qt's indeterminate bar (range 0..0) animates at the display's rate, and each of its frames
    composited the whole window, 3-D view included, through OpenGL: a second of CPU taken from
    the first analysis on software Mesa. The bar steps every PULSE_MS instead."""
    import threading

    w = make_window(synchronous=False)
    gate = threading.Event()
    w.controller.runner.submit("trim", lambda: gate.wait(20), label="Trimming the primitives")
    try:
        qtbot.waitUntil(lambda: w.progress.isVisible(), timeout=5000)
        assert (w.progress.minimum(), w.progress.maximum()) == (0, PULSE_STEPS) and not w.progress.isTextVisible()
        assert w._pulse.isActive() and w._pulse.interval() == PULSE_MS
        first = w.progress.value()
        qtbot.waitUntil(lambda: w.progress.value() != first, timeout=5 * PULSE_MS + 2000)
    finally:
        gate.set()
    qtbot.waitUntil(lambda: not w.progress.isVisible(), timeout=5000)
    assert not w._pulse.isActive()


def test_drop_opens_the_file_and_remembers_it(mesh_file, make_window):
    w = make_window()
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(mesh_file))])
    event = QDropEvent(
        QPointF(10, 10), Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier
    )
    w.dropEvent(event)
    assert w.state.mesh.name == "two_spheres.obj"
    assert w.windowTitle().endswith("two_spheres.obj")
    assert w.recent_files()[0] == str(mesh_file)


def test_bad_file_shows_an_error_and_keeps_the_mesh(tmp_path, mesh_file, make_window):
    w = make_window(mesh_file)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    w.open_path(bad)
    assert "bad.obj" in w.state.error and w.state.mesh.name == "two_spheres.obj"
    assert w.state.peaks


def _settle(qtbot):
    for _ in range(4):
        qtbot.wait(30)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_window_fits_a_laptop_screen_its_docks_stay_and_no_column_is_cut(qtbot, mesh_file, make_window):
    """Defect 11: the window could not be shorter than 891 px (a 1366 x 768 screen), the
    docks widened after the first frame and with the candidates (the model jumped), and the
    peaks table's "bytes saved" column and the accepted list's lines were cut."""
    from qtpy.QtCore import QRect

    w = make_window(size=(1366, 700))
    _settle(qtbot)
    hint = w.minimumSizeHint()
    assert hint.width() <= 1366 and hint.height() <= 700, hint
    assert (w.width(), w.height()) == (1366, 700)
    view = w.scene.widget
    first = (view.x(), view.width())
    w.open_path(mesh_file)
    _settle(qtbot)
    assert w.controller.edits.accept()
    w.state.kind = "plane"
    w.state.kind = "sphere"
    _settle(qtbot)
    assert (view.x(), view.width()) == first  # the model never moves
    table = w.peaks.table
    for c in range(5):  # rank .. bytes saved: inside the table as it is shown
        assert table.columnViewportPosition(c) + table.columnWidth(c) <= table.viewport().width(), c
        assert table.columnWidth(c) >= table.horizontalHeader().sectionSizeHint(c)
    lst = w.substitutions.lists["accepted"]
    item = lst.item(0)
    rect = lst.visualItemRect(item)
    text = lst.fontMetrics().boundingRect(QRect(0, 0, rect.width(), 10_000), Qt.TextFlag.TextWordWrap, item.text())
    assert rect.right() <= lst.viewport().width() and text.height() <= rect.height(), (rect, text)


def test_the_first_window_fits_the_screen(make_window, monkeypatch):
    from qtpy.QtCore import QRect
    from qtpy.QtWidgets import QApplication

    from app.views import main_window

    room = QApplication.primaryScreen().availableGeometry()
    w = make_window(size=None)  # the size the window gives itself
    assert w.width() <= room.width() and w.height() <= room.height()
    laptop = QRect(0, 0, 1366, 740)  # 1366 x 768 less a taskbar
    screen = type("Screen", (), {"availableGeometry": lambda self: laptop})()
    monkeypatch.setattr(w, "screen", lambda: screen)
    assert main_window.fitting_size(w) == (1366, 700)  # was always 1400 x 900


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_long_work_says_what_it_does_with_counts(qtbot, mesh_file, make_window):
    """Defect 13: a minute of CAD work showed only an indeterminate bar."""
    import threading

    from app.controllers.workers import report

    w = make_window(mesh_file, synchronous=False)
    gate = threading.Event()

    def job():  # in the worker thread, as the engine's jobs
        report("primitive", 2, 5)
        gate.wait(20)

    w.controller.runner.submit("trim", job, label="Trimming the primitives")
    try:
        qtbot.waitUntil(lambda: w.progress.isVisible() and w.progress.maximum() == 5, timeout=5000)
        assert w.busy_label.text().startswith("Trimming the primitives: primitive 2 of 5")
        assert w.progress.value() == 2 and w.progress.text() == "2 of 5" and w.state.busy_counts == (2, 5)
    finally:
        gate.set()
    qtbot.waitUntil(lambda: not w.progress.isVisible(), timeout=5000)
    assert w.state.busy == "" and w.state.busy_counts == ()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_jobs_report_their_steps_and_counts(mesh_file, make_window):
    w = make_window(mesh_file)
    st, seen = w.state, []
    w.controller.runner.activity.connect(seen.append)
    assert w.controller.edits.accept() and w.controller.edits.accept()
    st.cell_size = st.cell_size * 0.9  # a new cube size: the engine starts again and re-takes both
    assert len(st.accepted) == 2
    faces = f"{st.mesh.n_faces:,}"
    assert any(s.startswith(f"Finding spheres: voting and ranking sphere on {faces} faces") for s in seen), seen
    assert any(s.endswith("substitution 1 of 2") for s in seen) and any(s.endswith("substitution 2 of 2") for s in seen)
    assert any("Measuring the error: decoding 2 primitive(s) 1 of 3" in s for s in seen), seen


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_screenshot_dialog_shows_its_title_and_makes_a_figure_of_a_chosen_width(
    qtbot, tmp_path, mesh_file, make_window, monkeypatch
):
    """Defect 11: the screenshot dialog's title was truncated and it had no figure-size field."""
    import re

    from qtpy.QtWidgets import QDialog

    from app.views.dialogs import ScreenshotDialog

    w = make_window(mesh_file)
    dlg = ScreenshotDialog(str(tmp_path / "a.png"), w)
    qtbot.addWidget(dlg)
    dlg.show()
    qtbot.waitExposed(dlg)
    assert dlg.width() >= dlg.fontMetrics().horizontalAdvance(dlg.windowTitle()) + 100  # room for it and the buttons
    dlg.close()
    out = tmp_path / "fig.pdf"

    def run(d):
        d.path.edit.setText(str(out))
        d.figure_size.setCurrentIndex(1)  # 3.5 in (a column)
        return QDialog.DialogCode.Accepted

    monkeypatch.setattr(ScreenshotDialog, "exec", run)
    w.actions_["screenshot"].trigger()
    box = re.search(rb"/MediaBox \[\s*0 0 ([0-9.]+) ([0-9.]+)\s*\]", out.read_bytes())
    assert box and float(box.group(1)) == pytest.approx(252.0, abs=0.5)

"""Focus and the status line: undo and redo whatever has focus, an error gone with the next
success, a cube-size box whose own minimum is never refused, and the end of the list said."""

from __future__ import annotations

import pytest
from qtpy.QtCore import Qt
from qtpy.QtWidgets import QApplication


def _focus(qtbot, w, widget):
    w.activateWindow()
    qtbot.waitUntil(lambda: w.isActiveWindow(), timeout=2000)
    widget.setFocus()
    qtbot.waitUntil(lambda: widget.hasFocus(), timeout=2000)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_undo_and_redo_work_while_a_spin_box_has_focus(qtbot, mesh_file, make_window):
    w = make_window(mesh_file)
    st = w.state
    assert w.controller.edits.accept() and len(st.accepted) == 1
    for box in (w.params.box, w.peaks.spin):
        _focus(qtbot, w, box)
        qtbot.keyClick(box, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
        assert len(st.accepted) == 0, "Ctrl+Z did nothing"
        qtbot.keyClick(box, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
        assert len(st.accepted) == 1, "Ctrl+Shift+Z did nothing"
        qtbot.keyClick(box, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
        qtbot.keyClick(box, Qt.Key.Key_Y, Qt.KeyboardModifier.ControlModifier)
        assert len(st.accepted) == 1, "Ctrl+Y did nothing"
        assert box.hasFocus()
    QApplication.processEvents()


def _red(w) -> bool:
    return "c62828" in w.message.styleSheet()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_red_error_goes_with_the_next_success(mesh_file, make_window):
    w = make_window(mesh_file)
    st = w.state
    for succeed in (
        lambda: w.actions_["next_peak"].trigger(),  # the next peak (N)
        lambda: setattr(st, "kind", "plane"),  # another kind listed
        lambda: setattr(st, "cell_size", st.cell_size_range[1] / 2),  # a cube size voted
    ):
        w.actions_["save_table"].setEnabled(True)
        st.error = "table.txt: Table I is written as .md, .csv or .json"
        assert _red(w)
        succeed()
        assert st.error == "" and not _red(w), st.error
        assert w.message.text() == st.status


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_cube_size_boxs_own_minimum_is_never_refused(mesh_file, monkeypatch, make_window):
    import houghcore.vote.grid as grid

    monkeypatch.setattr(grid, "memory_budget", lambda: 4 * 120**3)  # a small machine: ~120^3 cubes fit
    w = make_window(mesh_file)
    st, box = w.state, w.params.box
    lo, hi = st.cell_size_range
    assert st.cell_size_floor > 0 and box.minimum() >= st.cell_size_floor  # lo / 10 would need 2 GB
    w.controller.analysis.grid_for(box.minimum())  # fits
    st.cell_size = box.minimum()  # the box's down arrow held to its end
    assert st.error == "" and st.cell_size == box.minimum()
    st.cell_size = st.cell_size_floor * 0.3  # far past it (a script): refused, and says what fits
    assert f"the smallest that fits is {st.cell_size_floor:.6g}" in st.error
    w.params.slider.setValue(10)
    w.params.slider.setValue(0)  # the slider's own minimum fits too
    assert st.error == "" and st.cell_size == pytest.approx(max(lo, st.cell_size_floor))


def test_the_open_dialog_starts_beside_the_mesh_shown(tmp_path, mesh_file, monkeypatch, make_window):
    import os

    import app.views.actions as actions

    w = make_window()
    started = []
    monkeypatch.setattr(
        actions.QFileDialog, "getOpenFileName", lambda parent, title, where, *a: started.append(where) or ("", "")
    )
    w.actions_["open"].trigger()
    assert started[-1] == ""  # nothing open, nothing remembered: the current directory
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    w.settings.setValue("dirs/open", str(elsewhere))
    w.actions_["open"].trigger()
    assert started[-1] == str(elsewhere)
    w.open_path(mesh_file)  # e.g. from the command line or Open recent
    w.actions_["open"].trigger()
    assert started[-1] == os.path.dirname(os.path.abspath(mesh_file))  # the current directory before


def test_save_workspace_starts_beside_the_mesh_shown(tmp_path, mesh_file, monkeypatch, make_window):
    """Defect 15: Save workspace started in $HOME (or the last export folder), not beside the
    mesh a workspace belongs with (and names by a relative path)."""
    import os

    import app.views.actions as actions

    w = make_window(mesh_file)
    out = tmp_path / "exports"
    out.mkdir()
    w.settings.setValue("dirs/export", str(out))  # an earlier export went elsewhere
    asked = []
    monkeypatch.setattr(
        actions.QFileDialog, "getSaveFileName", lambda parent, title, default, *a: asked.append(default) or ("", "")
    )
    w.actions_["save_workspace"].trigger()
    assert asked == [os.path.join(os.path.dirname(os.path.abspath(mesh_file)), "two_spheres.workspace.json")]
    monkeypatch.setattr(os, "access", lambda *a, **k: False)  # a read-only folder: the export folder
    w.actions_["save_workspace"].trigger()
    assert asked[-1] == str(out / "two_spheres.workspace.json")

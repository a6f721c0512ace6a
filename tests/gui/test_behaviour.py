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
import time
from pathlib import Path

import numpy as np
import pytest
from qtpy.QtCore import QSettings, Qt

from app.main_window import create_window

REPO = Path(__file__).resolve().parents[2]


def _window(qtbot, tmp_path, *, synchronous=True, **kw):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = create_window(synchronous=synchronous, settings=settings, **kw)
    qtbot.addWidget(w)
    w.resize(1100, 750)
    w.show()
    qtbot.waitExposed(w)
    return w


def _focus(qtbot, w, widget):
    w.activateWindow()
    qtbot.waitUntil(lambda: w.isActiveWindow(), timeout=2000)
    widget.setFocus()
    qtbot.waitUntil(lambda: widget.hasFocus(), timeout=2000)


# -- 1. shortcuts ------------------------------------------------------------------------
def test_letter_shortcuts_work_while_the_cube_size_box_has_focus(qtbot, tmp_path, mesh_file):
    w = _window(qtbot, tmp_path)
    w.open_path(mesh_file)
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
    box.lineEdit().selectAll()                              # digits still go into the box
    qtbot.keyClicks(box, "0.25")
    assert box.lineEdit().text() == "0.25"


def test_letter_shortcuts_work_while_the_kind_selector_has_focus(qtbot, tmp_path, mesh_file):
    w = _window(qtbot, tmp_path)
    w.open_path(mesh_file)
    st, combo = w.state, w.peaks.kind
    _focus(qtbot, w, combo)
    qtbot.keyClick(combo, Qt.Key.Key_N)
    assert st.peak_index == 1 and st.kind == "sphere"
    spin = w.peaks.spin                                     # the current-row spinner too
    _focus(qtbot, w, spin)
    qtbot.keyClick(spin, Qt.Key.Key_P)
    assert st.peak_index == 0
    _focus(qtbot, w, combo)
    qtbot.keyClick(combo, Qt.Key.Key_A)
    assert len(st.accepted) == 1 and st.kind == "sphere"

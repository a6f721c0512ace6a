"""The tests never write the user's settings: a window made without ``settings=`` writes its
recent files into this run's temporary folder (tests/app/conftest.py), and so would a viewer
subprocess (it inherits ``XDG_CONFIG_HOME`` and ``XDG_DATA_HOME``)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from qtpy.QtCore import QSettings, QStandardPaths

from app.views.main_window import create_window


def _inside(path, folder) -> bool:
    return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))


def test_default_settings_and_app_data_are_the_runs_own(qtbot, mesh_file):
    config, data = os.environ.get("XDG_CONFIG_HOME", ""), os.environ.get("XDG_DATA_HOME", "")
    assert config and data and _inside(config, tempfile.gettempdir()) and _inside(data, tempfile.gettempdir())
    w = create_window(synchronous=True)  # no settings= given: the viewer's defaults
    qtbot.addWidget(w)
    w.open_path(mesh_file)
    w.settings.sync()
    where = w.settings.fileName()
    assert _inside(where, config), where  # the user's ~/.config/hough-simplify before
    assert str(mesh_file) in Path(where).read_text()  # the recent file went there
    assert _inside(QSettings("hough-simplify", "viewer").fileName(), config)
    app_data = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    assert _inside(app_data, data)  # the autosave folder's parent

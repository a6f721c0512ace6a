"""The radius criterion plot on screen: it follows the state after a save, and each kind's
panel says what it shows (pixels grabbed from the screen, not from ``QWidget.grab``, which
forces a paint the screen may never get)."""

from __future__ import annotations

import numpy as np
import pytest
from qtpy.QtCore import QPoint, QSettings
from qtpy.QtWidgets import QApplication

from app.views.main_window import create_window


@pytest.fixture
def window(qtbot, tmp_path, mesh_file):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = create_window(synchronous=True, settings=settings)
    qtbot.addWidget(w)
    w.resize(1100, 750)
    w.show()
    qtbot.waitExposed(w)
    w.open_path(mesh_file)
    assert len(w.state.peaks) >= 2
    return w


def _on_screen(widget) -> np.ndarray:
    """The widget's pixels as the screen shows them."""
    QApplication.processEvents()
    g = widget.mapToGlobal(QPoint(0, 0))
    img = QApplication.primaryScreen().grabWindow(0, g.x(), g.y(), widget.width(), widget.height()).toImage()
    img = img.convertToFormat(img.Format.Format_RGB888)
    buf = np.frombuffer(img.constBits(), np.uint8)
    return buf.reshape(img.height(), img.bytesPerLine())[:, : 3 * img.width()].copy()


def _settle(qtbot):
    for _ in range(5):
        qtbot.wait(40)


@pytest.mark.parametrize("suffix", [".pdf", ".svg"])
def test_the_plot_on_screen_follows_the_peak_after_a_vector_save(qtbot, tmp_path, window, suffix):
    plot, st = window.plot, window.state
    st.peak_index = 0
    _settle(qtbot)
    first = _on_screen(plot.canvas)
    st.peak_index = 1
    _settle(qtbot)
    second = _on_screen(plot.canvas)
    assert not np.array_equal(first, second)  # the plot follows the peak before a save
    plot.save(tmp_path / f"criterion{suffix}")
    assert (tmp_path / f"criterion{suffix}").is_file()
    st.peak_index = 0
    _settle(qtbot)
    assert np.array_equal(_on_screen(plot.canvas), first)  # froze on peak 2 before the fix
    st.peak_index = 1
    _settle(qtbot)
    assert np.array_equal(_on_screen(plot.canvas), second)

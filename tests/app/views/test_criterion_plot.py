"""The radius criterion plot on screen: it follows the state after a save, and each kind's
panel says what it shows (pixels grabbed from the screen, not from ``QWidget.grab``, which
forces a paint the screen may never get)."""

from __future__ import annotations

import numpy as np
import pytest
from qtpy.QtCore import QPoint
from qtpy.QtWidgets import QApplication


@pytest.fixture
def window(make_window, mesh_file):
    w = make_window(mesh_file)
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


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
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


def _texts(plot) -> list[str]:
    fig = plot.figure
    out = [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]
    return [t for t in out if t]


def test_each_radius_is_named_once_the_legend_is_beside_the_curves_and_the_axis_near_the_peak(window):
    plot, st = window.plot, window.state
    st.peak_index = 0
    curve, fit = st.curve, st.candidate
    assert curve is not None and fit is not None
    plot.canvas.draw()
    texts = _texts(plot)
    fitted = f"{fit.primitive.radius:.4g}"
    assert f"sphere r = {fitted} (fitted)" in plot.ax.get_title()
    assert f"criterion max, r = {curve.radius:.4g}" in texts and f"fitted sphere, r = {fitted}" in texts
    assert not any("chosen r" in t for t in texts)  # "chosen r" beside a title with another r before
    # the legend is beside the axes, never over the curves
    legend = plot.figure.legends[0] if plot.figure.legends else plot.ax.get_legend()
    box, axes = legend.get_window_extent(), plot.ax.get_window_extent()
    assert box.x0 >= axes.x1 - 1 or box.y0 >= axes.y1 - 1 or box.y1 <= axes.y0 + 1, (box, axes)
    # the x-axis ends near the peak, not at the farthest face
    lo, hi = plot.ax.get_xlim()
    top = max(curve.radius, fit.primitive.radius)
    assert lo == 0.0 and hi <= 2.5 * top + 1e-9 and hi < curve.radii[-1]
    assert curve.radius / hi >= 0.3


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_kind_without_a_radius_criterion_says_so_with_no_empty_axes(qtbot, window):
    plot, st = window.plot, window.state
    st.kind = "plane"
    qtbot.waitUntil(lambda: bool(st.peaks) and st.peaks[0].kind == "plane", timeout=20000)
    assert plot.shown is None
    assert not plot.ax.axison  # empty 0..1 axes before
    assert plot.ax.texts and plot.ax.texts[0].get_text().startswith("No radius criterion for a plane")


def test_a_peak_step_shows_the_3d_frame_before_the_plot_is_redrawn(qtbot, window):
    """The plot's artists were rebuilt before the 3-D view's frame, and its draw (0.27 s of
    constrained layout on the cow) ran before the window showed that frame: seen from
    outside, a peak step took twice its frame. The plot follows once the frame is out."""
    plot, st, scene = window.plot, window.state, window.scene
    st.peak_index = 0
    plot.canvas.draw()
    order = []
    render, draw = scene.render, plot._draw
    scene.render = lambda: (order.append("frame"), render())[1]
    plot._draw = lambda fit: (order.append("plot"), draw(fit))[1]
    st.peak_index = 1
    assert order == ["frame"]
    qtbot.waitUntil(lambda: "plot" in order, timeout=5000)
    assert order[0] == "frame" and f"peak 2: sphere r = {st.candidate.primitive.radius:.4g}" in plot.ax.get_title()

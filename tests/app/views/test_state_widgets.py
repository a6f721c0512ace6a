"""Panels bound to the state, both directions (napari style): a user action assigns the
state; assigning the state redraws the widget without echoing back."""

from __future__ import annotations

from unittest.mock import MagicMock

import numpy as np
import pytest
from qtpy.QtCore import Qt

from app.controllers.controller import Controller
from app.model.state import LAYERS as STATE_LAYERS
from app.model.state import AppState, PeakRow, Substitution
from app.views.criterion_plot import CriterionPlot
from app.views.layers_panel import LayersPanel
from app.views.params_panel import ParamsPanel
from app.views.peaks_panel import PeaksPanel
from app.views.scene.view import LAYERS, SceneView
from app.views.stats_panel import StatsPanel
from app.views.substitutions_panel import SubstitutionsPanel
from houghcore import synthetic as S
from houghcore.assess.metrics import Counts, TableRow
from houghcore.io.load import from_arrays
from houghcore.kinds import Sphere


def _count(signal):
    seen = []
    signal.connect(lambda *a: seen.append(a[0]))
    return seen


def _rows(n=4):
    return tuple(
        PeakRow(
            i + 1,
            (i, 0, 0),
            100.0 - i,
            (float(i), 0.0, 0.0),
            0.5 + i,
            10 * (i + 1),
            "sphere",
            summary=f"r={0.5 + i:.4g}",
            error=0.001,
            bytes_saved=1000 - i,
            cell_size=0.1,
        )
        for i in range(n)
    )


def test_layer_names_match_the_scene_view():
    assert STATE_LAYERS == LAYERS


def test_cell_size_slider_assigns_state_and_revotes(qtbot):
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 2))
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=True)
    ctl.open_mesh(from_arrays(sc.vertices, sc.faces))
    panel = ParamsPanel(state)
    qtbot.addWidget(panel)
    before = state.grid_shape
    scene.reset_mock()
    panel.slider.setValue(panel.slider.value() + 200)  # as a drag would
    assert state.cell_size == pytest.approx(panel.slider.to_value(panel.slider.value()))
    assert state.grid_shape != before
    votes, grid = [c for c in scene.method_calls if c[0] == "set_volume"][-1].args[:2]
    assert grid.cell_size == state.cell_size and votes.shape == grid.shape
    assert panel.shape_label.text().startswith(" × ".join(map(str, grid.shape)))
    ctl.shutdown()


def test_state_moves_cell_size_widgets_without_echo(qtbot):
    state = AppState(cell_size_range=(0.01, 1.0))
    panel = ParamsPanel(state)
    qtbot.addWidget(panel)
    events = _count(state.events.cell_size)
    state.cell_size = 0.1
    assert events == [0.1]  # one event, no echo
    assert panel.slider.value() == panel.slider.to_pos(0.1) == 500
    assert panel.box.value() == pytest.approx(0.1)
    state.grid_shape = (3, 4, 5)
    assert panel.shape_label.text() == "3 × 4 × 5 cubes (60)"


def test_typing_a_cell_size_assigns_state(qtbot):
    state = AppState(cell_size_range=(0.01, 1.0), cell_size=0.1)
    panel = ParamsPanel(state)
    qtbot.addWidget(panel)
    panel.box.setValue(0.25)
    assert state.cell_size == pytest.approx(0.25)
    assert panel.slider.value() == panel.slider.to_pos(0.25)


def test_peak_list_and_spinner_both_ways(qtbot):
    state = AppState()
    panel = PeaksPanel(state)
    qtbot.addWidget(panel)
    state.peaks = _rows(4)
    assert panel.table.rowCount() == 4
    # the engine's columns: kind, faces, error %, bytes saved, votes / cube, parameters
    assert [panel.table.item(1, c).text() for c in range(1, 7)] == ["sphere", "20", "0.1", "999", "99 / s=0.1", "r=1.5"]
    events = _count(state.events.peak_index)
    panel.table.selectRow(2)  # user picks a row
    assert state.peak_index == 2 and panel.spin.value() == 3
    panel.spin.setValue(4)  # user steps the spinner
    assert state.peak_index == 3
    assert events == [2, 3]
    state.peak_index = 1  # state -> widgets
    assert panel.spin.value() == 2
    assert [i.row() for i in panel.table.selectionModel().selectedRows()] == [1]
    assert events == [2, 3, 1]


def test_accept_button_requests_and_follows_the_candidate(qtbot):
    state = AppState()
    panel = PeaksPanel(state)
    qtbot.addWidget(panel)
    state.peaks = _rows(2)
    assert not panel.accept_button.isEnabled()
    state.candidate = object()
    assert panel.accept_button.isEnabled()
    with qtbot.waitSignal(panel.acceptRequested, timeout=500):
        qtbot.mouseClick(panel.accept_button, Qt.MouseButton.LeftButton)


def test_substitution_list_shows_state_and_requests_removal(qtbot):
    state = AppState()
    panel = SubstitutionsPanel(state)
    qtbot.addWidget(panel)
    a = Substitution(Sphere(np.array((0.0, 0.0, 1.0)), 0.5, np.array((1, 2, 3))), (1, 2, 3), 0.1, 40.0)
    b = Substitution(Sphere(np.array((1.0, 0.0, 0.0)), 0.25, np.array((4, 5))), (4, 4, 4), 0.1, 20.0)
    state.accepted = (a, b)
    lst = panel.lists["accepted"]
    assert lst.count() == 2 and "r=0.25" in lst.item(1).text()
    assert not panel.remove_button.isEnabled()
    lst.setCurrentRow(1)
    with qtbot.waitSignal(panel.removeRequested, timeout=500) as sig:
        qtbot.mouseClick(panel.remove_button, Qt.MouseButton.LeftButton)
    assert sig.args == ["accepted", 1]


def test_layers_panel_both_ways(qtbot):
    state = AppState()
    panel = LayersPanel(state)
    qtbot.addWidget(panel)
    panel.visible["normals"].setChecked(True)
    assert state.layers["normals"].visible
    panel.opacity["candidate"].setValue(70)
    assert state.layers["candidate"].opacity == pytest.approx(0.7)
    events = _count(state.events.layers)
    state.set_layer("mesh", visible=False, opacity=0.2)
    assert not panel.visible["mesh"].isChecked() and panel.opacity["mesh"].value() == 20
    assert len(events) == 1
    panel.threshold.setValue(60)
    assert state.volume_threshold == pytest.approx(0.6)
    state.volume_threshold = 0.1
    assert panel.threshold.value() == 10


def test_stats_panel_shows_table_one(qtbot):
    state = AppState()
    panel = StatsPanel(state)
    qtbot.addWidget(panel)
    state.table = TableRow("cow", Counts(2903, 8706, 5804, 180177), Counts(2500, 7500, 5000, 150000), 2)
    assert panel.value("faces", "before") == "5,804"
    assert panel.value("faces", "after") == "5,000"
    assert panel.value("bytes", "% decrease") == "16.75 %"
    assert panel.primitives.text() == "cow: 2 primitives"  # no accepted list: the count, no wrong kind


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_criterion_plot_draws_the_current_curve_and_saves(qtbot, tmp_path):
    from houghcore.detectors.engine import start
    from houghcore.parameters import Parameters

    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3))  # level 2's chords lie past the default budget
    eng = start(from_arrays(sc.vertices, sc.faces), Parameters())
    cand = eng.ranking()[0]
    prov = cand.provenance  # the sphere detector's fit at the candidate's peak
    fit = eng.memory["sphere"]["fits"][(prov["scale"], tuple(prov["cell"]))][1]
    state = AppState()
    plot = CriterionPlot(state)
    qtbot.addWidget(plot)
    state.curve = fit.curve
    state.candidate = cand
    assert plot.shown is fit.curve
    lines = {ln.get_label(): ln for ln in plot.ax.get_lines()}
    np.testing.assert_array_equal(lines["$F_A - F_B$"].get_ydata(), fit.curve.fa - fit.curve.fb)
    marks = [ln for ln in plot.ax.get_lines() if list(ln.get_xdata()) == [fit.curve.radius] * 2]
    assert marks, "the chosen radius is marked"
    plot.save(tmp_path / "criterion.svg")
    plot.save(tmp_path / "criterion.pdf")
    assert (tmp_path / "criterion.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "criterion.pdf").read_bytes()[:5] == b"%PDF-"
    state.candidate = None
    assert plot.shown is None and not plot.ax.get_lines()


def test_criterion_plot_makes_its_canvas_just_after_the_first_candidates(qtbot, tmp_path):
    """No matplotlib figure before there is something to plot; then, once the candidates that
    asked for it are drawn (the next turn of the event loop), it draws and exports."""
    from app.model.state import PeakRow
    from houghcore.detectors.engine import start
    from houghcore.parameters import Parameters

    state = AppState()
    plot = CriterionPlot(state)
    qtbot.addWidget(plot)
    plot.show()
    assert not plot.materialized() and plot.placeholder_text() == "no peak"
    state.peaks = (PeakRow(1, (0, 0, 0), 5.0, (0.0, 0.0, 0.0), kind="cylinder", status="cylinder"),)
    assert not plot.materialized() and "No radius criterion for a cylinder" in plot.placeholder_text()
    qtbot.waitUntil(plot.materialized, timeout=5000)
    assert plot.placeholder_text() == ""
    assert "No radius criterion for a cylinder" in plot.ax.texts[0].get_text() and not plot.ax.axison
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3))  # level 2's chords lie past the default budget
    eng = start(from_arrays(sc.vertices, sc.faces), Parameters())
    cand = eng.ranking()[0]
    prov = cand.provenance
    fit = eng.memory["sphere"]["fits"][(prov["scale"], tuple(prov["cell"]))][1]
    state.curve = fit.curve
    state.candidate = cand
    assert plot.shown is fit.curve and len(plot.ax.get_lines()) >= 3
    plot.save(tmp_path / "criterion.png")
    assert (tmp_path / "criterion.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_criterion_plot_saved_before_any_candidate(qtbot, tmp_path):
    state = AppState()
    plot = CriterionPlot(state)
    qtbot.addWidget(plot)
    assert not plot.materialized()
    plot.save(tmp_path / "empty.svg")  # made on demand, the empty plot
    assert plot.materialized() and (tmp_path / "empty.svg").read_text().lstrip().startswith("<?xml")
    assert plot.ax.texts and plot.ax.texts[0].get_text() == "no peak"

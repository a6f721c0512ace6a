"""Layer controls: visibility, colour and opacity of every 3-D layer, plus the layers' knobs.

One row per layer of ``state.layers`` (checkbox, colour button, opacity slider), the
normals' length (fraction of the bounding-box diagonal), the heat volume's vote threshold
(fraction of the largest vote) and the colour-bar toggle. User handlers assign the state;
state handlers redraw inside ``signals_blocked``.
"""

from __future__ import annotations

from qtpy.QtCore import Qt
from qtpy.QtGui import QColor
from qtpy.QtWidgets import (
    QCheckBox,
    QColorDialog,
    QComboBox,
    QFormLayout,
    QGridLayout,
    QGroupBox,
    QLabel,
    QSlider,
    QToolButton,
    QVBoxLayout,
    QWidget,
)
from superqt.utils import signals_blocked

from app.model.state import VOLUME_MODES
from app.views.scene.colors import KIND_COLORS, LABELS, layer_label
from app.views.viewbase import StateView

NORMALS_MAX = 0.15  # longest normals: 15 % of the diagonal


def _slider(lo: int, hi: int, parent) -> QSlider:
    s = QSlider(Qt.Orientation.Horizontal, parent)
    s.setRange(lo, hi)
    return s


class LayersPanel(QWidget, StateView):
    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.visible, self.color, self.opacity = {}, {}, {}
        box = QWidget(self)
        grid = QGridLayout(box)
        grid.setContentsMargins(4, 4, 4, 4)
        for r, name in enumerate(state.layers):
            cb = QCheckBox(LABELS.get(name, name), box)
            cb.setObjectName(f"layer_{name}_visible")
            btn = QToolButton(box)
            btn.setObjectName(f"layer_{name}_color")
            btn.setFixedWidth(28)
            op = _slider(0, 100, box)
            op.setObjectName(f"layer_{name}_opacity")
            op.setToolTip("opacity")
            cb.toggled.connect(lambda on, n=name: self.state.set_layer(n, visible=bool(on)))
            btn.clicked.connect(lambda _=False, n=name: self._user_color(n))
            op.valueChanged.connect(lambda v, n=name: self.state.set_layer(n, opacity=v / 100.0))
            grid.addWidget(cb, r, 0)
            grid.addWidget(btn, r, 1)
            grid.addWidget(op, r, 2)
            self.visible[name], self.color[name], self.opacity[name] = cb, btn, op
        knobs = QGroupBox("Display", self)
        form = QFormLayout(knobs)
        self.normals_length = _slider(1, 1000, knobs)
        self.normals_length.setObjectName("normals_length")
        self.normals_length.setToolTip("length of the normals, fraction of the bounding-box diagonal")
        self.threshold = _slider(0, 100, knobs)
        self.threshold.setObjectName("volume_threshold")
        self.threshold.setToolTip("show cubes with at least this fraction of the largest vote")
        self.threshold_label = QLabel(knobs)
        self.volume_mode = QComboBox(knobs)
        self.volume_mode.setObjectName("volume_mode")
        self.volume_mode.addItems(VOLUME_MODES)
        self.volume_mode.setToolTip(
            "cubes: translucent heat volume; glyphs: cubes above the threshold; "
            "mip: maximum-intensity projection; slices: axis slices through the peak"
        )
        self.scalar_bar = QCheckBox("vote colour bar", knobs)
        self.scalar_bar.setObjectName("scalar_bar")
        form.addRow("normals length", self.normals_length)
        form.addRow("vote threshold", self.threshold)
        form.addRow("", self.threshold_label)
        form.addRow("volume mode", self.volume_mode)
        form.addRow(self.scalar_bar)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(box)
        lay.addWidget(knobs)
        lay.addStretch(1)

        self.normals_length.valueChanged.connect(
            lambda v: setattr(self.state, "normals_length", v / 1000.0 * NORMALS_MAX)
        )
        self.threshold.valueChanged.connect(lambda v: setattr(self.state, "volume_threshold", v / 100.0))
        self.volume_mode.currentTextChanged.connect(lambda t: setattr(self.state, "volume_mode", t))
        self.scalar_bar.toggled.connect(lambda on: setattr(self.state, "show_scalar_bar", bool(on)))
        self.bind("layers", self._redraw_layers)
        self.bind("normals_length", self._redraw_normals)
        self.bind("volume_threshold", self._redraw_threshold)
        self.bind("show_scalar_bar", self._redraw_scalar_bar)
        self.bind("volume_mode", self._redraw_volume_mode)
        self.bind("kind", self._redraw_kind)
        self.bind("max_votes", lambda _: self._redraw_threshold(self.state.volume_threshold), now=False)

    # -- user -> state -------------------------------------------------------------------
    def _user_color(self, name: str) -> None:
        current = QColor(self.state.layers[name].color or "#ffffff")
        picked = QColorDialog.getColor(current, self, f"Colour of {LABELS.get(name, name)}")
        if picked.isValid():
            self.state.set_layer(name, color=picked.name())

    # -- state -> widgets ----------------------------------------------------------------
    def _redraw_layers(self, layers) -> None:
        for name, style in layers.items():
            if name not in self.visible:
                continue
            with signals_blocked(self.visible[name]), signals_blocked(self.opacity[name]):
                self.visible[name].setChecked(style.visible)
                self.opacity[name].setValue(int(round(style.opacity * 100)))
            btn = self.color[name]
            if style.color:
                btn.setStyleSheet(f"background-color: {style.color}; border: 1px solid #777;")
                btn.setToolTip(style.color)
                btn.setEnabled(True)
            else:
                btn.setStyleSheet("")
                btn.setText("▦")
                btn.setToolTip(
                    "coloured by kind: " + ", ".join(f"{k} {c}" for k, c in KIND_COLORS.items())
                    if name == "accepted"
                    else "coloured by its colormap"
                )
                btn.setEnabled(False)

    def _redraw_normals(self, value: float) -> None:
        with signals_blocked(self.normals_length):
            self.normals_length.setValue(int(round(value / NORMALS_MAX * 1000)))

    def _redraw_threshold(self, value: float) -> None:
        with signals_blocked(self.threshold):
            self.threshold.setValue(int(round(value * 100)))
        top = self.state.max_votes
        self.threshold_label.setText(f"≥ {value * top:,.0f} votes" if top else f"≥ {value:.0%} of the largest vote")

    def _redraw_volume_mode(self, mode: str) -> None:
        with signals_blocked(self.volume_mode):
            self.volume_mode.setCurrentText(mode)

    def _redraw_kind(self, kind: str) -> None:
        if "candidate" in self.visible:
            self.visible["candidate"].setText(layer_label("candidate", kind))

    def _redraw_scalar_bar(self, on: bool) -> None:
        with signals_blocked(self.scalar_bar):
            self.scalar_bar.setChecked(bool(on))

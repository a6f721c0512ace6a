"""The cube size ``s``: a log-scale slider, an editable value in mesh units, the grid shape.

Bound to ``state.cell_size`` both ways without echo. The slider assigns on every move; the
controller debounces the re-vote and refuses (and snaps back) sizes whose grid would not
fit in memory, the message showing in the status bar.
"""

from __future__ import annotations

import math

from qtpy.QtCore import Qt, Signal
from qtpy.QtWidgets import QDoubleSpinBox, QFormLayout, QHBoxLayout, QLabel, QSlider, QWidget
from superqt.utils import signals_blocked

from app.views.viewbase import StateView

STEPS = 1000  # slider positions across the range (log scale)


class CellSizeSlider(QSlider):
    """A slider whose integer positions map log-uniformly onto ``[lo, hi]``."""

    def __init__(self, parent=None) -> None:
        super().__init__(Qt.Orientation.Horizontal, parent)
        self.setRange(0, STEPS)
        self.setSingleStep(5)
        self.setPageStep(50)
        self.lo, self.hi = 0.001, 1.0

    def to_value(self, pos: int) -> float:
        t = pos / STEPS
        return math.exp(math.log(self.lo) + t * (math.log(self.hi) - math.log(self.lo)))

    def to_pos(self, value: float) -> int:
        if value <= 0:
            return 0
        t = (math.log(value) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return int(round(min(max(t, 0.0), 1.0) * STEPS))


class CellSizeBox(QDoubleSpinBox):
    """The typed cube size: a value out of range is clamped to the nearest bound (never
    silently reverted) and ``clamped(typed, used)`` says so."""

    clamped = Signal(float, float)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setCorrectionMode(QDoubleSpinBox.CorrectionMode.CorrectToNearestValue)

    def _typed(self, text: str):
        body = text.strip()
        for affix in (self.prefix(), self.suffix()):
            body = body.replace(affix, "") if affix else body
        value, ok = self.locale().toDouble(body.strip())
        if not ok:
            try:
                value, ok = float(body), True
            except ValueError:
                return None
        return value if ok and math.isfinite(value) else None

    def fixup(self, text: str) -> str:
        value = self._typed(text)
        if value is not None and not self.minimum() <= value <= self.maximum():
            used = min(max(value, self.minimum()), self.maximum())
            self.clamped.emit(float(value), float(used))
            return self.textFromValue(used)
        return super().fixup(text) if hasattr(super(), "fixup") else text


class ParamsPanel(QWidget, StateView):
    """``clamped(typed, used)``: a typed cube size was out of the box's range (for the status bar)."""

    clamped = Signal(float, float)

    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.slider = CellSizeSlider(self)
        self.slider.setObjectName("cell_size_slider")
        self.slider.setToolTip("Edge s of the accumulator cubes (log scale)")
        self.box = CellSizeBox(self)
        self.box.clamped.connect(self.clamped)
        self.box.setObjectName("cell_size_box")
        self.box.setDecimals(5)
        self.box.setKeyboardTracking(False)  # assign on Return / focus-out / arrows
        self.box.setToolTip("Cube size s in mesh units")
        self.shape_label = QLabel("–", self)
        self.shape_label.setObjectName("grid_shape")
        row = QHBoxLayout()
        row.addWidget(self.slider, 1)
        row.addWidget(self.box)
        form = QFormLayout(self)
        form.addRow("s", row)
        form.addRow("grid", self.shape_label)

        self.slider.valueChanged.connect(self._user_slider)
        self.slider.sliderPressed.connect(lambda: setattr(self.state, "dragging", True))
        self.slider.sliderReleased.connect(lambda: setattr(self.state, "dragging", False))
        self.box.valueChanged.connect(self._user_box)
        self.bind("cell_size_range", self._redraw_range)
        self.bind("cell_size_floor", lambda _: self._redraw_range(self.state.cell_size_range), now=False)
        self.bind("cell_size", self._redraw_value)
        self.bind("grid_shape", self._redraw_shape)
        self.bind("mesh", lambda m: self.setEnabled(m is not None))

    # -- user -> state -------------------------------------------------------------------
    def _user_slider(self, pos: int) -> None:
        self.state.cell_size = self.slider.to_value(pos)

    def _user_box(self, value: float) -> None:
        if value > 0:
            self.state.cell_size = float(value)

    # -- state -> widgets ----------------------------------------------------------------
    def _redraw_range(self, rng) -> None:
        lo, hi = float(rng[0]), float(rng[1])
        self.slider.lo, self.slider.hi = lo, hi
        with signals_blocked(self.box):  # typing may go beyond the slider's range, not below a fit
            decimals = max(3, 3 - int(math.floor(math.log10(lo))))
            self.box.setDecimals(decimals)
            floor = math.ceil(float(self.state.cell_size_floor) * 10**decimals) / 10**decimals  # as shown
            self.box.setRange(max(lo / 10.0, floor), hi * 6.0)
            self.box.setSingleStep(lo)
        self._redraw_value(self.state.cell_size)

    def _redraw_value(self, value) -> None:
        with signals_blocked(self.slider), signals_blocked(self.box):
            self.slider.setValue(self.slider.to_pos(float(value)))
            self.box.setValue(float(value))

    def _redraw_shape(self, shape) -> None:
        if not shape:
            self.shape_label.setText("–")
            return
        n = math.prod(shape)
        self.shape_label.setText(" × ".join(map(str, shape)) + f" cubes ({n:,})")

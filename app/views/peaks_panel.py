"""The candidates: a kind selector, a spinner for the current row, the list, Accept and Reject.

The kind selector assigns ``state.kind`` ("sphere", "cylinder", "plane"). The rows are the
engine's ranking for that kind (best first): kind, faces, own error (% of the diagonal),
exact bytes saved, for spheres the votes and cube size of the peak, and the parameters.
Choosing a row or a spinner value assigns ``state.peak_index``. Accept and Reject are
requests (Qt signals) the main window routes to the controller's undoable edit commands.
"""

from __future__ import annotations

from qtpy.QtCore import Signal
from qtpy.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QSpinBox,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)
from superqt.utils import signals_blocked

from app.model.primitives import from_peaks
from app.model.state import ALL, KIND_CHOICES
from app.views.viewbase import StateView

COLUMNS = ("rank", "kind", "faces", "error %", "bytes saved", "votes / cube", "parameters")
#: The widest text each of the first columns usually holds; the docks are made wide enough
#: for the columns up to "bytes saved" (:meth:`PeaksPanel.columns_width`).
TYPICAL = ("999", "cylinder", "99,999", "0.499", "999,999")


def _cells(row) -> list[str]:
    err = "–" if row.error is None else f"{100 * row.error:.3g}"
    saved = "–" if row.bytes_saved is None else f"{row.bytes_saved:,}"
    faces = "–" if row.faces is None else f"{row.faces:,}"
    votes = (
        (f"{row.votes:,.0f}" + (f" / s={row.cell_size:.4g}" if row.cell_size else "")) if from_peaks(row.kind) else "–"
    )
    return [str(row.rank), row.kind, faces, err, saved, votes, row.summary]


class PeaksPanel(QWidget, StateView):
    acceptRequested = Signal()
    rejectRequested = Signal()

    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.kind = QComboBox(self)
        self.kind.setObjectName("kind")
        self.kind.addItems(KIND_CHOICES)
        self.kind.setToolTip('primitive kind of the candidates ("all": one ranking of every kind)')
        self.spin = QSpinBox(self)
        self.spin.setObjectName("peak_spin")
        self.spin.setPrefix("peak ")
        self.count = QLabel("of 0", self)
        self.table = QTableWidget(0, len(COLUMNS), self)
        self.table.setObjectName("peak_table")
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.verticalHeader().setVisible(False)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.table.horizontalHeader().setStretchLastSection(True)
        self.accept_button = QPushButton("Accept (A)", self)
        self.accept_button.setObjectName("accept")
        self.accept_button.setToolTip("Replace the candidate's faces by its primitive")
        self.reject_button = QPushButton("Reject (R)", self)
        self.reject_button.setObjectName("reject")
        self.reject_button.setToolTip("Hide this candidate from the list")
        top = QHBoxLayout()
        top.addWidget(self.kind)
        top.addWidget(self.spin)
        top.addWidget(self.count, 1)
        buttons = QHBoxLayout()
        buttons.addWidget(self.accept_button)
        buttons.addWidget(self.reject_button)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addLayout(top)
        lay.addWidget(self.table, 1)
        lay.addLayout(buttons)

        self.kind.currentTextChanged.connect(self._user_kind)
        self.spin.valueChanged.connect(self._user_spin)
        self.table.itemSelectionChanged.connect(self._user_row)
        self.accept_button.clicked.connect(self.acceptRequested)
        self.reject_button.clicked.connect(self.rejectRequested)
        self.bind("kind", self._redraw_kind)
        self.bind("peaks", self._redraw_peaks)
        self.bind("peak_index", self._redraw_index)
        self.bind("candidate", self._redraw_buttons)

    def columns_width(self) -> int:
        """The panel's width for the table's columns up to "bytes saved" with their usual
        text, the table's frame, its vertical scroll bar and the margins."""
        from qtpy.QtWidgets import QStyle

        header = self.table.horizontalHeader()
        fm = header.fontMetrics()
        pad = 2 * self.style().pixelMetric(QStyle.PixelMetric.PM_HeaderMargin) + 12
        cols = sum(max(fm.horizontalAdvance(h), fm.horizontalAdvance(t)) + pad for h, t in zip(COLUMNS, TYPICAL))
        bar = self.style().pixelMetric(QStyle.PixelMetric.PM_ScrollBarExtent)
        return int(cols + bar + 2 * self.table.frameWidth() + 24)

    # -- user -> state -------------------------------------------------------------------
    def _user_kind(self, kind: str) -> None:
        self.state.kind = kind

    def _user_spin(self, rank: int) -> None:
        if rank >= 1:
            self.state.peak_index = rank - 1

    def _user_row(self) -> None:
        rows = self.table.selectionModel().selectedRows()
        if rows:
            self.state.peak_index = rows[0].row()

    # -- state -> widgets ----------------------------------------------------------------
    def _redraw_kind(self, kind: str) -> None:
        with signals_blocked(self.kind):
            self.kind.setCurrentText(kind)
        self.spin.setPrefix("peak " if from_peaks(kind) else "candidate " if kind == ALL else f"{kind} ")

    def _redraw_peaks(self, peaks) -> None:
        with signals_blocked(self.table), signals_blocked(self.spin):
            if self.table.rowCount() != len(peaks):
                self.table.setRowCount(len(peaks))
            for r, row in enumerate(peaks):
                for c, text in enumerate(_cells(row)):
                    item = self.table.item(r, c)
                    if item is None:
                        self.table.setItem(r, c, QTableWidgetItem(text))
                    elif item.text() != text:
                        item.setText(text)
            self.spin.setRange(1 if peaks else 0, max(len(peaks), 0))
            self.count.setText(f"of {len(peaks)}")
        self._redraw_index(self.state.peak_index)
        self._redraw_buttons(self.state.candidate)

    def _redraw_index(self, index: int) -> None:
        with signals_blocked(self.table), signals_blocked(self.spin):
            if 0 <= index < self.table.rowCount():
                self.table.selectRow(index)
                item = self.table.item(index, 0)
                if item is not None:  # every row has its items (_redraw_peaks)
                    self.table.scrollToItem(item)
                self.spin.setValue(index + 1)
            else:
                self.table.clearSelection()
        self._redraw_buttons(self.state.candidate)

    def _redraw_buttons(self, candidate) -> None:
        self.accept_button.setEnabled(candidate is not None)
        self.reject_button.setEnabled(self.state.current_peak is not None)

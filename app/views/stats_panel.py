"""Table I live: V, E, F and OBJ bytes before and after the substitutions, and % decrease.

Shows ``state.table`` (a ``houghcore.assess.metrics.TableRow`` the controller computes with
``houghcore.pipeline.table_row`` on ``houghcore.pipeline.simplify``), and can copy it as
the same Markdown the CLI's ``table`` command prints. Below it, two different errors, each
labelled with what it measures, in % of the bounding-box diagonal:

* the model's: the simplified file as a reader decodes it (its primitives tessellated
  inside their loops) against the input mesh, two-sided, on sampled points
  (``state.error_report``, ``houghcore.assess.error.compare_meshes``, as ``table --error``);
* each primitive's own: its exact surface against the faces it replaces, which the engine
  keeps within the budget E (``state.own_errors``, ``state.budget``).

The model's can exceed E a little: the tessellation's chords and the seams between a
primitive's loops and the faces kept are in it, and neither is in a primitive's own error.
"""

from __future__ import annotations

from qtpy.QtCore import Qt
from qtpy.QtWidgets import (
    QApplication,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from app.views.viewbase import StateView

ROWS = (("V", "vertices"), ("E", "edges"), ("F", "faces"), ("bytes (OBJ)", "bytes"))
HEADER = ("before", "after", "% decrease")


class StatsPanel(QWidget, StateView):
    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.table = QTableWidget(len(ROWS), len(HEADER), self)
        self.table.setObjectName("stats_table")
        self.table.setHorizontalHeaderLabels(HEADER)
        self.table.setVerticalHeaderLabels([r[0] for r in ROWS])
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.table.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.table.setFixedHeight(
            self.table.horizontalHeader().sizeHint().height()
            + self.table.verticalHeader().length()
            + 2 * self.table.frameWidth()
        )
        self.primitives = QLabel(self)
        self.error = QLabel(self)
        self.error.setObjectName("geometric_error")
        self.error.setWordWrap(True)
        self.error.setToolTip(
            "Model: the simplified file as decoded (primitives tessellated inside their loops) against "
            "the input mesh, two-sided, on sampled points; it includes the tessellation's chords and "
            "the seams, so it can exceed the budget a little.\n"
            "Own: each primitive's exact surface against the faces it replaces; the engine keeps it "
            "within the budget E. All in % of the bounding-box diagonal."
        )
        self.copy_button = QPushButton("Copy as Markdown", self)
        self.copy_button.clicked.connect(self._copy)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.table)
        lay.addWidget(self.primitives)
        lay.addWidget(self.error)
        lay.addWidget(self.copy_button)
        self.bind("table", self._redraw)
        self.bind("error_report", self._redraw_error)
        self.bind("own_errors", lambda _: self._redraw_error(self.state.error_report), now=False)

    def value(self, column: str, which: str) -> str:
        """Displayed text of ``column`` ("faces", ...) in ``which`` ("before", "after", "% decrease")."""
        r = [c for _, c in ROWS].index(column)
        item = self.table.item(r, HEADER.index(which))
        return item.text() if item else ""

    def _redraw(self, row) -> None:
        for r, (_, col) in enumerate(ROWS):
            if row is None:
                texts = ("–", "–", "–")
            else:
                texts = (f"{getattr(row.before, col):,}", f"{getattr(row.after, col):,}", f"{row.decrease(col):.2f} %")
            for c, text in enumerate(texts):
                item = QTableWidgetItem(text)
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(r, c, item)
        self.primitives.setText("" if row is None else f"{row.model}: {self._kinds(row)}")
        self.copy_button.setEnabled(row is not None)

    def _kinds(self, row) -> str:
        """ "2 spheres, 1 cylinder" from the accepted substitutions (the table's count if none)."""
        from app.views.scene.colors import count_kinds

        kinds = [s.kind for s in self.state.accepted]
        if len(kinds) != row.primitives:  # the table is of another result: its count only
            return f"{row.primitives} primitive" + ("" if row.primitives == 1 else "s")
        return count_kinds(kinds)

    def _redraw_error(self, report) -> None:
        self.error.setText(error_text(report, self.state.own_errors, self.state.budget))

    def _copy(self) -> None:
        from houghcore.assess.metrics import format_table

        if self.state.table is not None:
            QApplication.clipboard().setText(format_table([self.state.table], "md"))


def error_text(report, own_errors=(), budget: float = 0.0) -> str:
    """The two lines of the error label: the decoded model's sampled error, then the largest
    of the primitives' own errors against the budget."""
    if report is None:
        model = "Model (decoded file) vs input: Hausdorff –   RMS –"
    else:
        rel = report.relative
        model = (
            f"Model (decoded file) vs input, {report.n_samples:,} samples: "
            f"Hausdorff {100 * rel['hausdorff']:.3g} %   RMS {100 * rel['rms']:.3g} % of the diagonal"
        )
    e = f", budget {100 * budget:.3g} %" if budget > 0 else ""
    if own_errors:
        own = f"Primitives' own error (exact surface vs its faces): max {100 * max(own_errors):.3g} %{e}"
    else:
        own = f"Primitives' own error: none taken{e}"
    return model + "\n" + own

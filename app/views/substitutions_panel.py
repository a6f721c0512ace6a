"""The substitutions made so far: accepted primitives and rejected candidates, each removable.

Shows ``state.accepted`` and ``state.rejected``. Removing an item is a request (a Qt signal
carrying the list and the index) that the main window routes to the controller's undoable
``remove`` command.
"""

from __future__ import annotations

from qtpy.QtCore import Qt, Signal
from qtpy.QtGui import QColor, QKeySequence, QShortcut
from qtpy.QtWidgets import QLabel, QListWidget, QListWidgetItem, QPushButton, QVBoxLayout, QWidget
from superqt.utils import signals_blocked

from app.model.primitives import center_of, from_peaks, summary
from app.views.scene.colors import KIND_COLORS
from app.views.viewbase import StateView


def describe(sub, *, rejected: bool = False) -> str:
    """A substitution in the list's words: its kind, its parameters in its kind's own words
    (:func:`app.model.primitives.summary`), its centre and faces; a peak's cell and cube size
    too (:func:`app.model.primitives.from_peaks`), and a rejected peak that took no faces is
    its votes."""
    prim = sub.primitive
    center = center_of(prim)
    radius = float(getattr(prim, "radius", 0.0))  # a sphere's or a cylinder's
    tiny = 1e-9 * max(1.0, abs(radius), *(abs(float(v)) for v in center))
    c = ", ".join(f"{(0.0 if abs(v) < tiny else float(v)):.4g}" for v in center)
    words = f"{sub.kind} {summary(prim)} at ({c}), {len(sub.faces):,} faces"
    if not from_peaks(sub.kind):
        return words
    where = f"peak {tuple(sub.cell)} at s={sub.cell_size:.3g}"
    if rejected and not sub.faces:
        return f"peak at ({c}), {sub.votes:,.0f} votes — {where}"
    return f"{words} — {where}"


def tooltip(sub) -> str:
    """The list item's tooltip: kind, faces and (peaks) votes."""
    votes = f"; votes {sub.votes:,.0f}" if from_peaks(sub.kind) else ""
    return f"{sub.kind}: {len(sub.faces):,} faces{votes}"


class SubstitutionsPanel(QWidget, StateView):
    removeRequested = Signal(str, int)  # "accepted" | "rejected", index

    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.lists = {"accepted": QListWidget(self), "rejected": QListWidget(self)}
        self.titles = {k: QLabel(self) for k in self.lists}
        self.remove_button = QPushButton("Remove selected", self)
        self.remove_button.setObjectName("remove_substitution")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        for kind, lst in self.lists.items():
            lst.setObjectName(f"{kind}_list")
            lst.setWordWrap(True)  # a long line wraps in the dock, never cut
            lst.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
            lst.setResizeMode(QListWidget.ResizeMode.Adjust)
            lst.itemSelectionChanged.connect(lambda k=kind: self._user_selected(k))
            lay.addWidget(self.titles[kind])
            lay.addWidget(lst, 2 if kind == "accepted" else 1)
        lay.addWidget(self.remove_button)
        self.remove_button.clicked.connect(self._user_remove)
        short = QShortcut(QKeySequence(Qt.Key.Key_Backspace), self)
        short.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        short.activated.connect(self._user_remove)
        self.bind("accepted", lambda subs: self._redraw("accepted", subs))
        self.bind("rejected", lambda subs: self._redraw("rejected", subs))

    # -- user -> request -----------------------------------------------------------------
    def _user_selected(self, kind: str) -> None:
        other = self.lists["rejected" if kind == "accepted" else "accepted"]
        if self.lists[kind].selectedItems():
            with signals_blocked(other):
                other.clearSelection()
        self._redraw_button()

    def selected(self) -> tuple[str, int] | None:
        for kind, lst in self.lists.items():
            rows = [lst.row(i) for i in lst.selectedItems()]
            if rows:
                return kind, rows[0]
        return None

    def _user_remove(self) -> None:
        sel = self.selected()
        if sel is not None:
            self.removeRequested.emit(*sel)

    # -- state -> widgets ----------------------------------------------------------------
    def _redraw(self, kind: str, subs) -> None:
        lst = self.lists[kind]
        with signals_blocked(lst):
            lst.clear()
            for n, sub in enumerate(subs, 1):
                item = QListWidgetItem(f"{n}. " + describe(sub, rejected=kind == "rejected"))
                item.setToolTip(tooltip(sub))
                item.setForeground(QColor(KIND_COLORS.get(sub.kind, "#000000")))
                lst.addItem(item)
        self.titles[kind].setText(f"{kind.capitalize()} ({len(subs)})")
        self._redraw_button()

    def _redraw_button(self) -> None:
        self.remove_button.setEnabled(self.selected() is not None)

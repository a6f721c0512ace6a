"""The main window: the 3-D view in the centre, the panels in docks, a status bar.

It composes; it does not compute. Panels talk only to the state; their requests (accept,
reject, remove) and the menu commands go to the controller. The status bar shows the
state's status or error line and, when work has run for more than ``BUSY_DELAY_MS``, a busy
indicator with a Cancel button.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from qtpy.QtCore import QEvent, QObject, QSettings, Qt, QTimer
from qtpy.QtGui import QKeySequence
from qtpy.QtWidgets import (
    QAbstractSpinBox,
    QComboBox,
    QDockWidget,
    QFrame,
    QLabel,
    QMainWindow,
    QMessageBox,
    QProgressBar,
    QScrollArea,
    QToolButton,
    QWidget,
)

from app.views.criterion_plot import CriterionPlot  # light: matplotlib comes with the first candidates
from app.views.layers_panel import LayersPanel
from app.views.params_panel import ParamsPanel
from app.views.peaks_panel import PeaksPanel
from app.views.stats_panel import StatsPanel
from app.views.substitutions_panel import SubstitutionsPanel
from app.views.viewbase import StateView

if TYPE_CHECKING:
    from app.model.autosave import Autosaver

BUSY_DELAY_MS = 300
# Work without counts moves the bar one of PULSE_STEPS steps every PULSE_MS, not Qt's own
# indeterminate bar: that animates at the display's rate, and with the 3-D view (a
# QOpenGLWidget) in the window each of its frames composites the whole window through OpenGL;
# on software Mesa that took a second of CPU from the first analysis (the cow's, two cores).
PULSE_MS = 250
PULSE_STEPS = 8
WORKSPACE_SUFFIX = ".json"


class LetterShortcuts(QObject):
    """Event filter that lets the window's one-letter shortcuts (A, R, N, P) and its undo and
    redo (Ctrl+Z, Ctrl+Shift+Z, Ctrl+Y) through while a spin box or a list-only combo box has
    the focus.

    Such a widget claims every printable key, and its line edit claims undo and redo, for
    itself (``ShortcutOverride`` accepted), so the shortcut never fires; letters are no input
    there anyway, and undoing the typing of a number is no loss. Digits, the decimal point,
    arrows and the other keys with a modifier still reach the widget.
    """

    def __init__(self, keys, parent=None, *, combos=()) -> None:
        super().__init__(parent)
        self.keys = frozenset(int(k) for k in keys)
        self.combos = frozenset(QKeySequence(c).toString() for c in combos)

    def eventFilter(self, obj, event) -> bool:
        if event.type() != QEvent.Type.ShortcutOverride:
            return False
        letter = event.key() in self.keys and not (event.modifiers() & ~Qt.KeyboardModifier.KeypadModifier)
        if letter or (self.combos and QKeySequence(event.keyCombination()).toString() in self.combos):
            event.ignore()  # not overridden: the shortcut map takes it
            return True
        return False

    def install(self, widget) -> None:
        widget.installEventFilter(self)
        edit = widget.lineEdit() if hasattr(widget, "lineEdit") else None
        if edit is not None:
            edit.installEventFilter(self)


DEFAULT_SIZE = (1400, 900)  # the window's first size, where the screen has room for it


def fitting_size(widget, want=DEFAULT_SIZE) -> tuple:
    """``want``, shrunk to the available area of ``widget``'s screen (a 1366 x 768 laptop
    keeps its taskbar and the window's frame)."""
    screen = widget.screen() if hasattr(widget, "screen") else None
    if screen is None:
        return want
    room = screen.availableGeometry()
    frame = 40  # title bar and borders the window manager adds
    return (min(want[0], room.width()), min(want[1], room.height() - frame))


def _scrolled(panel) -> QScrollArea:
    """``panel`` in a frameless scroll area: a dock's minimum size no longer grows with its
    contents (the window fits a 1366 x 768 screen; a long label or a filled table scrolls
    instead of widening the dock and moving the model after the first frame)."""
    area = QScrollArea()
    area.setObjectName(f"scroll_{panel.objectName() or type(panel).__name__}")
    area.setWidget(panel)
    area.setWidgetResizable(True)
    area.setFrameShape(QFrame.Shape.NoFrame)
    area.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
    area.setMinimumSize(120, 60)
    return area


class MainWindow(QMainWindow, StateView):
    def __init__(self, state, controller, scene, *, settings: QSettings | None = None, parent=None) -> None:
        super().__init__(parent)
        self.state, self.controller, self.scene = state, controller, scene
        self.autosaver: Autosaver | None = None  # set by create_window
        self.confirm_unsaved = False  # ask before Open / Quit drop unsaved edits
        self.settings = settings if settings is not None else QSettings("hough-simplify", "viewer")
        self.setObjectName("main_window")
        self.setAcceptDrops(True)
        widget = getattr(scene, "widget", None)
        self.setCentralWidget(widget if isinstance(widget, QWidget) else QLabel("3-D view unavailable"))
        self.params = ParamsPanel(state, self)
        self.peaks = PeaksPanel(state, self)
        self.substitutions = SubstitutionsPanel(state, self)
        self.stats = StatsPanel(state, self)
        self.plot = CriterionPlot(state, self)
        self.layers = LayersPanel(state, self)
        self.docks = {}
        left = Qt.DockWidgetArea.LeftDockWidgetArea
        right = Qt.DockWidgetArea.RightDockWidgetArea
        for name, title, panel, area in (
            ("params", "Cube size", self.params, left),
            ("peaks", "Peaks", self.peaks, left),
            ("substitutions", "Substitutions", self.substitutions, left),
            ("plot", "Radius criterion", self.plot, right),
            ("stats", "Table I", self.stats, right),
            ("layers", "Layers", self.layers, right),
        ):
            dock = QDockWidget(title, self)
            dock.setObjectName(f"dock_{name}")
            dock.setWidget(_scrolled(panel))
            self.addDockWidget(area, dock)
            self.docks[name] = dock
        lefts = [self.docks[n] for n in ("params", "peaks", "substitutions")]
        self.resizeDocks(lefts, [self.peaks.columns_width()] * 3, Qt.Orientation.Horizontal)
        self.params.clamped.connect(controller.analysis.note_clamped)
        self.peaks.acceptRequested.connect(controller.edits.accept)
        self.peaks.rejectRequested.connect(controller.edits.reject)
        self.substitutions.removeRequested.connect(controller.edits.remove)
        self._build_status_bar()
        from app.views.actions import install_actions

        self.actions_ = install_actions(self)
        self._install_letter_shortcuts()
        self.bind("mesh", self._redraw_title)
        self.bind("mesh", self._remember)
        self.bind("status", lambda _: self._redraw_message())
        self.bind("error", lambda _: self._redraw_message())
        self.bind("busy", self._redraw_busy)
        self.bind("busy_counts", lambda _: self._redraw_busy(self.state.busy))
        self.resize(*fitting_size(self))

    def _install_letter_shortcuts(self) -> None:
        keys = set()
        for action in self.actions_.values():
            for seq in action.shortcuts():
                if (
                    seq.count() == 1
                    and not (seq[0].keyboardModifiers() & ~Qt.KeyboardModifier.KeypadModifier)
                    and Qt.Key.Key_A <= seq[0].key() <= Qt.Key.Key_Z
                ):
                    keys.add(seq[0].key())
        combos = [seq for name in ("undo", "redo") for seq in self.actions_[name].shortcuts()]
        self._letters = LetterShortcuts(keys, self, combos=combos)
        for w in self.findChildren(QAbstractSpinBox) + self.findChildren(QComboBox):
            if not (isinstance(w, QComboBox) and w.isEditable()):
                self._letters.install(w)

    # -- status bar ----------------------------------------------------------------------
    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self.message = QLabel(self)
        self.message.setObjectName("status_message")
        self.busy_label = QLabel(self)
        self.progress = QProgressBar(self)
        self.progress.setRange(0, PULSE_STEPS)
        self.progress.setTextVisible(False)
        self.progress.setMaximumWidth(120)
        self.cancel_button = QToolButton(self)
        self.cancel_button.setText("Cancel")
        self.cancel_button.setObjectName("cancel")
        self.cancel_button.clicked.connect(self.controller.cancel)
        bar.addWidget(self.message, 1)
        for w in (self.busy_label, self.progress, self.cancel_button):
            bar.addPermanentWidget(w)
            w.hide()
        self._busy_timer = QTimer(self)
        self._busy_timer.setSingleShot(True)
        self._busy_timer.setInterval(BUSY_DELAY_MS)
        self._busy_timer.timeout.connect(self._show_busy)
        self._clock = QTimer(self)  # the seconds of long work, while the indicator shows
        self._clock.setInterval(1000)
        self._clock.timeout.connect(lambda: self._redraw_busy(self.state.busy))
        self._pulse = QTimer(self)  # the bar of work without counts (see PULSE_MS)
        self._pulse.setInterval(PULSE_MS)
        self._pulse.timeout.connect(lambda: self.progress.setValue((self.progress.value() + 1) % (PULSE_STEPS + 1)))

    def _redraw_message(self) -> None:
        err = self.state.error
        self.message.setText(err or self.state.status)
        self.message.setStyleSheet("color: #c62828;" if err else "")
        self.message.setToolTip(err or self.state.status)

    def _redraw_busy(self, text: str) -> None:
        """What is being done, its step's counts on the bar (indeterminate without counts)
        and, after a few seconds, how long it has run."""
        if text:
            runner = getattr(self.controller, "runner", None)
            secs = int(runner.elapsed()) if runner is not None else 0
            self.busy_label.setText(text + "…" + (f" {secs} s" if secs >= 3 else ""))
            self.busy_label.setToolTip(text)
            counts = self.state.busy_counts
            if counts:
                self.progress.setRange(0, counts[1])
                self.progress.setValue(counts[0])
                self.progress.setFormat(f"{counts[0]} of {counts[1]}")
                self.progress.setTextVisible(True)
                self._pulse.stop()
            elif self.progress.isTextVisible():  # counts before, none now: the pulse again
                self.progress.setRange(0, PULSE_STEPS)
                self.progress.setTextVisible(False)
                if self.progress.isVisible():
                    self._pulse.start()
            if not self.progress.isVisible() and not self._busy_timer.isActive():
                self._busy_timer.start()
        else:
            self._busy_timer.stop()
            self._clock.stop()
            self._pulse.stop()
            for w in (self.busy_label, self.progress, self.cancel_button):
                w.hide()

    def _show_busy(self) -> None:
        if self.state.busy:
            for w in (self.busy_label, self.progress, self.cancel_button):
                w.show()
            self._clock.start()
            if not self.state.busy_counts:
                self._pulse.start()

    def _redraw_title(self, mesh) -> None:
        self.setWindowTitle("hough-simplify" + (f" — {mesh.name}" if mesh is not None else ""))

    # -- opening -------------------------------------------------------------------------
    def open_path(self, path) -> None:
        """Open a mesh or a workspace (``.json``); errors go to the status bar."""
        from app.model.workspace import WorkspaceError

        path = os.fspath(path)
        if not self.may_discard(f"opening {os.path.basename(path)}"):
            return
        workspace = Path(path).suffix.lower() == WORKSPACE_SUFFIX
        try:
            if workspace:
                self.controller.files.load_workspace(path)
            else:
                self.controller.open(path)  # a recent file once it has loaded (_remember)
        except (WorkspaceError, OSError, ValueError) as exc:
            self.state.error = str(exc)
            return
        if workspace:
            self.add_recent(path)

    # -- unsaved edits -------------------------------------------------------------------
    def may_discard(self, doing: str) -> bool:
        """True when the session may be replaced: nothing unsaved, prompts off
        (``confirm_unsaved``: tests, figure mode), or the user chose Discard, or Save and saved."""
        if not self.confirm_unsaved or not self.controller.files.unsaved_edits():
            return True
        answer = self.ask_unsaved(doing)
        if answer == "save":
            from app.views.actions import save_before_discarding

            return save_before_discarding(self)
        return answer == "discard"

    def ask_unsaved(self, doing: str) -> str:
        """The Save / Discard / Cancel question; "save", "discard" or "cancel"."""
        B = QMessageBox.StandardButton
        n = len(self.state.accepted)
        box = QMessageBox(
            QMessageBox.Icon.Warning,
            "Unsaved substitutions",
            f"{n} accepted substitution{'s' if n != 1 else ''} not exported or saved in a workspace.",
            B.Save | B.Discard | B.Cancel,
            self,
        )
        box.setObjectName("unsaved_dialog")
        box.setInformativeText(f"Save a workspace before {doing}?")
        box.setDefaultButton(B.Save)
        box.setEscapeButton(B.Cancel)
        answer = box.exec()
        return {B.Save: "save", B.Discard: "discard"}.get(B(answer), "cancel")

    def _remember(self, mesh) -> None:
        """A mesh file that loaded becomes a recent file (one that failed never does)."""
        if mesh is not None and self.state.mesh_path:
            self.add_recent(self.state.mesh_path)

    def recent_files(self) -> list[str]:
        value = self.settings.value("recent", [])
        if isinstance(value, str):  # one file: some settings backends store no list of one
            value = [value]
        if not isinstance(value, (list, tuple)):  # none stored (None), or not a list
            return []
        return [str(v) for v in value]

    def add_recent(self, path: str, *, limit: int = 10) -> None:
        path = os.path.abspath(path)
        items = [path] + [p for p in self.recent_files() if p != path]
        self.settings.setValue("recent", items[:limit])

    # -- drag and drop -------------------------------------------------------------------
    def dragEnterEvent(self, event) -> None:
        if any(u.isLocalFile() for u in event.mimeData().urls()):
            event.acceptProposedAction()

    def dropEvent(self, event) -> None:
        files = [u.toLocalFile() for u in event.mimeData().urls() if u.isLocalFile()]
        if files:
            self.open_path(files[0])
            event.acceptProposedAction()

    def closeEvent(self, event) -> None:
        """A clean exit: cancel the work (a running vote is abandoned, not waited for),
        remove this session's autosave, release the view. Unsaved edits: asked first."""
        if not self.may_discard("quitting"):
            event.ignore()
            return
        self.controller.shutdown(wait=False)
        try:
            if self.autosaver is not None:
                self.autosaver.close()
            self.scene.close()
        finally:
            super().closeEvent(event)


def create_window(
    *,
    synchronous: bool = False,
    settings: QSettings | None = None,
    scene=None,
    debounce_ms: int | None = None,
    autosave=False,
    autosave_ms: int | None = None,
    confirm_unsaved: bool = False,
):
    """Build state, 3-D view, controller and window; returns the window.

    ``scene`` replaces the real :class:`app.views.scene.view.SceneView` (e.g. a mock in tests).
    ``autosave``: False (none), True (into :func:`app.model.autosave.autosave_dir`) or a folder;
    the session is then autosaved ``autosave_ms`` after a change (see :mod:`app.model.autosave`).
    ``confirm_unsaved``: Open and Quit ask before dropping unsaved edits (the interactive
    viewer; off for tests and figure mode).
    """
    from app.controllers.controller import Controller
    from app.model.state import AppState

    state = AppState()
    if scene is None:
        from app.views.scene.view import SceneView

        scene = SceneView()
    controller = Controller(
        state, scene, synchronous=synchronous, **({} if debounce_ms is None else {"debounce_ms": debounce_ms})
    )
    window = MainWindow(state, controller, scene, settings=settings)
    controller.setParent(window)
    window.confirm_unsaved = bool(confirm_unsaved)
    if autosave is not False and autosave is not None:
        from app.model.autosave import DELAY_MS, Autosaver

        window.autosaver = Autosaver(
            controller,
            None if autosave is True else autosave,
            parent=window,
            delay_ms=DELAY_MS if autosave_ms is None else autosave_ms,
        )
    return window

"""Menus, shortcuts and the file dialogs of the main window.

Every action either assigns the state (next/previous peak, colour bar) or calls one
controller command (open, accept, reject, undo, export, ...). File errors are shown in the
status bar, never raised into Qt.
"""

from __future__ import annotations

import os
from pathlib import Path

from qtpy.QtGui import QAction, QKeySequence
from qtpy.QtWidgets import QFileDialog

from app.model.primitives import from_peaks
from app.model.state import kind_words
from app.views.dialogs import MESH_FILTER, PLOT_FILTER, WORKSPACE_FILTER, ExportDialog, ScreenshotDialog

CAMERA_PRESETS = (
    ("Isometric", "isometric"),
    ("From +X", "+x"),
    ("From −X", "-x"),
    ("From +Y", "+y"),
    ("From −Y", "-y"),
    ("From +Z (top)", "+z"),
    ("From −Z (bottom)", "-z"),
)


def _guard(window, fn):
    """Run a file command; show its error in the status bar (the session stays as it was)."""

    def run(*_):
        try:
            fn()
        except (OSError, ValueError) as exc:
            window.state.error = " ".join(str(exc).split()) or type(exc).__name__
        except Exception as exc:  # noqa: BLE001 - e.g. a VTK or PIL failure while writing
            window.state.error = f"{type(exc).__name__}: {' '.join(str(exc).split())}"

    return run


def out_dir(window) -> str:
    """Where output dialogs start: the last folder written to (QSettings "dirs/export"), else
    the user's documents, else home; never the input mesh's folder by default."""
    last = window.settings.value("dirs/export", "")
    if last and os.path.isdir(str(last)):
        return str(last)
    from qtpy.QtCore import QStandardPaths

    docs = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    return docs if docs and os.path.isdir(docs) else os.path.expanduser("~")


def remember_dir(window, path) -> None:
    if path:
        window.settings.setValue("dirs/export", os.path.dirname(os.path.abspath(os.fspath(path))))


def _stem(window) -> str:
    """The default output path without suffix: the mesh's name in :func:`out_dir`."""
    path = window.state.mesh_path
    return os.path.join(out_dir(window), Path(path).stem if path else "mesh")


def install_actions(window) -> dict[str, QAction]:
    st, ctl = window.state, window.controller
    acts: dict[str, QAction] = {}

    def add(menu, key, text, slot, shortcut=None, *, checkable=False):
        a = QAction(text, window)
        a.setObjectName(f"action_{key}")
        if shortcut:
            keys = shortcut if isinstance(shortcut, (list, tuple)) else [shortcut]
            a.setShortcuts([QKeySequence(k) for k in keys])
        a.setCheckable(checkable)
        (a.toggled if checkable else a.triggered).connect(slot)
        menu.addAction(a)
        acts[key] = a
        return a

    bar = window.menuBar()
    # -- File ------------------------------------------------------------------------------
    m = bar.addMenu("&File")
    add(m, "open", "&Open mesh or workspace…", lambda: _open_dialog(window), QKeySequence.StandardKey.Open)
    add(m, "open_demo", "Open &demo", lambda: window.open_path(_demo()))
    recent = m.addMenu("Open &recent")
    recent.aboutToShow.connect(lambda: _fill_recent(window, recent))
    m.addSeparator()
    add(
        m,
        "save_workspace",
        "&Save workspace…",
        _guard(window, lambda: _save_workspace(window)),
        QKeySequence.StandardKey.Save,
    )
    add(m, "export", "&Export simplified model…", _guard(window, lambda: _export(window)), "Ctrl+E")
    add(m, "screenshot", "Screens&hot of the 3-D view…", _guard(window, lambda: _screenshot(window)), "Ctrl+Shift+S")
    add(m, "save_plot", "Save criterion &plot…", _guard(window, lambda: _save_plot(window)))
    add(m, "save_table", "Save &Table I…", _guard(window, lambda: _save_table(window)))
    add(m, "grab", "Save &window image…", _guard(window, lambda: _grab(window)))
    m.addSeparator()
    add(m, "quit", "&Quit", window.close, QKeySequence.StandardKey.Quit)
    # -- Edit ------------------------------------------------------------------------------
    m = bar.addMenu("&Edit")
    add(m, "undo", "&Undo", ctl.edits.undo, "Ctrl+Z")
    add(m, "redo", "&Redo", ctl.edits.redo, ["Ctrl+Shift+Z", "Ctrl+Y"])
    m.addSeparator()
    add(m, "accept", "&Accept candidate sphere", ctl.edits.accept, "A")  # texts follow state.kind
    add(m, "reject", "Re&ject candidate sphere", ctl.edits.reject, "R")
    add(m, "next_peak", "&Next peak", lambda: _step(window, +1), ["N", "PgDown"])
    add(m, "previous_peak", "&Previous peak", lambda: _step(window, -1), ["P", "PgUp"])
    add(m, "clear", "&Clear substitutions", ctl.edits.clear)
    m.addSeparator()
    add(m, "cancel", "Cancel running work", ctl.cancel, "Esc")
    # -- View ------------------------------------------------------------------------------
    m = bar.addMenu("&View")
    cam = m.addMenu("&Camera")
    for n, (text, name) in enumerate(CAMERA_PRESETS):
        add(cam, f"camera_{name}", text, lambda _=False, p=name: ctl.display.camera_preset(p), f"Ctrl+{n}")
    upm = m.addMenu("&Up axis")

    def set_up(on: bool, axis: str) -> None:
        if on:
            st.up_axis = axis

    for axis in ("z", "y"):
        add(upm, f"up_{axis}", f"{axis.upper()} up", lambda on, a=axis: set_up(on, a), checkable=True)

    def redraw_up(axis):
        for a in ("z", "y"):
            acts[f"up_{a}"].blockSignals(True)
            acts[f"up_{a}"].setChecked(a == axis)
            acts[f"up_{a}"].blockSignals(False)

    window.bind("up_axis", redraw_up)
    bar_action = add(
        m, "scalar_bar", "Vote colour &bar", lambda on: setattr(st, "show_scalar_bar", bool(on)), checkable=True
    )
    m.addSeparator()
    for dock in window.docks.values():
        m.addAction(dock.toggleViewAction())

    def redraw_edit(*_):
        acts["undo"].setEnabled(st.can_undo)
        acts["redo"].setEnabled(st.can_redo)
        loaded = st.mesh is not None
        # with a mesh, always: while the candidates are recomputed A and R are queued, and
        # without a candidate the status says so (a disabled action ignored the key silently)
        acts["accept"].setEnabled(loaded)
        acts["reject"].setEnabled(loaded)
        for key in ("save_workspace", "export", "screenshot", "clear", "save_table"):
            acts[key].setEnabled(loaded)

    def redraw_bar(on):
        bar_action.blockSignals(True)
        bar_action.setChecked(bool(on))
        bar_action.blockSignals(False)

    def redraw_kind(kind):
        word = kind_words(kind)
        acts["accept"].setText(f"&Accept candidate {word}")
        acts["reject"].setText(f"Re&ject candidate {word}")
        acts["next_peak"].setText(f"&Next {word} candidate")
        acts["previous_peak"].setText(f"&Previous {word} candidate")
        dock = window.docks.get("peaks")
        if dock is not None:  # 'Peaks' is what a sphere's candidates are; the others are not
            dock.setWindowTitle(f"Peaks ({word} candidates)" if from_peaks(kind) else f"{word.capitalize()} candidates")

    window.bind("kind", redraw_kind)
    for field in ("can_undo", "can_redo", "candidate", "peaks", "peak_index", "mesh"):
        window.bind(field, redraw_edit, now=False)
    window.bind("show_scalar_bar", redraw_bar)
    redraw_edit()
    return acts


def _step(window, delta: int) -> None:
    """The next (``delta`` +1) or previous candidate; at either end the status says so."""
    state = window.state
    n = len(state.peaks)
    if not n:
        return window.controller.ctx.report(f"no {kind_words(state.kind)} candidate is listed")
    index = state.peak_index + delta
    if not 0 <= index < n:
        end = "last" if delta > 0 else "first"
        return window.controller.ctx.report(
            f"{kind_words(state.kind)} candidate {state.peak_index + 1} of {n} is the {end}"
        )
    state.peak_index = index


def _demo() -> str:
    from app.demo import demo_path

    return str(demo_path())


def open_dir(window) -> str:
    """Where the Open dialog starts: beside the mesh shown (the last one opened, however it
    was: dialog, command line, recent files, drop), else the last folder opened from, else
    the current directory ("")."""
    mesh = window.state.mesh_path
    for start in (os.path.dirname(os.path.abspath(mesh)) if mesh else "", str(window.settings.value("dirs/open", ""))):
        if start and os.path.isdir(start):
            return start
    return ""


def _open_dialog(window) -> None:
    path, _ = QFileDialog.getOpenFileName(window, "Open mesh or workspace", open_dir(window), MESH_FILTER)
    if path:
        window.settings.setValue("dirs/open", os.path.dirname(os.path.abspath(path)))
        window.open_path(path)


def _fill_recent(window, menu) -> None:
    menu.clear()
    files = window.recent_files()
    for path in files:
        a = menu.addAction(path)
        a.triggered.connect(lambda _=False, p=path: window.open_path(p))
    if not files:
        menu.addAction("(none)").setEnabled(False)


def workspace_default(window) -> str:
    """Where Save workspace starts: beside the mesh shown (a workspace names its mesh by a
    path relative to itself, and belongs with it), when that folder can be written; else
    where the other output dialogs start (:func:`out_dir`)."""
    mesh = window.state.mesh_path
    folder = os.path.dirname(os.path.abspath(mesh)) if mesh else ""
    if folder and os.path.isdir(folder) and os.access(folder, os.W_OK):
        return os.path.join(folder, Path(mesh).stem + ".workspace.json")
    return _stem(window) + ".workspace.json"


def _save_workspace(window) -> bool:
    """Ask for a workspace file and save it; False when the user cancelled."""
    path, _ = QFileDialog.getSaveFileName(window, "Save workspace", workspace_default(window), WORKSPACE_FILTER)
    if path:
        window.controller.files.save_workspace(path)
        window.add_recent(path)
        remember_dir(window, path)
    return bool(path)


def save_before_discarding(window) -> bool:
    """The unsaved-edits prompt's Save: a workspace; False when cancelled or failed (shown)."""
    ok = []
    _guard(window, lambda: ok.append(_save_workspace(window)))()
    return bool(ok and ok[0])


def _export(window) -> None:
    opts = ExportDialog.ask(_stem(window) + ".simplified.obj", window, settings=window.settings)
    if opts:
        window.controller.files.export(opts.path, preview=opts.preview)
        remember_dir(window, opts.path)


def _screenshot(window) -> None:
    opts = ScreenshotDialog.ask(_stem(window) + ".png", window, settings=window.settings)
    if opts:
        size = {"width": opts.width, "dpi": 300} if opts.width else {}
        window.controller.files.screenshot(
            opts.path,
            scale=opts.scale,
            transparent=opts.transparent,
            scalar_bar=opts.scalar_bar,
            legend=opts.legend,
            **size,
        )
        remember_dir(window, opts.path)


def _save_plot(window) -> None:
    path, _ = QFileDialog.getSaveFileName(window, "Save criterion plot", _stem(window) + ".criterion.png", PLOT_FILTER)
    if path:
        window.plot.save(path, protect=[window.state.mesh_path] if window.state.mesh_path else ())
        window.controller.ctx.report(f"Wrote {os.path.basename(path)}")
        remember_dir(window, path)


def _save_table(window) -> None:
    path, _ = QFileDialog.getSaveFileName(
        window, "Save Table I", _stem(window) + ".table.md", "Markdown (*.md);;CSV (*.csv);;JSON (*.json)"
    )
    if path:
        window.controller.files.save_table(path)
        remember_dir(window, path)


def _grab(window) -> None:
    path, _ = QFileDialog.getSaveFileName(
        window, "Save window image", _stem(window) + ".window.png", "PNG image (*.png)"
    )
    if path:
        window.controller.files.grab_window(window, path)
        remember_dir(window, path)

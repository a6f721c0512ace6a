"""At start: offer to restore the autosave of a viewer that did not exit cleanly.

:func:`recover` looks at the autosaves whose owner is gone (:func:`app.model.autosave.orphans`;
a viewer still running keeps its own). A corrupt one is set aside (renamed ``*.corrupt``)
and one whose mesh no longer exists is discarded, each reported in the status bar. The
newest usable one is offered with a Restore / Discard question, or, with no dialog,
restored or discarded as the policy says (``--restore`` / ``--no-restore``, or
``$HOUGH_SIMPLIFY_RESTORE=yes|no``). Restoring opens it like a workspace; the file is
deleted once the new session's own autosave has replaced it, so a crash while restoring
loses nothing either. The restored substitutions count as unsaved (Open and Quit ask
before dropping them), so the work stays in an autosave until it is saved, exported or
discarded at that question.
"""

from __future__ import annotations

import os
import time

from app.model import autosave

#: ``yes``/``no`` restore or discard without asking; anything else asks.
ENV_POLICY = "HOUGH_SIMPLIFY_RESTORE"
_WORDS = {
    "1": "yes",
    "yes": "yes",
    "true": "yes",
    "restore": "yes",
    "0": "no",
    "no": "no",
    "false": "no",
    "discard": "no",
}


def policy_from(flag: bool | None = None) -> str:
    """ "yes", "no" or "ask": the command-line flag if given, else the environment."""
    if flag is not None:
        return "yes" if flag else "no"
    return _WORDS.get(os.environ.get(ENV_POLICY, "").strip().lower(), "ask")


def describe(found: autosave.Found) -> str:
    """One sentence about an autosave for the question and the status bar."""
    ws = found.workspace
    assert ws is not None  # a readable autosave (not corrupt)
    when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(found.saved)) if found.saved else "an unknown time"
    return (
        f"{os.path.basename(ws.mesh_path)}, saved {when}: {len(ws.accepted)} accepted and "
        f"{len(ws.rejected)} rejected substitutions"
    )


def restorable(directory=None) -> autosave.Found | None:
    """The newest autosave that could be restored, touching no file (headless figure mode)."""
    return next((f for f in autosave.orphans(directory) if not f.error), None)


def recover(window, *, policy: str = "ask", directory=None, ask=None) -> bool:
    """Deal with the autosaves left by viewers that are gone; True when one is being restored.

    Parameters
    ----------
    window : app.views.main_window.MainWindow
        Its controller opens the restored session; its ``autosaver`` (if any) deletes the
        old file after its own first write.
    policy : {"ask", "yes", "no"}
        "no" discards every usable leftover; "ask" and "yes" handle the newest one only
        (older ones are offered at the next start).
    ask : callable, optional
        ``ask(window, found) -> "yes" | "no" | "keep"`` replaces the question dialog.
    """
    st = window.state
    found = autosave.orphans(directory if directory is not None else _directory(window))
    notes, usable = [], []
    for f in found:
        if f.workspace is None:  # corrupt
            try:
                notes.append(f"a corrupt autosave was set aside as {autosave.set_aside(f.path)} ({f.error})")
            except OSError as exc:
                notes.append(f"a corrupt autosave {f.path} could not be set aside ({exc})")
        elif f.error:
            autosave.discard(f.path)
            notes.append(f"discarded the autosave of {os.path.basename(f.workspace.mesh_path)}: {f.error}")
        else:
            usable.append(f)
    if notes:  # shown now, and again once the start-up mesh is loaded
        text = "Autosave: " + "; ".join(notes)
        st.error = text
        _after_next_load(st, lambda: setattr(st, "error", "; ".join(filter(None, (st.error, text)))))
    if not usable:
        return False
    choice = policy if policy in ("yes", "no") else (ask or _ask)(window, usable[0])
    if choice == "yes":
        return _restore(window, usable[0])
    if choice == "no":
        for f in usable if policy == "no" else usable[:1]:
            autosave.discard(f.path)
        st.status = "Discarded the autosaved session"
    else:  # "keep": later
        st.status = f"Kept the autosaved session of {describe(usable[0])}: offered again at the next start"
    return False


def _directory(window):
    saver = getattr(window, "autosaver", None)
    return saver.directory if saver is not None else autosave.autosave_dir()


def _restore(window, found: autosave.Found) -> bool:
    st, ws = window.state, found.workspace
    assert ws is not None  # a usable autosave (not corrupt)
    saver = getattr(window, "autosaver", None)
    note = f"restored the autosaved session ({describe(found)})"
    if saver is not None:
        saver.supersede(found.path)
    _after_next_load(st, lambda: _loaded(st, found, note, saver is None))
    try:
        window.controller.open(ws.mesh_path, restore=ws, recovered=True)  # unsaved until saved
    except (OSError, ValueError) as exc:
        st.error = f"could not restore the autosave {found.path}: {exc}"
        return False
    return True


def _loaded(state, found, note: str, delete: bool) -> None:
    if os.path.abspath(state.mesh_path) != os.path.abspath(found.workspace.mesh_path):
        return
    state.status = f"{state.status}; {note}" if state.status else note[0].upper() + note[1:]
    if delete:  # no autosaver of our own to replace it
        autosave.discard(found.path)


def _after_next_load(state, fn) -> None:
    """Call ``fn`` once, after the next mesh is shown (the load sets status and error first)."""
    from qtpy.QtCore import QTimer

    def on_mesh(mesh, old=None):
        state.events.mesh.disconnect(on_mesh)
        if mesh is not None:
            QTimer.singleShot(0, fn)

    state.events.mesh.connect(on_mesh)


def _ask(window, found: autosave.Found) -> str:
    from qtpy.QtWidgets import QMessageBox

    box = QMessageBox(
        QMessageBox.Icon.Question,
        "Restore unsaved work?",
        f"hough-simplify did not exit cleanly last time.\n\nRestore the autosaved session of {describe(found)}?",
        parent=window,
    )
    box.setObjectName("restore_dialog")
    box.setInformativeText(f"Discard deletes {found.path}. Later keeps it and asks at the next start.")
    restore = box.addButton("Restore", QMessageBox.ButtonRole.AcceptRole)
    discard = box.addButton("Discard", QMessageBox.ButtonRole.DestructiveRole)
    later = box.addButton("Later", QMessageBox.ButtonRole.RejectRole)
    box.setDefaultButton(restore)
    box.setEscapeButton(later)
    box.exec()
    clicked = box.clickedButton()
    return "yes" if clicked is restore else "no" if clicked is discard else "keep"

"""Crash-recovery files: the running session's workspace, rewritten shortly after every change.

An autosave is a workspace file (:func:`app.model.workspace.to_dict`: mesh path and sha256,
parameters, accepted and rejected substitutions, view, camera) with one more key,
``"autosave"``, holding the owner's lock (:mod:`app.model.session_lock`) and the time it was
written. Each session writes its own ``session-<pid>-<id>.json`` in :func:`autosave_dir`,
atomically (``houghcore.io.atomic.atomic_write_text``: temporary file, fsync, rename), from a
private writer thread, at most once per ``delay_ms`` while changes keep coming. A clean
exit (:meth:`Autosaver.close`) removes it; a killed viewer leaves it for
:mod:`app.model.recovery` to offer at the next start.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from qtpy.QtCore import QObject, QTimer, Signal

from app.model import session_lock
from app.model import workspace as wsio

#: Overrides the autosave folder (tests, portable installs).
ENV_DIR = "HOUGH_SIMPLIFY_AUTOSAVE_DIR"
#: A change is on disk at most this long after it was made.
DELAY_MS = 1000
PATTERN = "session-*.json"
KEY = "autosave"
#: State fields whose change is worth an autosave (everything a workspace holds, but the camera).
WATCHED = (
    "mesh",
    "cell_size",
    "peak_index",
    "accepted",
    "rejected",
    "layers",
    "normals_length",
    "volume_threshold",
    "show_scalar_bar",
    "up_axis",
)


def autosave_dir() -> Path:
    """``$HOUGH_SIMPLIFY_AUTOSAVE_DIR``, else ``QStandardPaths.AppDataLocation/autosave``."""
    env = os.environ.get(ENV_DIR, "").strip()
    if env:
        return Path(env).expanduser()
    from qtpy.QtCore import QStandardPaths

    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".hough-simplify") / "autosave"


def dumps(ws: wsio.Workspace, lock: dict) -> str:
    """The autosave document: the workspace JSON plus the owner's lock and the save time."""
    doc = wsio.to_dict(ws)
    doc[KEY] = {**lock, "saved": time.time()}
    return json.dumps(doc, separators=(",", ":")) + "\n"


@dataclass(frozen=True)
class Found:
    """One autosave file as read at start.

    ``workspace`` is None when the file is unreadable (``error`` says why); ``error`` is
    also set, with a workspace, when its mesh file no longer exists.
    """

    path: Path
    lock: dict = field(default_factory=dict)
    workspace: wsio.Workspace | None = None
    error: str = ""
    saved: float = 0.0

    @property
    def corrupt(self) -> bool:
        return self.workspace is None


def read(path) -> Found:
    """Parse one autosave; never raises for a bad file (the problem is in ``error``)."""
    path = Path(path)
    try:
        saved = path.stat().st_mtime
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return Found(path, error=f"unreadable ({type(exc).__name__}: {exc})")
    lock = doc.get(KEY) if isinstance(doc, dict) else None
    lock = lock if isinstance(lock, dict) else {}
    if isinstance(lock.get("saved"), (int, float)):
        saved = float(lock["saved"])
    try:
        ws = wsio.from_dict(doc)
    except wsio.WorkspaceError as exc:
        return Found(path, lock, error=str(exc), saved=saved)
    if not os.path.isfile(ws.mesh_path):
        return Found(path, lock, ws, f"its mesh {ws.mesh_path} no longer exists", saved)
    return Found(path, lock, ws, saved=saved)


def orphans(directory=None) -> list[Found]:
    """The autosaves whose owner is gone (not a live viewer), newest first."""
    directory = Path(directory) if directory is not None else autosave_dir()
    if not directory.is_dir():
        return []
    found = [read(p) for p in directory.glob(PATTERN) if p.is_file()]
    return sorted((f for f in found if not session_lock.is_live(f.lock)), key=lambda f: -f.saved)


def discard(path) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


def set_aside(path) -> Path:
    """Rename a corrupt autosave to ``*.corrupt`` (kept for inspection, never offered again)."""
    target = Path(path).with_suffix(".corrupt")
    os.replace(path, target)
    return target


class Autosaver(QObject):
    """Keeps the autosave of one controller's session up to date.

    Parameters
    ----------
    controller : app.controllers.controller.Controller
        Its ``state`` is watched and its ``files.workspace()`` (:meth:`app.controllers.files.Files.workspace`) written.
    directory : path-like, optional
        Where to write (default :func:`autosave_dir`); created (mode 0700) on first write.
    delay_ms : int
        Throttle: the first change starts the timer, later changes ride along.
    """

    failed = Signal(str)  # from the writer thread, delivered in the GUI thread

    def __init__(self, controller, directory=None, *, delay_ms: int = DELAY_MS, parent=None) -> None:
        super().__init__(parent)
        self.controller, self.state = controller, controller.state
        self.directory = Path(directory) if directory is not None else autosave_dir()
        self.lock = session_lock.new_session()
        self.path = self.directory / f"session-{self.lock['pid']}-{self.lock['session'][:8]}.json"
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(max(int(delay_ms), 0))
        self._timer.timeout.connect(self.save)
        self._writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="autosave")
        self._future: Future | None = None
        self._supersede: list[Path] = []
        self._closed = False
        self.failed.connect(self._on_failed)
        for name in WATCHED:
            getattr(self.state.events, name).connect(self._changed)

    def _changed(self, *_) -> None:
        if not self._closed and not self._timer.isActive():
            self._timer.start()

    def supersede(self, path) -> None:
        """Delete ``path`` (a restored autosave) once this session's next autosave is written."""
        self._supersede.append(Path(path))
        self._changed()

    def snapshot(self) -> wsio.Workspace | None:
        """The workspace to save now (GUI thread: it reads the camera), or None."""
        ctl = self.controller
        if ctl.ctx.loaded is None or not ctl.ctx.loaded.mesh.path:
            return None
        return ctl.files.workspace()

    def save(self) -> Future | None:
        """Queue a write of the current session (what the timer calls)."""
        self._timer.stop()
        ws = None if self._closed else self.snapshot()
        if ws is None:
            return None
        old, self._supersede = tuple(self._supersede), []
        fut = self._writer.submit(self._write, ws, old)
        fut.add_done_callback(self._done)
        self._future = fut
        return fut

    def flush(self, timeout: float = 30.0) -> Path | None:
        """Write now and wait; the autosave's path, or None when there is nothing to save."""
        fut = self.save()
        if fut is None:
            return self.path if self.path.is_file() else None
        fut.result(timeout)
        return self.path

    def _write(self, ws: wsio.Workspace, old: tuple) -> None:
        from houghcore.io.atomic import atomic_write_text

        self.directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        atomic_write_text(self.path, dumps(ws, self.lock))
        for p in old:
            if p != self.path:
                discard(p)

    def _done(self, fut: Future) -> None:
        exc = None if fut.cancelled() else fut.exception()
        if exc is not None:
            self.failed.emit(" ".join(str(exc).split()) or type(exc).__name__)

    def _on_failed(self, text: str) -> None:
        self.state.error = f"autosave failed: {text}"

    def close(self) -> None:
        """Clean exit: stop, let a running write finish, remove this session's autosave."""
        if self._closed:
            return
        self._closed = True
        self._timer.stop()
        for name in WATCHED:
            with contextlib.suppress(ValueError, RuntimeError):
                getattr(self.state.events, name).disconnect(self._changed)
        self._writer.shutdown(wait=True)
        for p in (self.path, *self._supersede):
            discard(p)
        session_lock.release(self.lock)

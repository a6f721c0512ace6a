"""No lost work: the session is autosaved, a killed viewer's session is offered back at start.

The autosave folder is a ``tmp_path`` (``create_window(autosave=folder)`` or
``$HOUGH_SIMPLIFY_AUTOSAVE_DIR``), never the user's real one.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from qtpy.QtCore import QTimer
from qtpy.QtWidgets import QApplication, QMessageBox

from app.controllers import jobs
from app.model import autosave, recovery, session_lock
from app.model import workspace as wsio
from app.model.state import Substitution
from houghcore.kinds import Sphere

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture
def folder(tmp_path):
    return tmp_path / "autosave"


@pytest.fixture
def window_in(make_window):
    """A window whose autosave goes to ``folder``, every 50 ms."""
    return lambda folder, **kw: make_window(autosave=folder, autosave_ms=50, size=(900, 700), **kw)


def _saved(folder) -> list[dict]:
    out = []
    for p in sorted(Path(folder).glob(autosave.PATTERN)):
        try:
            out.append(json.loads(p.read_text()))
        except (OSError, json.JSONDecodeError):
            pass
    return out


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _orphan(folder, ws: wsio.Workspace, *, pid=None, token=None) -> Path:
    """An autosave as a viewer that is gone (or ``pid``) would have left it."""
    folder.mkdir(parents=True, exist_ok=True)
    pid = _dead_pid() if pid is None else pid
    path = folder / f"session-{pid}-0badc0de.json"
    path.write_text(
        autosave.dumps(ws, {"pid": pid, "host": socket.gethostname(), "token": token, "session": "0badc0de" * 4})
    )
    return path


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_an_edit_is_autosaved_atomically_with_the_accepted_sphere(qtbot, folder, mesh_file, window_in):
    w = window_in(folder)
    w.open_path(mesh_file)
    st = w.state
    assert w.controller.edits.accept()
    qtbot.waitUntil(lambda: any(len(d["accepted"]) == 1 for d in _saved(folder)), timeout=5000)
    [doc] = _saved(folder)
    assert doc["format"] == wsio.FORMAT and doc["mesh"]["sha256"] == jobs.file_sha256(mesh_file)
    assert doc["mesh"]["path"] == str(mesh_file)
    assert Substitution.from_dict(doc["accepted"][0]) == st.accepted[0]
    assert abs(Substitution.from_dict(doc["accepted"][0]).primitive.radius - 1.0) < 0.01
    lock = doc["autosave"]
    assert lock["pid"] == os.getpid() and lock["session"] == w.autosaver.lock["session"]
    assert wsio.from_dict(doc).accepted == st.accepted  # a loadable workspace
    assert set(doc["camera"]) >= {"position", "focal_point", "view_up"}

    st.cell_size = st.cell_size * 0.8  # a parameter change
    qtbot.waitUntil(lambda: _saved(folder)[0]["parameters"]["cell_size"] == st.cell_size, timeout=5000)
    assert [p.name for p in folder.iterdir()] == [w.autosaver.path.name]  # no temporary files
    assert oct(folder.stat().st_mode & 0o777) == "0o700"


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_clean_close_removes_the_autosave(folder, mesh_file, window_in):
    w = window_in(folder)
    w.open_path(mesh_file)
    assert w.controller.edits.accept()
    path = w.autosaver.flush()
    assert path is not None and path.is_file()
    w.close()
    assert not path.exists() and list(folder.iterdir()) == []
    assert not session_lock.is_live(w.autosaver.lock)


_KILLED_VIEWER = """
import sys
from qtpy.QtWidgets import QApplication
from app.views.main_window import create_window

app = QApplication(sys.argv[:1])
w = create_window(synchronous=True, autosave=True, autosave_ms=100)
w.show()
w.open_path(sys.argv[1])
assert w.controller.edits.accept(), w.state.error
print("accepted", flush=True)
app.exec()
"""


@pytest.mark.slow  # the viewer in a subprocess
def test_a_killed_viewer_is_restored_at_the_next_start(qtbot, tmp_path, folder, mesh_file, window_in):
    script = tmp_path / "viewer.py"
    script.write_text(_KILLED_VIEWER)
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb", autosave.ENV_DIR: str(folder), "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, str(script), str(mesh_file)],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not any(len(d["accepted"]) == 1 for d in _saved(folder)):
            assert proc.poll() is None, proc.communicate()[1]
            assert time.monotonic() < deadline, "the viewer wrote no autosave"
            time.sleep(0.1)
        [doc] = _saved(folder)
        assert doc["autosave"]["pid"] == proc.pid
    finally:
        proc.send_signal(signal.SIGKILL)  # no clean exit
        proc.communicate(timeout=30)
    [left] = folder.glob(autosave.PATTERN)
    accepted = tuple(Substitution.from_dict(d) for d in doc["accepted"])

    w = window_in(folder)
    assert recovery.recover(w, policy="yes")
    st = w.state
    assert st.mesh_path == str(mesh_file) and st.error == ""
    fixed = w.controller.analysis.fixed_cell
    assert st.accepted == accepted and fixed == doc["parameters"]["cell_size"]  # None: scales
    n_faces = st.mesh.n_faces - len(accepted[0].faces)
    assert len(w.scene.shown_faces()) == n_faces
    assert st.table == jobs.table(
        w.controller.ctx.loaded.mesh, [s.primitive for s in accepted], doc["parameters"]["budget"]
    )
    assert st.table.primitives == 1 and st.table.after.faces < st.table.before.faces
    qtbot.waitUntil(lambda: "restored the autosaved session" in st.status, timeout=5000)
    assert "restored the autosaved session (two_spheres.obj" in w.message.text()
    # the new session's own autosave replaces the old one, which is then deleted
    qtbot.waitUntil(lambda: not left.exists(), timeout=5000)
    [mine] = _saved(folder)
    assert mine["autosave"]["pid"] == os.getpid() and len(mine["accepted"]) == 1
    assert autosave.orphans(folder) == []
    w.close()
    assert list(folder.glob(autosave.PATTERN)) == []


def test_a_corrupt_autosave_is_reported_and_set_aside(qtbot, folder, mesh_file, window_in):
    folder.mkdir()
    broken = folder / "session-1-00000000.json"
    broken.write_text("{ not json")
    wrong = folder / "session-2-00000000.json"
    wrong.write_text(json.dumps({"format": "something else"}))
    w = window_in(folder)
    assert not recovery.recover(w, policy="yes")
    st = w.state
    assert st.error.count("corrupt autosave") == 2
    assert "unreadable" in st.error and "not a hough-simplify-workspace" in st.error
    assert "corrupt autosave" in w.message.text()
    assert not broken.exists() and broken.with_suffix(".corrupt").read_text() == "{ not json"
    assert wrong.with_suffix(".corrupt").exists()
    assert st.mesh is None
    w.open_path(mesh_file)  # the start goes on as usual
    assert st.mesh.name == "two_spheres.obj" and st.peaks
    qtbot.waitUntil(lambda: "corrupt autosave" in st.error, timeout=5000)  # still reported
    assert autosave.orphans(folder) == []  # never offered again


def test_problems_are_still_reported_after_a_restore(qtbot, folder, mesh_file, window_in):
    sub = Substitution(Sphere(np.array((0.0, 0.0, 0.0)), 1.0, np.array((0, 1, 2))), (1, 1, 1), 0.1, 5.0)
    left = _orphan(folder, wsio.Workspace(str(mesh_file), cell_size=0.1, accepted=(sub,)))
    (folder / "session-3-00000000.json").write_text("")
    w = window_in(folder)
    assert recovery.recover(w, policy="yes")
    st = w.state
    assert st.accepted == (sub,)
    qtbot.waitUntil(lambda: "corrupt autosave" in st.error and "restored" in st.status, timeout=5000)
    qtbot.waitUntil(lambda: not left.exists(), timeout=5000)


def test_an_autosave_whose_mesh_is_gone_is_reported_and_discarded(tmp_path, folder, window_in):
    gone = _orphan(folder, wsio.Workspace(str(tmp_path / "deleted.obj"), cell_size=0.1))
    w = window_in(folder)
    assert not recovery.recover(w, policy="yes")
    assert "deleted.obj" in w.state.error and "no longer exists" in w.state.error
    assert not gone.exists() and w.state.mesh is None


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_live_viewers_autosave_is_not_offered(folder, mesh_file, window_in):
    # another viewer process, still running
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        ws = wsio.Workspace(str(mesh_file), cell_size=0.1)
        theirs = _orphan(folder, ws, pid=other.pid, token=session_lock.process_token(other.pid))
        # a viewer of this process, still open
        a = window_in(folder)
        a.open_path(mesh_file)
        assert a.controller.edits.accept()
        ours = a.autosaver.flush()
        b = window_in(folder)
        asked = []
        assert not recovery.recover(b, policy="ask", ask=lambda *args: asked.append(args) or "yes")
        assert asked == [] and b.state.mesh is None and b.state.error == ""
        assert theirs.exists() and ours.exists()
        if session_lock.process_token(other.pid) is not None:  # a reused pid is not the owner
            assert not session_lock.is_live({"pid": other.pid, "host": socket.gethostname(), "token": "linux:0"})
    finally:
        other.kill()
        other.wait()
    assert [f.path for f in autosave.orphans(folder)] == [theirs]  # now it is gone
    assert recovery.recover(b, policy="yes") and b.state.mesh_path == str(mesh_file)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_question_offers_restore_discard_and_later(folder, mesh_file, window_in):
    """Defect 15: the recovery dialog had no "later": Later keeps the autosave, which the next
    start offers again; Discard deletes it."""
    a = window_in(folder)
    a.open_path(mesh_file)
    assert a.controller.edits.accept()
    left = a.autosaver.flush()
    session_lock.release(a.autosaver.lock)  # as if that viewer had died
    seen = []

    def answer(button):
        def click():
            box = QApplication.activeModalWidget()
            if not isinstance(box, QMessageBox):
                return QTimer.singleShot(50, click)
            seen.append((box.text(), [b.text() for b in box.buttons()]))
            next(b for b in box.buttons() if b.text() == button).click()

        QTimer.singleShot(50, click)

    b = window_in(folder)
    answer("Later")
    assert not recovery.recover(b, policy="ask")
    assert left.exists() and b.state.mesh is None  # kept, nothing opened
    assert "Kept the autosaved session" in b.state.status and "next start" in b.state.status
    answer("Discard")
    assert not recovery.recover(b, policy="ask")  # offered again
    [(text, buttons), (again, _)] = seen
    assert "two_spheres.obj" in text and "1 accepted" in text and again == text
    assert sorted(buttons) == ["Discard", "Later", "Restore"]
    assert not left.exists() and b.state.mesh is None
    assert "Discarded" in b.state.status


def test_restore_policy_from_flags_and_environment(monkeypatch):
    monkeypatch.delenv(recovery.ENV_POLICY, raising=False)
    assert recovery.policy_from(None) == "ask"
    assert recovery.policy_from(True) == "yes" and recovery.policy_from(False) == "no"
    monkeypatch.setenv(recovery.ENV_POLICY, "no")
    assert recovery.policy_from(None) == "no" and recovery.policy_from(True) == "yes"


def test_figure_mode_renders_the_autosave_with_restore_and_keeps_it(
    qapp, tmp_path, folder, mesh_file, monkeypatch, capsys
):
    from app.__main__ import main

    sub = Substitution(Sphere(np.array((0.0, 0.0, 0.0)), 1.0, np.array((0, 1, 2))), (1, 1, 1), 0.1, 5.0)
    left = _orphan(folder, wsio.Workspace(str(mesh_file), cell_size=0.1, accepted=(sub,)))
    monkeypatch.setenv(autosave.ENV_DIR, str(folder))
    out = tmp_path / "restored.json"
    assert main(["--restore", "--save-workspace", str(out), "--size", "200x150"]) == 0, capsys.readouterr().err
    assert wsio.load(out).accepted == (sub,)
    assert left.exists()  # figure mode deletes nothing
    left.unlink()
    assert main(["--restore", "--save-workspace", str(out)]) == 2
    assert "no autosaved session" in capsys.readouterr().err
    assert list(folder.iterdir()) == []


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_restored_work_is_unsaved_until_saved_and_its_autosave_is_kept(qtbot, tmp_path, folder, mesh_file, window_in):
    sub = Substitution(Sphere(np.array((0.0, 0.0, 0.0)), 1.0, np.array((0, 1, 2))), (1, 1, 1), 0.1, 5.0)
    _orphan(folder, wsio.Workspace(str(mesh_file), cell_size=0.1, accepted=(sub,)))
    other = tmp_path / "other.obj"
    other.write_bytes(mesh_file.read_bytes())
    w = window_in(folder, confirm_unsaved=True)
    asked = []
    w.ask_unsaved = lambda doing: asked.append(doing) or answer
    assert recovery.recover(w, policy="yes")
    st = w.state
    assert st.accepted == (sub,) and w.controller.files.unsaved_edits()  # in no file of the user's
    qtbot.waitUntil(lambda: [len(d["accepted"]) for d in _saved(folder)] == [1], timeout=5000)
    answer = "cancel"
    w.open_path(other)  # dropped the restored sphere without a question before
    assert asked == ["opening other.obj"] and st.mesh_path == str(mesh_file) and st.accepted == (sub,)
    w.close()  # quitting asks too, and keeps the autosave when cancelled
    assert len(asked) == 2 and w.isVisible()
    qtbot.wait(200)
    assert [len(d["accepted"]) for d in _saved(folder)] == [1]  # the work is still on disk
    w.controller.files.save_workspace(tmp_path / "mine.json")  # saved: the user's file now
    assert not w.controller.files.unsaved_edits()
    w.open_path(other)
    assert len(asked) == 2 and st.mesh_path == str(other)

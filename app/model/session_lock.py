"""Which viewer process owns an autosave: a lock record (pid, host, start token, session id).

Each running viewer writes its lock inside its own autosave file. At start a viewer offers
to restore only the autosaves whose owner is gone, so two viewers running side by side never
take each other's live session. A process is *gone* when its pid no longer exists, is a
zombie, or now belongs to another process (the start token differs: pids are reused, often
quickly in containers). A lock written on another host cannot be checked and counts as live.

Within one process several sessions may exist (tests build several windows); the sessions
still open are registered here, so a session of this very pid that is not registered is a
leftover of an earlier process with the same pid.
"""

from __future__ import annotations

import os
import socket
import sys
import uuid

_LIVE: set[str] = set()  # session ids open in this process


def process_token(pid: int) -> str | None:
    """A string that changes when ``pid`` is reused (its start time), or None if unknown.

    Linux: field 22 of ``/proc/<pid>/stat`` (start time in clock ticks since boot).
    """
    try:
        with open(f"/proc/{int(pid)}/stat", "rb") as f:
            stat = f.read().decode("ascii", "replace")
    except OSError:
        return None
    fields = stat[stat.rfind(")") + 2 :].split()  # the command name may hold spaces and ")"
    return f"linux:{fields[19]}" if len(fields) > 19 else None


def _zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{int(pid)}/stat", "rb") as f:
            stat = f.read().decode("ascii", "replace")
    except OSError:
        return False
    return stat[stat.rfind(")") + 2 :][:1] in ("Z", "X")


if sys.platform == "win32":  # ctypes.windll exists only there (and mypy checks this only there)

    def _windows_alive(pid: int) -> bool:
        import ctypes

        kernel32 = ctypes.windll.kernel32
        handle = kernel32.OpenProcess(0x1000, False, int(pid))  # PROCESS_QUERY_LIMITED_INFORMATION
        if not handle:
            return False
        try:
            code = ctypes.c_ulong()
            return bool(kernel32.GetExitCodeProcess(handle, ctypes.byref(code))) and code.value == 259
        finally:
            kernel32.CloseHandle(handle)


def pid_alive(pid: int, token: str | None = None) -> bool:
    """True when process ``pid`` runs (and, when ``token`` is given, is the same process)."""
    pid = int(pid)
    if pid <= 0:
        return False
    if sys.platform == "win32":
        return _windows_alive(pid)
    try:
        os.kill(pid, 0)  # signal 0: existence check only
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by another user
        pass
    if _zombie(pid):
        return False
    now = process_token(pid)
    return token is None or now is None or now == token


def new_session() -> dict:
    """The lock of a new session of this process, registered as live until :func:`release`."""
    session = uuid.uuid4().hex
    _LIVE.add(session)
    return {"pid": os.getpid(), "host": socket.gethostname(), "token": process_token(os.getpid()), "session": session}


def release(lock: dict) -> None:
    """This process closed the session of ``lock``."""
    _LIVE.discard(str(lock.get("session", "")))


def is_live(lock: dict) -> bool:
    """Whether the owner of ``lock`` may still be running (then its autosave is not offered)."""
    try:
        pid = int(lock["pid"])
    except (KeyError, TypeError, ValueError):
        return False  # no usable owner: nobody can be using it
    if lock.get("host") and lock["host"] != socket.gethostname():
        return True
    if pid == os.getpid():
        return str(lock.get("session", "")) in _LIVE
    return pid_alive(pid, lock.get("token"))

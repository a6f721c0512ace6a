"""The viewer's latency seen from outside its process: an X key event into the real window, to
the last frame of the 3-D view that shows the change (``bench_viewer.py --outside``).

A child process (``--serve MESH``) makes the viewer's window, opens the mesh, waits for its
candidates, gives the cube-size slider the keyboard focus, prints where its 3-D view and kind
selector are on the screen and runs Qt's event loop: nothing else, no timing. This process
sends key presses through the X server (XTest, as a keyboard would: libXtst by ctypes), and
reads the 3-D view's pixels from the X server (``XGetImage`` of the screen, about every 5 ms)
until they have not changed for :data:`SETTLE` s and the child has used no CPU for a while
(its background work done). The time of an action is that of the first grab showing the
view's last change (so the frame of the result, not an intermediate one: an accept's own
frame, a new volume before its candidates); the first change is given too. The CPU seconds
are the child's (all its threads, ``/proc``) from the key press to that last change.

Actions, as in the in-process figures: the s step (Right on the slider, each to a new cube
size), the peak step (N), the kind switch (Down / Up on the kind selector: cylinders and back
to spheres, cached), the accept (A); with ``--accepts N``, a fresh window on the mesh, every
kind listed (End on the selector) and N accepts in a row. Goals (issue 20): s step 0.25 s,
peak step 0.1 s, kind switch 0.3 s, accept 0.3 s.
"""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SETTLE = 1.0  #: the view unchanged this long (and the child idle): the action is over
POLL = 0.005  #: seconds between two grabs
GOALS = {"s step": 0.25, "peak step": 0.1, "kind switch": 0.3, "accept": 0.3}


class X:
    """The X server through libX11 and libXtst: key presses, pointer moves, screen pixels."""

    def __init__(self) -> None:
        self.x11, self.xtst = ctypes.CDLL("libX11.so.6"), ctypes.CDLL("libXtst.so.6")
        x = self.x11
        x.XOpenDisplay.restype, x.XOpenDisplay.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
        x.XDefaultRootWindow.restype, x.XDefaultRootWindow.argtypes = ctypes.c_ulong, [ctypes.c_void_p]
        x.XStringToKeysym.restype, x.XStringToKeysym.argtypes = ctypes.c_ulong, [ctypes.c_char_p]
        x.XKeysymToKeycode.restype, x.XKeysymToKeycode.argtypes = ctypes.c_ubyte, [ctypes.c_void_p, ctypes.c_ulong]
        x.XGetImage.restype = ctypes.c_void_p
        x.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong] + [ctypes.c_int] * 2 + [ctypes.c_uint] * 2
        x.XGetImage.argtypes += [ctypes.c_ulong, ctypes.c_int]
        x.XFree.argtypes, x.XFlush.argtypes = [ctypes.c_void_p], [ctypes.c_void_p]
        self.xtst.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
        self.xtst.XTestFakeMotionEvent.argtypes = [ctypes.c_void_p] + [ctypes.c_int] * 3 + [ctypes.c_ulong]
        self.xtst.XTestFakeButtonEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_ulong]
        self.dpy = x.XOpenDisplay(None)
        if not self.dpy:
            sys.exit("bench_outside: cannot open the X display")
        self.root = x.XDefaultRootWindow(self.dpy)
        self.shm: Shm | None = None

    def key(self, name: str) -> None:
        """Press and release the key ``name`` (an X keysym name: "Right", "a", "End")."""
        code = self.x11.XKeysymToKeycode(self.dpy, self.x11.XStringToKeysym(name.encode()))
        self.xtst.XTestFakeKeyEvent(self.dpy, code, 1, 0)
        self.xtst.XTestFakeKeyEvent(self.dpy, code, 0, 0)
        self.x11.XFlush(self.dpy)

    def click(self) -> None:
        """Press and release the first button where the pointer is."""
        self.xtst.XTestFakeButtonEvent(self.dpy, 1, 1, 0)
        self.xtst.XTestFakeButtonEvent(self.dpy, 1, 0, 0)
        self.x11.XFlush(self.dpy)

    def move(self, x: int, y: int) -> None:
        self.xtst.XTestFakeMotionEvent(self.dpy, -1, int(x), int(y), 0)
        self.x11.XFlush(self.dpy)

    def grab(self, rect) -> bytes:
        """The screen's pixels in ``rect`` (x, y, w, h), as bytes: through shared memory
        (MIT-SHM: a grab of the view is a copy in the server, about 1 ms; through the socket
        it took 9 ms of the single-threaded server, and the viewer's own frames waited)."""
        if self.shm is None:
            self.shm = Shm(self, rect)
        if self.shm.rect == tuple(rect):
            return self.shm.grab()
        x, y, w, h = rect
        img = self.x11.XGetImage(self.dpy, self.root, x, y, w, h, ctypes.c_ulong(-1).value, 2)  # ZPixmap
        if not img:
            return b""
        # XImage: int width, height, xoffset, format; char *data; 6 ints; int bytes_per_line
        data = ctypes.c_void_p.from_address(img + 16).value
        bpl = ctypes.c_int.from_address(img + 16 + 8 + 5 * 4).value
        out = ctypes.string_at(data, bpl * h)
        self.x11.XFree(data)
        self.x11.XFree(img)
        return out


class Shm:
    """One shared-memory image of a fixed rectangle of the screen (libXext's MIT-SHM)."""

    def __init__(self, xs: X, rect) -> None:
        self.xs, self.rect = xs, tuple(int(v) for v in rect)
        x11, ext, libc = xs.x11, ctypes.CDLL("libXext.so.6"), ctypes.CDLL(None, use_errno=True)
        self.ext = ext
        x11.XDefaultScreen.argtypes = [ctypes.c_void_p]
        x11.XDefaultVisual.restype, x11.XDefaultVisual.argtypes = ctypes.c_void_p, [ctypes.c_void_p, ctypes.c_int]
        x11.XDefaultDepth.argtypes = [ctypes.c_void_p, ctypes.c_int]
        screen = x11.XDefaultScreen(xs.dpy)
        visual, depth = x11.XDefaultVisual(xs.dpy, screen), x11.XDefaultDepth(xs.dpy, screen)
        # XShmSegmentInfo: unsigned long shmseg; int shmid; char *shmaddr; int readOnly
        self.info = (ctypes.c_char * 32)()
        ext.XShmCreateImage.restype = ctypes.c_void_p
        ext.XShmCreateImage.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int]
        ext.XShmCreateImage.argtypes += [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint]
        _, _, w, h = self.rect
        self.img = ext.XShmCreateImage(xs.dpy, visual, depth, 2, None, self.info, w, h)
        bpl = ctypes.c_int.from_address(self.img + 16 + 8 + 5 * 4).value
        self.size = bpl * h
        libc.shmget.restype, libc.shmat.restype = ctypes.c_int, ctypes.c_void_p
        libc.shmat.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_int]
        shmid = libc.shmget(0, self.size, 0o1000 | 0o600)  # IPC_PRIVATE, IPC_CREAT
        self.addr = libc.shmat(shmid, None, 0)
        libc.shmctl(shmid, 0, None)  # IPC_RMID: gone once both sides detach
        ctypes.c_int.from_address(ctypes.addressof(self.info) + 8).value = shmid
        ctypes.c_void_p.from_address(ctypes.addressof(self.info) + 16).value = self.addr
        ctypes.c_void_p.from_address(self.img + 16).value = self.addr  # image->data
        ext.XShmAttach.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        ext.XShmAttach(xs.dpy, self.info)
        ext.XShmGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
        ext.XShmGetImage.argtypes += [ctypes.c_ulong]

    def grab(self) -> bytes:
        x, y, _, _ = self.rect
        self.ext.XShmGetImage(self.xs.dpy, self.xs.root, self.img, x, y, ctypes.c_ulong(-1).value)
        return ctypes.string_at(self.addr, self.size)


def cpu_seconds(pid: int) -> float:
    """User and system CPU seconds of process ``pid`` (every thread)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def settle(xs: X, rect, pid: int, since: float, timeout: float = 120.0) -> list:
    """Grab until the view has not changed for :data:`SETTLE` s and the child is idle; the
    ``(seconds since ``since``, child CPU)`` of each change."""
    prev, changes, last = xs.grab(rect), [], time.perf_counter()
    cpu = [(last, cpu_seconds(pid))]
    while time.perf_counter() - since < timeout:
        t = time.perf_counter()
        img = xs.grab(rect)
        if img != prev:
            prev, last = img, t
            changes.append((t - since, cpu_seconds(pid)))
        if t - last > SETTLE:
            cpu.append((t, cpu_seconds(pid)))
            cpu = [c for c in cpu if t - c[0] <= 0.5]
            if cpu[-1][1] - cpu[0][1] < 0.02 and t - cpu[0][0] >= 0.3:  # idle: under 4 % of a core
                break
        time.sleep(POLL)
    return changes


def timed(xs: X, rect, pid: int, key: str) -> tuple | None:
    """``(first change, last change, child CPU to the last)`` of the key press ``key``."""
    c0 = cpu_seconds(pid)
    t0 = time.perf_counter()
    xs.key(key)
    changes = settle(xs, rect, pid, t0)
    if not changes:
        return None
    return changes[0][0], changes[-1][0], changes[-1][1] - c0


def serve(mesh: str) -> None:
    """The child: the real window on ``mesh``, its layout printed once its candidates are shown."""
    sys.path.insert(0, str(REPO / "benchmarks"))
    import bench_viewer as bv
    from PySide6.QtCore import QPoint
    from PySide6.QtWidgets import QApplication

    os.environ["QT_QPA_PLATFORM"] = "xcb"
    app = QApplication.instance() or QApplication([])
    from app.views.main_window import create_window

    win = create_window()
    win.show()
    win.controller.open(Path(mesh))
    bv.wait(app, lambda: bool(win.state.peaks), timeout=300)
    bv.idle(app, win)
    win.activateWindow()
    win.params.slider.setFocus()

    def rect(w) -> list:
        p = w.mapToGlobal(QPoint(0, 0))
        return [p.x(), p.y(), w.width(), w.height()]

    bar = win.statusBar()
    print("ready " + json.dumps({"view": rect(win.scene.widget), "kind": rect(win.peaks.kind), "bar": rect(bar)}))
    sys.stdout.flush()
    app.exec()


def _child(mesh: Path):
    env = dict(os.environ, PYTHONPATH=str(REPO), QT_QPA_PLATFORM="xcb")
    child = subprocess.Popen(
        [sys.executable, __file__, "--serve", str(mesh)], stdout=subprocess.PIPE, text=True, env=env, cwd=REPO
    )
    assert child.stdout is not None
    for line in child.stdout:
        if line.startswith("ready "):
            return child, json.loads(line[len("ready ") :])
    sys.exit(f"bench_outside: the viewer on {mesh.name} never showed its candidates")


def _session(xs: X, mesh: Path, plan: list) -> dict:
    """One child on ``mesh``: ``plan`` is [(action, key), ...]; the results by action."""
    child, where = _child(mesh)
    try:
        view = tuple(where["view"])
        bx, by, bw, bh = where["bar"]
        xs.move(bx + 5, by + bh // 2)  # the pointer on the window (X's focus follows it), off the view
        settle(xs, view, child.pid, time.perf_counter())
        out: dict = {}
        for action, key in plan:
            if action is None:  # a step of the set-up (e.g. the kind selector focused), untimed
                if key == "focus kind":
                    kx, ky, kw, kh = where["kind"]
                    xs.move(kx + kw // 2, ky + kh // 2)
                    xs.click()
                    time.sleep(0.5)
                    xs.key("Escape")  # the list closed, the selector keeps the focus
                    xs.move(bx + 5, by + bh // 2)
                else:
                    xs.key(key)
                settle(xs, view, child.pid, time.perf_counter())
                continue
            r = timed(xs, view, child.pid, key)
            out.setdefault(action, []).append(r)
            print(
                f"  {mesh.name} {action} ({key}): "
                + ("no change" if r is None else "first %.3f, last %.3f s, CPU %.2f s" % r),
                flush=True,
            )
        return out
    finally:
        child.terminate()
        try:
            child.wait(10)
        except subprocess.TimeoutExpired:
            child.kill()


def _med(rows, k: int) -> str:
    vals = sorted(r[k] for r in rows if r is not None)
    if not vals:
        return "-"
    return f"{vals[len(vals) // 2]:.3f} (worst {vals[-1]:.3f})"


def run(meshes: list, moves: int, accepts: int) -> None:
    xs = X()
    rows = []
    for mesh in meshes:
        plan = [("s step", "Right")] * moves + [("peak step", "n")] * moves
        plan += [(None, "focus kind")] + [("kind switch", k) for k in ("Down", "Up") * max(1, moves // 2)]
        plan += [("accept", "a")] * max(1, moves // 2)
        res = _session(xs, mesh, plan)
        if accepts:
            run_ = _session(xs, mesh, [(None, "focus kind"), (None, "End")] + [("accept run", "a")] * accepts)
            res["accept run"] = run_.get("accept run", [])
            times = [r[1] for r in res["accept run"] if r is not None]
            if times:
                print(
                    f"{mesh.name}: {len(times)} accepts over every kind (outside): first {times[0]:.3f}, median "
                    f"{sorted(times)[len(times) // 2]:.3f}, worst {max(times):.3f}, last {times[-1]:.3f} s; "
                    f"{sum(t <= 0.3 for t in times)} of {accepts} within 0.3 s",
                    flush=True,
                )
        rows.append((mesh.name, res))
    print("\nfrom outside (X key event to the last frame of the 3-D view; median (worst) s; CPU: the viewer's)\n")
    print("| mesh | action | goal | last frame | first change | CPU |")
    print("|---|---|---|---|---|---|")
    for name, res in rows:
        for action, rs in res.items():
            goal = GOALS.get(action, GOALS["accept"])
            print(f"| {name} | {action} | {goal} | {_med(rs, 1)} | {_med(rs, 0)} | {_med(rs, 2)} |")


if __name__ == "__main__" and len(sys.argv) == 3 and sys.argv[1] == "--serve":
    serve(sys.argv[2])

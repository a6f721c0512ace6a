"""Viewer responsiveness: start-up to the first frame, and cube-size slider release to the
redrawn frame, in the real window (Qt on X, VTK rendering through Mesa).

Run ``python benchmarks/bench_viewer.py [MESH ...]``; without meshes it uses the built-in
demo, ../shared/models/cow.obj when present, and scan-like meshes of 500 k and 1 M faces
(:func:`houghcore.synthetic.scan`). With no ``DISPLAY`` it starts Xvfb (as the GUI tests do).

For each mesh: the seconds from ``open`` to the first frame showing the mesh with its
accumulator volume and peaks; then, for each of ``--moves`` cube sizes, the seconds from the
moment the slider's value is set (a release: the 150 ms debounce included, as a user feels
it) to the end of the render that shows the new volume; then the next candidate (peak step),
a switch of kind (to cylinders and back to spheres, cached) and an accept, each to the
frame showing the new ranking. Goal (issue 5): the slider under 1 s on 1 M faces. The votes
are always exact; what the view reduces is what it draws (at most ``app.jobs.MAX_LINES``
normals, ``app.scene_view.MAX_CUBES`` cubes, a decimated copy of a mesh over 200 k faces
while interacting). On such a mesh the new volume is drawn as soon as
its votes are cast, before the engine has its candidates: "full mesh again" is then the time
to the candidates and the full mesh on screen (idle). ``--startup MESH`` measures the start-up
on MESH instead of the demo; ``--startup-only`` stops after it.

``--outside`` times the s step, peak step, kind switch and accept from outside the process:
X key events into the real window, to the frame of the 3-D view that shows the change, read
from the X server's pixels (:mod:`bench_outside`); ``--accepts N`` adds N accepts in a row.

``--fresh N`` times the start-up from outside: N new processes (``--startup-only``), each
from its spawn (the interpreter's start included) through its phases: Python up (the
in-process figures start there), imports (PySide6, then the window's modules), the window
made (pyvista, pyvistaqt and the 3-D view), shown, the mesh loaded (in the worker), its first
frame, the engine's first run (in the worker), the frame of its candidates; with the
process's CPU seconds (all its threads: the steadier figure on a shared machine) at the
first frame and at the candidates.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
COW = REPO.parent / "shared" / "models" / "cow.obj"


def ensure_display() -> subprocess.Popen | None:
    """Start Xvfb on a free display when there is none; Qt must use xcb (not offscreen)."""
    os.environ["QT_QPA_PLATFORM"] = "xcb"
    if os.environ.get("DISPLAY"):
        return None
    exe = shutil.which("Xvfb")
    if exe is None:
        sys.exit("bench_viewer: no DISPLAY and no Xvfb (run scripts/apt-deps.sh as root)")
    r, w = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(w), "-screen", "0", "1600x1200x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    os.environ["DISPLAY"] = f":{number}"
    return proc


class FrameClock:
    """Wraps the scene's ``set_volume`` and ``render`` to see when a new volume is on screen."""

    def __init__(self, scene, shown=None) -> None:
        self.volume_size = None
        self.frame_size = None  # cube size of the volume in the last finished render
        self.frame_time = 0.0
        self.renders = 0
        self.first_time = None  # the first finished render once ``shown()`` (a mesh is on screen)
        set_volume, render = scene.set_volume, scene.render

        def _set_volume(votes, grid, **kw):
            self.volume_size = None if grid is None else float(grid.cell_size)
            return set_volume(votes, grid, **kw)

        def _render():
            render()
            self.renders += 1
            self.frame_size, self.frame_time = self.volume_size, time.perf_counter()
            if self.first_time is None and shown is not None and shown():
                self.first_time = self.frame_time

        scene.set_volume, scene.render = _set_volume, _render


def wait(app, until, timeout=120.0) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        app.processEvents()
        if until():
            return True
        time.sleep(0.002)
    return False


def _timers(controller) -> list:
    """Every QTimer the controller and its collaborators (analysis, display, surfaces, error
    map, ...) hold as an attribute: the debounces and prefetches that start jobs."""
    from qtpy.QtCore import QTimer

    found, seen = [], set()
    for owner in [controller, *vars(controller).values()]:
        for value in vars(owner).values() if hasattr(owner, "__dict__") else ():
            if isinstance(value, QTimer) and id(value) not in seen:
                seen.add(id(value))
                found.append(value)
    return found


def idle(app, win, settle=0.05) -> None:
    """No job running and no timer about to start one (prefetches finish first)."""
    timers = _timers(win.controller)
    assert timers, "the controller's debounce and prefetch timers were not found"
    wait(app, lambda: not win.state.busy and not any(tm.isActive() for tm in timers), timeout=120)
    t = time.perf_counter() + settle
    wait(app, lambda: time.perf_counter() > t and not win.state.busy, timeout=120)


def _stat(times) -> str:
    if not times:
        return "-"
    ts = sorted(times)
    return f"{ts[len(ts) // 2]:.3f} (worst {ts[-1]:.3f})"


def _frame_of(app, clock, win, t, target, timeout=120.0) -> float | None:
    """Seconds from ``t`` to the end of the first render showing the volume of cube size ``target``
    (on a large mesh, maybe over its level-of-detail copy: see ``full`` in :func:`bench`)."""
    ok = wait(
        app,
        lambda: (
            clock.frame_size is not None and abs(clock.frame_size - target) <= 1e-9 * target and clock.frame_time > t
        ),
        timeout,
    )
    return clock.frame_time - t if ok else None


def _ranking_shown(app, clock, ctl, t, act, done) -> float | None:
    """Seconds from ``t`` to the frame showing the engine's ranking after ``act()`` (False
    from ``act``: nothing done, None) once ``done()``; None when not within 120 s."""
    shown = {}
    orig = ctl.analysis.show_engine

    def spy(key, _o=orig):
        _o(key)
        shown["t"] = time.perf_counter()

    ctl.analysis.show_engine = spy
    try:
        if act() is False:
            return None
        ok = wait(
            app,
            lambda: done() and ctl.analysis.is_current() and "t" in shown and clock.frame_time >= shown["t"] - 1e-3,
            120,
        )
    finally:
        ctl.analysis.show_engine = orig
    return clock.frame_time - t if ok else None


def _accepts(app, win, clock, ctl, state, count: int) -> list:
    """Seconds of up to ``count`` accepts, each from idle to the next ranking on screen."""
    times = []
    for _ in range(count):
        idle(app, win)
        if not state.peaks:
            break
        n0 = len(state.accepted)
        t = time.perf_counter()
        dt = _ranking_shown(app, clock, ctl, t, ctl.edits.accept, lambda n0=n0: len(state.accepted) > n0)
        if dt is None:
            break
        times.append(dt)
    return times


def bench(app, path: Path, moves: int, accepts: int = 0) -> dict:
    from PySide6.QtCore import Qt
    from PySide6.QtTest import QTest

    from app.views.main_window import create_window

    win = create_window()
    clock = FrameClock(win.scene)
    win.show()
    state, ctl = win.state, win.controller
    t0 = time.perf_counter()
    ctl.open(path)
    if not wait(app, lambda: clock.frame_size is not None and state.peaks):
        print(f"{path.name}: no first frame within 120 s ({state.error})")
        return {}
    res = {"open": clock.frame_time - t0, "faces": state.mesh.n_faces}
    slider = win.params.slider

    # -- s step on slider release (a short drag, then release; debounce included) ----------
    lo, hi = state.cell_size_range
    base = state.cell_size
    rel, full = [], []  # full: until the full mesh is drawn again (idle)
    for f in (0.8, 1.25, 0.65, 1.5, 0.9, 1.1)[:moves]:
        s = min(max(base * f, lo), hi)
        idle(app, win)
        p0, p1 = slider.value(), slider.to_pos(s)
        slider.setSliderDown(True)
        for k in range(1, 5):  # a drag: a few positions on the way
            slider.setValue(int(round(p0 + (p1 - p0) * k / 4)))
            app.processEvents()
            time.sleep(0.03)
        t = time.perf_counter()
        slider.setSliderDown(False)  # release
        target = float(ctl.analysis.grid_for(state.cell_size).cell_size)
        dt = _frame_of(app, clock, win, t, target)
        if dt is not None:
            rel.append(dt)
            scene = win.scene
            if hasattr(scene, "lod_shown") and scene.lod_shown():
                if wait(app, lambda: not scene.lod_shown(), 60):
                    full.append(clock.frame_time - t)
            else:
                full.append(dt)
    res["release"], res["full"] = rel, full

    # -- s step from the keyboard (slider focused, 5 of 1000 positions a press) ------------
    # always to a cube size not voted before: Right until the end of the range, then Left
    # from below where the presses started (alternating Right / Left measured the cache
    # after the first two presses)
    key = []
    slider.setFocus()
    seen = {round(float(state.cell_size), 12)}
    direction = Qt.Key.Key_Right
    for _ in range(moves):
        idle(app, win)
        if slider.value() >= slider.maximum():
            direction = Qt.Key.Key_Left
            slider.setValue(min(slider.to_pos(min(seen)) - 1, slider.maximum()))  # below every size seen
            idle(app, win)
        t = time.perf_counter()
        QTest.keyClick(slider, direction)
        if round(float(state.cell_size), 12) in seen:
            continue  # a size voted before (cached): not a step to a new value
        seen.add(round(float(state.cell_size), 12))
        target = float(ctl.analysis.grid_for(state.cell_size).cell_size)
        dt = _frame_of(app, clock, win, t, target)
        if dt is not None:
            key.append(dt)
    res["key"] = key

    # -- peak step (next candidate) --------------------------------------------------------
    peak = []
    idle(app, win)
    for k in range(moves):
        idle(app, win, settle=0.02)
        n = len(state.peaks)
        if n < 2:
            break
        r = clock.renders
        t = time.perf_counter()
        state.peak_index = (state.peak_index + 1) % min(n, 4)
        if wait(app, lambda: clock.renders > r and clock.frame_time > t, 30):
            peak.append(clock.frame_time - t)
    res["peak"] = peak

    # -- kind switch (the other kind's ranking on screen; back to spheres, cached) --------------
    kind = []
    for k in ("cylinder", "sphere") * max(1, moves // 2):
        idle(app, win)
        t = time.perf_counter()
        dt = _ranking_shown(app, clock, ctl, t, lambda k=k: setattr(state, "kind", k), lambda: True)
        if dt is not None:
            kind.append(dt)
    res["kind"] = kind

    # -- accept (the next ranking on screen) ------------------------------------------------
    acc = _accepts(app, win, clock, ctl, state, max(1, moves // 2))
    res["accept"] = acc

    # -- a run of accepts over every kind (each back to a shown ranking) ---------------------
    run = []
    if accepts:
        idle(app, win)
        state.kind = "all"
        run = _accepts(app, win, clock, ctl, state, accepts)
        if run:
            print(
                f"{path.name}: {len(run)} accepts over every kind: first {run[0]:.3f}, median "
                f"{sorted(run)[len(run) // 2]:.3f}, worst {max(run):.3f}, last {run[-1]:.3f} s",
                flush=True,
            )
    res["accepts"] = run
    print(
        f"{path.name}: {res['faces']:,} faces; open {res['open']:.2f} s; s release {_stat(rel)}; "
        f"s key {_stat(key)}; full mesh after release {_stat(full)}; peak {_stat(peak)}; kind {_stat(kind)}; "
        f"accept {_stat(acc)}",
        flush=True,
    )
    ctl.shutdown()
    win.close()
    app.processEvents()
    return res


SPAWNED = "BENCH_VIEWER_SPAWNED"  # the parent's wall clock (time.time()) as it spawned this process
PHASES = ("python", "imports", "window made", "window shown", "mesh loaded", "first frame", "engine", "candidates")


class Phases:
    """Seconds since the process was spawned (:data:`SPAWNED`, else since this object was made)
    at each phase of the start-up, and the process's CPU seconds at its frames."""

    def __init__(self) -> None:
        self.origin = float(os.environ.get(SPAWNED, time.time()))
        self.at: dict = {}

    def mark(self, name: str, *, cpu: bool = False) -> None:
        if name not in self.at:
            self.at[name] = time.time() - self.origin
            if cpu:
                r = resource.getrusage(resource.RUSAGE_SELF)
                self.at[name + " cpu"] = r.ru_utime + r.ru_stime

    def watch(self, win) -> None:
        """Marks the mesh loaded (its delivery to the GUI thread) and the engine's first run
        (in the worker) of the window ``win``, which is about to open a mesh."""
        from app.controllers import jobs

        ctl, engine_states = win.controller, jobs.engine_states
        on_loaded = ctl._on_loaded

        def loaded(lo):
            self.mark("mesh loaded")
            on_loaded(lo)

        def timed_engine(*a, **k):
            out = engine_states(*a, **k)
            self.mark("engine")
            return out

        ctl._on_loaded, jobs.engine_states = loaded, timed_engine


def fresh(mesh: Path | None, runs: int) -> None:
    """``runs`` start-ups, each in a new process, timed from its spawn; one table row each."""
    cmd = [sys.executable, __file__, "--startup-only"] + (["--startup", str(mesh)] if mesh else [])
    print("| run | " + " | ".join(PHASES) + " | CPU at first frame | CPU at candidates |")
    print("|---" * (len(PHASES) + 3) + "|")
    for k in range(runs):
        env = dict(os.environ, **{SPAWNED: repr(time.time())})
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=REPO)
        line = next((ln for ln in done.stdout.splitlines() if ln.startswith("phases ")), None)
        if line is None:
            print(f"| {k + 1} | failed: {done.stderr.strip().splitlines()[-1:]} |")
            continue
        at = json.loads(line[len("phases ") :])
        cells = [f"{at[p]:.2f}" if p in at else "-" for p in PHASES]
        cpus = [f"{at[p]:.2f}" if p in at else "-" for p in ("first frame cpu", "candidates cpu")]
        print(f"| {k + 1} | " + " | ".join(cells + cpus) + " |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", type=Path)
    ap.add_argument("--moves", type=int, default=5)
    ap.add_argument("--accepts", type=int, default=0, help="then this many accepts over every kind (each timed)")
    ap.add_argument("--faces", type=int, nargs="*", default=[1_000_000])
    ap.add_argument(
        "--startup", type=Path, default=None, help="the mesh opened for the start-up figure (default: the demo)"
    )
    ap.add_argument("--startup-only", action="store_true", help="stop after the start-up figure")
    ap.add_argument("--fresh", type=int, default=0, metavar="N", help="N start-ups in new processes, by phase")
    ap.add_argument("--outside", action="store_true", help="time X key events to the frame, from outside")
    args = ap.parse_args()
    if args.fresh:
        return fresh(args.startup, args.fresh)
    xvfb = ensure_display()
    if args.outside:  # benchmarks/bench_outside.py
        import bench_outside

        try:
            from app import demo

            return bench_outside.run(args.meshes or [demo.demo_path(), COW], args.moves, args.accepts)
        finally:
            if xvfb is not None:
                xvfb.terminate()
    try:
        phases = Phases()
        phases.mark("python")  # the interpreter up, the bench's own imports done: the in-process figures' origin
        t0 = time.perf_counter()
        from PySide6.QtWidgets import QApplication

        app = QApplication.instance() or QApplication([])
        from app.views.main_window import create_window

        phases.mark("imports")
        win = create_window()  # start-up: imports, window, demo, first frame
        phases.mark("window made")
        loaded = lambda: win.controller.ctx.loaded is not None  # noqa: E731
        clock = FrameClock(win.scene, shown=loaded)
        first_render = win.scene.render

        def render():  # the phases' marks of the two frames
            first_render()
            if loaded():
                phases.mark("first frame", cpu=True)
            if clock.frame_size is not None and win.state.peaks:
                phases.mark("candidates", cpu=True)

        win.scene.render = render
        win.show()
        app.processEvents()
        phases.mark("window shown")
        from app import demo

        first_mesh = args.startup or demo.demo_path()
        phases.watch(win)
        win.controller.open(first_mesh)
        wait(app, lambda: clock.frame_size is not None and win.state.peaks)
        startup = clock.frame_time - t0
        first = clock.first_time - t0 if clock.first_time is not None else float("nan")
        print(
            f"start-up (in-process, imports included): {Path(first_mesh).name} on screen "
            f"{first:.2f} s, with its candidates and volume {startup:.2f} s",
            flush=True,
        )
        print("phases " + json.dumps(phases.at), flush=True)
        win.controller.shutdown()
        win.close()
        if args.startup_only:
            return
        meshes = list(args.meshes)
        with tempfile.TemporaryDirectory() as tmp:
            if not meshes:
                meshes = [demo.demo_path()] + ([COW] if COW.is_file() else [])
                import trimesh

                from houghcore import synthetic as synthetic

                for n in args.faces:
                    sc = synthetic.scan(n)
                    p = Path(tmp) / f"scan_{n}.ply"
                    trimesh.Trimesh(sc.vertices, sc.faces, process=False).export(p, file_type="ply", encoding="binary")
                    meshes.append(p)
            rows = [(Path(p).name, bench(app, Path(p), args.moves, args.accepts)) for p in meshes]
        print(f"\nstart-up: the mesh on screen {first:.2f} s, its candidates {startup:.2f} s\n")
        print(
            "| mesh | faces | open | s step (key) | s step (release) | full mesh again | peak step | kind switch "
            "| accept |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for name, r in rows:
            if r:
                print(
                    f"| {name} | {r['faces']:,} | {r['open']:.2f} | {_stat(r['key'])} | {_stat(r['release'])} "
                    f"| {_stat(r['full'])} "
                    f"| {_stat(r['peak'])} | {_stat(r['kind'])} | {_stat(r['accept'])} |"
                )
    finally:
        if xvfb is not None:
            xvfb.terminate()


if __name__ == "__main__":
    main()

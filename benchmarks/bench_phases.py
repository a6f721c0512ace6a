"""Where the viewer's actions spend their time, in process: the wait before the engine's job
starts, the engine's work (in the worker), the drawing of its result (the scene's ``set_*``
calls and the panels, in the GUI thread) and the render of the 3-D view (VTK through Mesa,
then Qt's paint of the window), per action, on the real window (Qt on X, as
``bench_viewer.py``; with no ``DISPLAY`` it starts Xvfb).

    PYTHONPATH=. python benchmarks/bench_phases.py [MESH ...] [--runs N]

For each mesh (default ../shared/models/cow.obj and ../shared/models/cad/plate_holes.STL),
each action is run ``--runs`` times from idle: the s step (Right on the slider, each to a new
cube size), the peak step (the next candidate), the kind switch (to cylinders and back,
cached) and the accept (the first candidate of every kind). The phases are marked by
wrapping the engine's job (:func:`app.controllers.jobs.engine_states`), the scene's
``render`` and the window's next paint; the CPU seconds are the process's (all threads)
from the action to its frame. Medians in ms. The outside figures, the user's latency, are
``bench_viewer.py --outside``'s; these tell what to make faster.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))
SHARED = REPO.parent / "shared" / "models"
PHASES = ("wait", "engine", "drawing", "render", "paint", "total", "CPU")


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class Marks:
    """The times of one action's events: the engine's job, the renders, the paints."""

    def __init__(self, win) -> None:
        from app.controllers import jobs

        self.t: dict = {}
        self.paints: list = []
        real_states, real_render = jobs.engine_states, win.scene.render

        def states(*a, **k):
            self.t.setdefault("engine start", time.perf_counter())
            out = real_states(*a, **k)
            self.t.setdefault("engine end", time.perf_counter())
            return out

        def render():  # the last one is the action's frame (an accept's own frame may come first)
            self.t["render start"] = time.perf_counter()
            real_render()
            self.t["render end"] = time.perf_counter()

        jobs.engine_states, win.scene.render = states, render
        from PySide6.QtCore import QEvent, QObject

        marks = self

        class Paints(QObject):
            def eventFilter(self, obj, ev):  # Qt's name
                if ev.type() == QEvent.Type.Paint:
                    marks.paints.append(time.perf_counter())
                return False

        self._filter = Paints()
        win.scene.widget.installEventFilter(self._filter)

    def clear(self) -> None:
        self.t.clear()
        self.paints.clear()


def _phases(m: Marks, t0: float, cpu: float) -> dict | None:
    t = m.t
    if "render end" not in t:
        return None
    end = t["render end"]
    paint = next((p for p in m.paints if p >= end), end)
    if "engine start" in t and t["engine start"] < t["render start"]:
        wait, engine = t["engine start"] - t0, t["engine end"] - t["engine start"]
        drawn_from = t["engine end"]
    else:  # no engine work (a cache lookup, a peak step)
        wait, engine, drawn_from = 0.0, 0.0, t0
    return {
        "wait": wait,
        "engine": engine,
        "drawing": t["render start"] - drawn_from,
        "render": end - t["render start"],
        "paint": paint - end,
        "total": paint - t0,
        "CPU": cpu,
    }


def run(app, mesh: Path, runs: int) -> list:
    import bench_viewer as bv
    from PySide6.QtCore import Qt
    from PySide6.QtTest import QTest

    from app.views.main_window import create_window

    win = create_window()
    win.show()
    st, ctl = win.state, win.controller
    ctl.open(mesh)
    bv.wait(app, lambda: bool(st.peaks), timeout=300)
    bv.idle(app, win)
    marks = Marks(win)
    slider = win.params.slider
    slider.setFocus()

    def step_s():
        QTest.keyClick(slider, Qt.Key.Key_Right)

    def step_peak():
        st.peak_index = (st.peak_index + 1) % max(1, min(len(st.peaks), 4))

    def switch():
        st.kind = "cylinder" if st.kind == "sphere" else "sphere"

    rows = []
    for name, act, setup in (
        ("s step", step_s, None),
        ("peak step", step_peak, None),
        ("kind switch", switch, None),
        ("accept", lambda: ctl.edits.accept(), lambda: setattr(st, "kind", "all")),
    ):
        if setup is not None:
            setup()
            bv.idle(app, win)
        got = []
        for _ in range(runs if name != "kind switch" else 2 * runs):
            bv.idle(app, win)
            if name == "peak step" and len(st.peaks) < 2:
                break
            marks.clear()
            c0, t0 = _cpu(), time.perf_counter()
            act()
            end = time.perf_counter() + 30

            def painted() -> bool:  # the window painted after the render of the engine's result
                t = marks.t
                after = "engine start" not in t or t.get("render start", 0.0) >= t.get("engine end", float("inf"))
                shown = bool(marks.paints) and marks.paints[-1] >= t.get("render end", float("inf"))
                return after and shown and ctl.analysis.is_current()

            while time.perf_counter() < end and not painted():
                app.processEvents()
                time.sleep(0.001)
            ph = _phases(marks, t0, _cpu() - c0)
            if ph is not None:
                got.append(ph)
        rows.append((mesh.name, name, got))
    ctl.shutdown()
    win.close()
    app.processEvents()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", type=Path)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    import bench_viewer as bv

    xvfb = bv.ensure_display()
    try:
        from PySide6.QtWidgets import QApplication

        app = QApplication.instance() or QApplication([])
        meshes = args.meshes or [SHARED / "cow.obj", SHARED / "cad" / "plate_holes.STL"]
        rows = [r for m in meshes for r in run(app, m, args.runs)]
        print("\n| mesh | action | n | " + " | ".join(PHASES) + " |")
        print("|---" * (len(PHASES) + 3) + "|")
        for mesh, action, got in rows:
            med = [sorted(g[p] for g in got)[len(got) // 2] * 1000 if got else float("nan") for p in PHASES]
            print(f"| {mesh} | {action} | {len(got)} | " + " | ".join(f"{v:.0f}" for v in med) + " |")
    finally:
        if xvfb is not None:
            xvfb.terminate()


if __name__ == "__main__":
    main()

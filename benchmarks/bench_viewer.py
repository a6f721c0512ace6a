"""Viewer responsiveness: start-up to the first frame, and cube-size slider release to the
redrawn frame, in the real window (Qt on X, VTK rendering through Mesa).

Run ``python benchmarks/bench_viewer.py [MESH ...]``; without meshes it uses the built-in
demo, ../shared/models/cow.obj when present, and scan-like meshes of 500 k and 1 M faces
(:func:`houghcore.synthetic.scan`). With no ``DISPLAY`` it starts Xvfb (as the GUI tests do).

For each mesh: the seconds from ``open`` to the first frame showing the mesh with its
accumulator volume and peaks; then, for each of ``--moves`` cube sizes, the seconds from the
moment the slider's value is set (a release: the 150 ms debounce included, as a user feels
it) to the end of the render that shows the new volume. Goal (issue 5): under 1 s on 1 M
faces. The votes are always exact; what the view reduces is what it draws (at most
``app.jobs.MAX_LINES`` normals, ``app.scene_view.MAX_CUBES`` cubes).
"""
from __future__ import annotations

import argparse
import os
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
    proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", "1600x1200x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    os.environ["DISPLAY"] = f":{number}"
    return proc


class FrameClock:
    """Wraps the scene's ``set_volume`` and ``render`` to see when a new volume is on screen."""

    def __init__(self, scene) -> None:
        self.volume_size = None
        self.frame_size = None          # cube size of the volume in the last finished render
        self.frame_time = 0.0
        set_volume, render = scene.set_volume, scene.render

        def _set_volume(votes, grid, **kw):
            self.volume_size = None if grid is None else float(grid.cell_size)
            return set_volume(votes, grid, **kw)

        def _render():
            render()
            self.frame_size, self.frame_time = self.volume_size, time.perf_counter()

        scene.set_volume, scene.render = _set_volume, _render


def wait(app, until, timeout=120.0) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        app.processEvents()
        if until():
            return True
        time.sleep(0.002)
    return False


def bench(app, path: Path, moves: int) -> None:
    from app.main_window import create_window

    win = create_window()
    clock = FrameClock(win.scene)
    win.show()
    state = win.state
    t0 = time.perf_counter()
    win.controller.open(path)
    if not wait(app, lambda: clock.frame_size is not None and state.peaks):
        print(f"{path.name}: no first frame within 120 s ({state.error})")
        return
    first = clock.frame_time - t0
    mesh = state.mesh
    lo, hi = state.cell_size_range
    sizes = [state.cell_size * f for f in (0.8, 1.25, 0.65, 1.5, 0.9, 1.1)][:moves]
    times = []
    for s in sizes:
        s = min(max(s, lo), hi)
        wait(app, lambda: not state.busy, timeout=60)
        t = time.perf_counter()
        state.cell_size = s
        target = float(win.controller.grid_for(s).cell_size)
        if not wait(app, lambda: clock.frame_size is not None and abs(clock.frame_size - target) <= 1e-12 * target
                    and clock.frame_time > t):
            print(f"  s = {s:.4g}: no frame within 120 s ({state.error})")
            continue
        times.append((clock.frame_time - t, "x".join(map(str, state.grid_shape))))
    print(f"{path.name}: {mesh.n_faces:,} faces; open to first frame {first:.2f} s; slider release to "
          f"redrawn frame: " + ", ".join(f"{dt:.3f} s ({shape})" for dt, shape in times), flush=True)
    if times:
        print(f"  median {sorted(t for t, _ in times)[len(times) // 2]:.3f} s, worst {max(t for t, _ in times):.3f} s")
    win.controller.shutdown()
    win.close()
    app.processEvents()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", type=Path)
    ap.add_argument("--moves", type=int, default=5)
    ap.add_argument("--faces", type=int, nargs="*", default=[500_000, 1_000_000])
    args = ap.parse_args()
    xvfb = ensure_display()
    try:
        t0 = time.perf_counter()
        from PySide6.QtWidgets import QApplication

        app = QApplication.instance() or QApplication([])
        from app.main_window import create_window

        win = create_window()               # start-up: imports, window, demo, first frame
        clock = FrameClock(win.scene)
        win.show()
        from app import demo

        win.controller.open(demo.demo_path())
        wait(app, lambda: clock.frame_size is not None and win.state.peaks)
        print(f"start-up to the first frame of the demo (in-process, imports included): "
              f"{clock.frame_time - t0:.2f} s", flush=True)
        win.controller.shutdown()
        win.close()
        meshes = list(args.meshes)
        with tempfile.TemporaryDirectory() as tmp:
            if not meshes:
                meshes = [demo.demo_path()] + ([COW] if COW.is_file() else [])
                import trimesh

                from houghcore import synthetic

                for n in args.faces:
                    sc = synthetic.scan(n)
                    p = Path(tmp) / f"scan_{n}.ply"
                    trimesh.Trimesh(sc.vertices, sc.faces, process=False).export(p, file_type="ply", encoding="binary")
                    meshes.append(p)
            for path in meshes:
                bench(app, Path(path), args.moves)
    finally:
        if xvfb is not None:
            xvfb.terminate()


if __name__ == "__main__":
    main()

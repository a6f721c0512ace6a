"""Scale: time and peak memory of the whole pipeline on scan-sized meshes.

Run ``python benchmarks/bench_scale.py`` (``--faces 100000 1000000 3000000`` by default).
For each size it writes :func:`houghcore.synthetic.scan` (a bumpy terrain, a noisy UV
sphere of radius 1.5 at (0, 0, 2.5), a box) as a binary PLY, then:

1. runs ``python -m houghcore detect MESH --json`` with the default settings (every sphere
   scale, the default budget) and, beside it in the same run,
   ``python -m houghcore accumulate MESH --resolution 128``, each as a fresh process
   (Python start, imports and the cached JIT included), and prints their wall time and peak
   resident memory (``ru_maxrss`` of that child alone, from ``os.wait4``), the best of
   ``--repeat`` runs, and whether detect found the sphere;
2. times each stage in one warm process: load, normals, vote (res 128), peaks, sphere fit,
   and the whole engine run, with its peak traced Python memory (``tracemalloc``).

Goal (issue 8): a 1 M-face scan, ``detect`` with default settings, whole process, under 3 s
on a quiet 2-core machine. The vote grid itself is 4 bytes a cube: 128^3 is 8 MiB.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

from houghcore import synthetic as synthetic

TRUTH_CENTER, TRUTH_RADIUS = np.array([0.0, 0.0, 2.5]), 1.5


def write_scan(n_faces: int, folder: Path) -> Path:
    import trimesh

    scene = synthetic.scan(n_faces)
    path = folder / f"scan_{n_faces}.ply"
    trimesh.Trimesh(scene.vertices, scene.faces, process=False).export(path, file_type="ply", encoding="binary")
    return path


def run_child(args: list[str]) -> tuple[float, int, str]:
    """Wall seconds, peak RSS bytes and stdout of one fresh child process."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as out:
        proc = subprocess.Popen(args, stdout=out, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} exited {proc.returncode}")
    return wall, usage.ru_maxrss * 1024, text


def whole_process(path: Path, resolution: int, repeat: int) -> None:
    cmd = [sys.executable, "-m", "houghcore", "detect", str(path), "--json"]
    runs = [run_child(cmd) for _ in range(repeat)]
    wall, rss, text = min(runs, key=lambda r: r[0])
    spheres = json.loads(text)["spheres"]
    found = "none"
    if spheres:
        s = min(spheres, key=lambda s: np.linalg.norm(np.array(s["center"]) - TRUTH_CENTER))
        err_c = np.linalg.norm(np.array(s["center"]) - TRUTH_CENTER) / TRUTH_RADIUS
        found = (
            f"{len(spheres)} sphere(s); nearest r {s['radius']:.4f} (centre off {100 * err_c:.2f} % of r), "
            f"{len(s['faces']):,} faces"
        )
    print(
        f"  detect (defaults), whole process: {wall:6.2f} s (best of {repeat}: "
        f"{', '.join(f'{r[0]:.2f}' for r in runs)}), peak RSS {rss / 2**20:7.1f} MiB; {found}",
        flush=True,
    )
    with tempfile.TemporaryDirectory() as tmp:
        acc = [
            sys.executable,
            "-m",
            "houghcore",
            "accumulate",
            str(path),
            "--resolution",
            str(resolution),
            "-o",
            str(Path(tmp) / "votes.npy"),
        ]
        runs = [run_child(acc) for _ in range(repeat)]
    wall, rss, _ = min(runs, key=lambda r: r[0])
    print(
        f"  accumulate --resolution {resolution}, whole process: {wall:6.2f} s (best of {repeat}: "
        f"{', '.join(f'{r[0]:.2f}' for r in runs)}), peak RSS {rss / 2**20:7.1f} MiB",
        flush=True,
    )


def stages(path: Path, resolution: int) -> None:
    from houghcore.detectors.engine import run
    from houghcore.detectors.sphere import fit_sphere_at_peak
    from houghcore.io.load import load_mesh
    from houghcore.parameters import Parameters, make_grid
    from houghcore.pipeline import accumulate
    from houghcore.vote.normals import face_frames
    from houghcore.vote.peaks import find_peaks

    params = Parameters(resolution=resolution)
    t = [time.perf_counter()]
    mesh = load_mesh(path)
    t.append(time.perf_counter())
    frames = face_frames(mesh.vertices, mesh.faces)
    t.append(time.perf_counter())
    grid = make_grid(mesh.bounds, params)
    votes = accumulate(frames, grid)
    t.append(time.perf_counter())
    peaks = find_peaks(votes, grid, min_distance=params.min_distance, num_peaks=params.peaks_per_sphere)
    t.append(time.perf_counter())
    for cell, v in zip(peaks.cells, peaks.votes):
        fit_sphere_at_peak(mesh.vertices, mesh.faces, frames, grid, cell, votes=v, options=params.sphere)
    t.append(time.perf_counter())
    names = ("load", "normals", "vote", "peaks", f"fit {len(peaks)} peaks")
    print("  stages (warm): " + ", ".join(f"{n} {b - a:.3f} s" for n, a, b in zip(names, t, t[1:])), flush=True)
    tracemalloc.start()
    t0 = time.perf_counter()
    res = run(mesh, Parameters(), frames=frames)
    wall = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(
        f"  engine run, defaults (warm, normals given, traced): {wall:.3f} s, {len(res.primitives)} "
        f"primitive(s); traced peak {peak / 2**20:.1f} MiB "
        f"(mesh arrays {(mesh.vertices.nbytes + mesh.faces.nbytes) / 2**20:.1f} MiB)",
        flush=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, nargs="+", default=[100_000, 1_000_000, 3_000_000])
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import numba

    print(
        f"{os.cpu_count()} CPUs, numba {numba.__version__} with {numba.get_num_threads()} threads, "
        f"resolution {args.resolution}",
        flush=True,
    )
    # compile (or load from cache) the kernels once so the first row is not the JIT's
    run_child([sys.executable, "-m", "houghcore", "detect", str(REPO / "resources" / "demo.obj")])
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.faces:
            t0 = time.perf_counter()
            path = write_scan(n, Path(tmp))
            print(
                f"scan of {n:,} faces: {path.stat().st_size / 2**20:.1f} MiB binary PLY "
                f"(generated in {time.perf_counter() - t0:.1f} s)",
                flush=True,
            )
            whole_process(path, args.resolution, args.repeat)
            stages(path, args.resolution)
            path.unlink()


if __name__ == "__main__":
    main()

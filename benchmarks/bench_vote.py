"""Throughput of the voting kernel, and the wall time of a whole load-normals-vote process.

Run ``python benchmarks/bench_vote.py`` (``make bench``). Prints one row per mesh, grid and
thread count: faces, grid, threads, total votes, seconds (best of 3 after a warm-up),
million votes per second, and per core. The last line times a fresh ``python -c`` that
imports the accumulator, loads an 850 k-face binary PLY, computes normals and centroids and
votes at resolution 128 (Python start, imports and the cached JIT included).

Goals: >= 200 M votes/s per core; the whole 850 k-face process < 2 s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

import numba
import trimesh

from houghcore.vote.dense import vote, warmup
from houghcore.vote.grid import VoxelGrid


def lines_of(vertices, faces):
    """Face centroids and normals, with houghcore.vote.normals when it exists."""
    try:
        from houghcore.vote.normals import face_frames
    except ImportError:
        tri = vertices[faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        return tri.mean(axis=1), n, np.linalg.norm(n, axis=1) > 0
    fr = face_frames(vertices, faces)
    return fr.centroids, fr.normals, fr.valid


def jittered(mesh, rng, amount=0.2):
    """The mesh with vertices moved by ``amount`` mean edge lengths: realistic, not radial."""
    sigma = amount * mesh.edges_unique_length.mean()
    return mesh.vertices + rng.normal(scale=sigma, size=mesh.vertices.shape), mesh.faces


def best_of(f, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


PROCESS = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from houghcore.vote.dense import vote
from houghcore.vote.grid import VoxelGrid
t1 = time.perf_counter()
try:
    from houghcore.io.load import load_mesh
    m = load_mesh(sys.argv[1]); v, f = m.vertices, m.faces
except ImportError:
    import trimesh
    m = trimesh.load(sys.argv[1], process=False); v, f = np.asarray(m.vertices), np.asarray(m.faces)
t2 = time.perf_counter()
try:
    from houghcore.vote.normals import face_frames
    fr = face_frames(v, f); c, n, ok = fr.centroids, fr.normals, fr.valid
except ImportError:
    tri = v[f]; c = tri.mean(axis=1); n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ok = np.linalg.norm(n, axis=1) > 0
t3 = time.perf_counter()
grid = VoxelGrid.from_resolution(np.stack([v.min(0), v.max(0)]), 128)
votes = vote(c, n, grid, mask=ok)
t4 = time.perf_counter()
print(json.dumps({"faces": len(f), "votes": int(votes.sum()), "import": t1 - t0, "load": t2 - t1,
                  "normals": t3 - t2, "vote": t4 - t3}))
"""


def whole_process(n_faces_target=850_000, repeats=3):
    """Wall time of a fresh interpreter doing load -> normals -> vote on an 850 k-face PLY."""
    side = int(round(np.sqrt(n_faces_target / 4)))  # a UV sphere has about 4 side^2 faces
    mesh = trimesh.creation.uv_sphere(radius=1.0, count=[side, side])
    v, f = jittered(mesh, np.random.default_rng(1), 0.1)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sphere.ply"
        trimesh.Trimesh(v, f, process=False).export(path, encoding="binary")
        runs = []
        for _ in range(repeats):
            t = time.perf_counter()
            res = subprocess.run(
                [sys.executable, "-c", PROCESS, str(path)], env=env, check=True, capture_output=True, text=True
            )
            wall = time.perf_counter() - t
            runs.append((wall, json.loads(res.stdout.strip().splitlines()[-1])))
    return min(runs, key=lambda r: r[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--subdivisions",
        type=int,
        nargs="+",
        default=[5, 6, 7, 8],
        help="icosphere subdivisions (5: 20 k faces ... 8: 1.3 M faces)",
    )
    ap.add_argument("--resolutions", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument(
        "--threads",
        type=int,
        nargs="+",
        default=None,
        help="thread counts (default 1 and 2, capped at the cores numba sees)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per row; the best counts")
    args = ap.parse_args(argv)
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = args.threads or sorted({1, min(2, max_threads)})
    t = time.perf_counter()
    warmup()
    print(
        f"warm-up (JIT compile or cache load): {time.perf_counter() - t:.2f} s; "
        f"numba {numba.__version__}, threading layer {numba.threading_layer()}, "
        f"{max_threads} threads available"
    )
    rng = np.random.default_rng(0)
    header = f"{'faces':>9} {'grid':>5} {'threads':>7} {'votes':>12} {'seconds':>8} {'Mvotes/s':>9} {'per core':>9}"
    print(header)
    print("-" * len(header))
    for sub in args.subdivisions:
        v, f = jittered(trimesh.creation.icosphere(subdivisions=sub), rng)
        c, n, ok = lines_of(v, f)
        bounds = np.stack([v.min(axis=0), v.max(axis=0)])
        for res in args.resolutions:
            grid = VoxelGrid.from_resolution(bounds, res)
            for th in threads:
                numba.set_num_threads(th)
                vote(c, n, grid, mask=ok)  # warm caches and pages
                sec, votes = best_of(lambda: vote(c, n, grid, mask=ok), args.repeats)
                total = int(votes.sum())
                rate = total / sec / 1e6
                print(
                    f"{len(f):>9} {res:>5} {th:>7} {total:>12} {sec:>8.3f} {rate:>9.0f} {rate / th:>9.0f}", flush=True
                )
    numba.set_num_threads(max_threads)
    wall, parts = whole_process(repeats=args.repeats)
    print(
        f"whole process, {parts['faces']} faces, grid 128, {max_threads} threads: {wall:.2f} s wall "
        f"(Python start + imports {parts['import']:.2f} s incl. numba, load {parts['load']:.2f} s, "
        f"normals {parts['normals']:.2f} s, vote {parts['vote']:.2f} s incl. cached JIT load; "
        f"{parts['votes']} votes)"
    )


if __name__ == "__main__":
    main()

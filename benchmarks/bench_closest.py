"""Nearest-triangle queries per second (houghcore.closest), single thread, on what
``hausdorff_bounds`` asks of it (issue 16): each mesh against a quadric decimation of it at a
quarter of its OBJ bytes, both ways, at the centroids of its triangles and of their first two
midpoint subdivisions (the branch and bound's first steps).

Run ``NUMBA_NUM_THREADS=1 python benchmarks/bench_closest.py [--only NAMES] [--repeat N]``
(the thread count is forced to 1 when unset). ``--save FILE`` writes every distance and face
found, ``--compare FILE`` checks them against such a file bit for bit: run one checkout with
``--save`` and another with ``--compare`` to see that a change of the search left every
figure as it was. Prints, per mesh and direction, the queries, the triangles and the best
of ``--repeat`` rates (CPU seconds of the calling thread). Benchmarks print figures; they are
not tests.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

from houghcore.assess.baseline import decimate_to_bytes
from houghcore.closest import build_triangles, nearest_faces, within_distance
from houghcore.io.load import load_mesh

SHARED = REPO.parent / "shared" / "models"
MESHES = ["cad/1002_tray_bottom.STL", "cad/angle_block.STL", "cad/plate_holes.STL", "cow.obj"]


def _centroids(v, f, levels: int = 2):
    """Centroids of the triangles and of ``levels`` midpoint subdivisions (converged._peak's)."""
    live, out = v[f], []
    for level in range(levels + 1):
        out.append(live.mean(axis=1))
        if level < levels:
            m = (live + np.roll(live, -1, axis=1)) / 2
            live = np.concatenate(
                [
                    np.stack([live[:, 0], m[:, 0], m[:, 2]], 1),
                    np.stack([m[:, 0], live[:, 1], m[:, 1]], 1),
                    np.stack([m[:, 2], m[:, 1], live[:, 2]], 1),
                    m,
                ]
            )
    return np.concatenate(out)


def _rate(f, n: int, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.process_time()
        out = f()
        best = min(best, time.process_time() - t)
    return n / best, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="file names (or stems) to run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--save", type=Path)
    ap.add_argument("--compare", type=Path)
    args = ap.parse_args(argv)
    names = [n for n in MESHES if not args.only or Path(n).name in args.only or Path(n).stem in args.only]
    found: dict[str, np.ndarray] = {}
    print(f"{'mesh':<22} {'direction':<18} {'queries':>8} {'faces':>7} {'queries/s':>11} {'within/s':>10}")
    for name in names:
        path = SHARED / name
        if not path.exists():
            continue
        mesh = load_mesh(path)
        v0, f0 = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
        dec = decimate_to_bytes(mesh, max(1, len(f0) * 40 // 4))
        v1, f1 = np.asarray(dec.vertices, float), np.asarray(dec.faces, np.int64)
        ways = (("original->decim", (v0, f0), (v1, f1)), ("decim->original", (v1, f1), (v0, f0)))
        for label, (sv, sf), (tv, tf) in ways:
            q = _centroids(sv, sf)
            tri = build_triangles(tv, tf)
            nearest_faces(tri, q[:10])  # the JIT cache
            rate, (d, face) = _rate(lambda: nearest_faces(tri, q), len(q), args.repeat)
            bound = float(np.quantile(d, 0.999))
            wrate, _ = _rate(lambda: within_distance(tri, q, bound), len(q), args.repeat)
            print(f"{path.name:<22} {label:<18} {len(q):>8} {len(tf):>7} {rate:>11,.0f} {wrate:>10,.0f}")
            found[f"{name}:{label}:d"], found[f"{name}:{label}:face"] = d, face
    if args.save:
        np.savez(args.save, **found)
    if args.compare:
        old = np.load(args.compare)
        same = all(np.array_equal(old[k], found[k]) and old[k].dtype == found[k].dtype for k in found)
        print("bit-identical to", args.compare, "" if same else "-- NO: DIFFERENT")
        return 0 if same else 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

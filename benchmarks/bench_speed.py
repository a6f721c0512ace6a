"""The whole run against the fastest peer (issue 19): ``houghcore simplify --kinds all`` and
CGAL's Efficient RANSAC, each a fresh process on the same file, side by side.

Run ``python benchmarks/bench_speed.py`` (``--repeat`` runs of each, the best kept, default 3;
``--only`` file names). The shared meshes run at the default budget, the CAD parts at
``--max-error 0.001``. Ours is the command line as a user runs it: start-up, the JIT cache,
reading, the detection and writing the file. CGAL's process (this script with ``--peer``)
reads the file with houghcore's reader (no numba, no scipy), builds its point set from the face
centroids and normals, and runs Efficient RANSAC with all five kinds and
``benchmarks/bench_cad.py``'s settings (epsilon the budget in mesh units, cluster epsilon ten
times that, normal threshold 0.9, probability 0.01, at least 20 points or a thousandth); its
time includes its own start-up. Printed per file: the faces, both wall times, their ratio,
and both CPU times (all threads: the steadier figure on a shared machine). Benchmarks print
figures; they are not tests.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _shared import SHARED, last_error, shared_inputs, timed

ORGANIC = ["sphere.obj", "cow.obj", "spot.obj", "penguin.obj", "human_man.obj"]
DEFAULT_BUDGET = 0.005  # houghcore.parameters.DEFAULT_MAX_ERROR, without importing it here
CAD_BUDGET = 0.001


def peer(path: Path, budget: float) -> int:
    """CGAL's run on ``path``: the point set of the face centroids and normals, all five kinds
    (:func:`bench_cad.efficient_ransac`)."""
    import numpy as np
    from bench_cad import efficient_ransac

    from houghcore.io.load import load_mesh

    mesh = load_mesh(path)
    v, f = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=1)
    ok = length > 0
    shapes, _, _ = efficient_ransac(((a + b + c) / 3)[ok], n[ok] / length[ok, None], budget * float(mesh.diagonal))
    print(len(shapes))
    return 0


def _timed(cmd: list[str]) -> tuple[float, float]:
    took, cpu, done = timed(cmd)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd[:4])}: {last_error(done)}")
    return took, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--peer", type=Path, help=argparse.SUPPRESS)  # the CGAL process's own call
    ap.add_argument("--budget", type=float, default=DEFAULT_BUDGET, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peer is not None:
        sys.exit(peer(args.peer, args.budget))
    try:
        import CGAL  # noqa: F401
    except ImportError:
        print("the cgal bindings are not installed (pip install .[bench]): nothing to compare")
        return
    files = shared_inputs(ORGANIC, DEFAULT_BUDGET, CAD_BUDGET, args.only)
    if not files:
        print(f"no input: {SHARED} is absent")
        return
    from houghcore.io.load import load_mesh

    print("| file | F | budget | ours s | CGAL s | ratio | ours CPU s | CGAL CPU s | CPU ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for path, budget in files:
            ours_cmd = [sys.executable, "-m", "houghcore", "simplify", str(path), "-o", str(Path(tmp) / "out.obj")]
            ours_cmd += ["--kinds", "all", "--max-error", str(budget)]
            peer_cmd = [sys.executable, str(Path(__file__).resolve()), "--peer", str(path), "--budget", str(budget)]
            ours, theirs = [], []
            for _ in range(args.repeat):  # alternating, so that load on the machine hits both alike
                ours.append(_timed(ours_cmd))
                theirs.append(_timed(peer_cmd))
            w0, w1 = min(w for w, _ in ours), min(w for w, _ in theirs)  # the best wall and the best CPU
            c0, c1 = min(c for _, c in ours), min(c for _, c in theirs)
            print(
                f"| {path.name} | {load_mesh(path).n_faces:,} | {100 * budget:g} % | {w0:.2f} | {w1:.2f} | "
                f"{w0 / w1:.1f} | {c0:.2f} | {c1:.2f} | {c0 / c1:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

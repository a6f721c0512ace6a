"""Scale on machined parts: the engine on the CAD parts refined to about ``--faces`` faces.

Run ``python benchmarks/bench_cad_scale.py`` (``--faces`` default 100000, ``--models DIR``
default ``../shared/models/cad``, ``--budget`` default 0.001 of the diagonal, ``--repeat``
default 1, ``--only`` part names, ``--objective`` bytes and/or coverage, both by default).

Each part is welded (:func:`houghcore.io.load.weld_by_position`) and refined by conforming
edge splits (:func:`refine`): every edge longer than a length ``L`` is split at its
midpoint, each face into 2, 3 or 4 by how many of its edges were split, again until no edge
is longer than ``L``; ``L`` is bisected until the face count is within 5 % of ``--faces``.
The surface is the part's own (every new vertex lies on an old face), there are no
T-junctions, and the long thin triangles of a CAD export become many smaller ones, as a
finer export would. A part already larger than ``--faces`` is used as it is.

For every part and objective it prints the faces, the wall time (``time.perf_counter``)
and the CPU time of this process (``time.process_time``; the machine may be shared, so the
CPU time is the steadier figure) of ``houghcore.detectors.engine.run`` with every kind, the share of
faces replaced by primitives and the primitives by kind. The JIT is compiled on the smallest
part first. Goal (CAD issue): a 100 k-face machined part in under 10 s.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

from bench_cad import cad_parts  # the same parts bench_cad.py measures (this folder is on sys.path)

KINDS = ("plane", "cylinder", "sphere", "cone", "torus")


def _split_once(v: np.ndarray, f: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """One pass: every edge longer than ``limit`` split at its midpoint (conforming)."""
    e = np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1).reshape(-1, 2)  # (3m, 2)
    key = np.sort(e, axis=1)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    long_ = np.linalg.norm(v[uniq[:, 0]] - v[uniq[:, 1]], axis=1) > limit
    if not long_.any():
        return v, f, False
    mid_id = np.full(len(uniq), -1, np.int64)
    mid_id[long_] = len(v) + np.arange(int(long_.sum()))
    v = np.concatenate([v, 0.5 * (v[uniq[long_, 0]] + v[uniq[long_, 1]])])
    m = mid_id[inv].reshape(-1, 3)  # midpoint of edge k (v[k] -> v[k+1]) or -1
    s = m >= 0
    n = s.sum(axis=1)
    out = [f[n == 0]]
    # one split: rotate so the split edge is edge 0 (a b), then (a, m, c), (m, b, c)
    for r in range(3):
        sel = (n == 1) & s[:, r]
        if sel.any():
            a, b, c = f[sel, r], f[sel, (r + 1) % 3], f[sel, (r + 2) % 3]
            mm = m[sel, r]
            out += [np.stack([a, mm, c], 1), np.stack([mm, b, c], 1)]
    # two splits: rotate so the edge left whole is edge 2 (c a): (mab, b, mbc), (a, mab, mbc), (a, mbc, c)
    for r in range(3):
        sel = (n == 2) & ~s[:, (r + 2) % 3]
        if sel.any():
            a, b, c = f[sel, r], f[sel, (r + 1) % 3], f[sel, (r + 2) % 3]
            mab, mbc = m[sel, r], m[sel, (r + 1) % 3]
            out += [np.stack([mab, b, mbc], 1), np.stack([a, mab, mbc], 1), np.stack([a, mbc, c], 1)]
    sel = n == 3
    if sel.any():
        a, b, c = f[sel, 0], f[sel, 1], f[sel, 2]
        mab, mbc, mca = m[sel, 0], m[sel, 1], m[sel, 2]
        out += [
            np.stack([a, mab, mca], 1),
            np.stack([mab, b, mbc], 1),
            np.stack([mca, mbc, c], 1),
            np.stack([mab, mbc, mca], 1),
        ]
    return v, np.concatenate(out).astype(np.int64), True


def split_to(v: np.ndarray, f: np.ndarray, limit: float, cap: int) -> tuple[np.ndarray, np.ndarray]:
    """Split until no edge is longer than ``limit`` (or the faces exceed ``cap``)."""
    more = True
    while more and len(f) <= cap:
        v, f, more = _split_once(v, f, limit)
    return v, f


def refine(vertices, faces, target: int, tol: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices, faces)`` refined by conforming edge splits to ``target`` faces (within ``tol``)."""
    v, f = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    if len(f) >= target:
        return v, f
    edges = np.linalg.norm(v[f] - v[np.roll(f, -1, axis=1)], axis=2)
    hi, lo = float(edges.max()), float(edges.max()) / 1e4
    best = (v, f)
    for _ in range(40):
        mid = np.sqrt(hi * lo)
        vv, ff = split_to(v, f, mid, int(2 * target))
        if abs(len(ff) - target) <= tol * target:
            return vv, ff
        if len(ff) > target:
            lo = mid
        else:
            hi = mid
            best = (vv, ff)
    return best


def refined_mesh(mesh, target: int):
    """The part welded and refined to about ``target`` faces, as a :class:`houghcore.io.load.Mesh`."""
    from houghcore.io.load import WELD_TOLERANCE, from_arrays, weld_by_position

    index, verts = weld_by_position(mesh.vertices, WELD_TOLERANCE * mesh.diagonal)
    faces = np.asarray(index, np.int64)[np.asarray(mesh.faces)]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    v, f = refine(verts, faces[keep], target)
    return from_arrays(v, f, path=mesh.path, number_format=mesh.number_format)


def _kinds(count: Counter) -> str:
    return " ".join(f"{k} {count[k]}" for k in KINDS if count.get(k)) or "none"


def measure(mesh, budget: float, objective: str) -> tuple:
    from houghcore.detectors.engine import run
    from houghcore.parameters import Parameters, all_kinds

    w0, c0 = time.perf_counter(), time.process_time()
    res = run(mesh, Parameters(kinds=all_kinds(), max_error=budget, objective=objective))
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    replaced = len(np.unique(np.concatenate([np.asarray(p.faces) for p in res.primitives]))) if res.primitives else 0
    return wall, cpu, 100 * replaced / mesh.n_faces, _kinds(Counter(p.kind for p in res.primitives))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", type=Path, default=REPO.parent / "shared" / "models" / "cad")
    ap.add_argument("--faces", type=int, default=100000)
    ap.add_argument("--budget", type=float, default=0.001)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--objective", nargs="*", default=["bytes", "coverage"])
    ap.add_argument("--only", nargs="*", help="part names (file stems) to run")
    args = ap.parse_args()
    meshes = cad_parts(args.models, args.only)
    if not meshes:
        return
    measure(min((m for _, m in meshes), key=lambda m: m.n_faces), args.budget, "bytes")  # compile the JIT
    print(f"Budget {100 * args.budget:g} % of the diagonal, parts refined to about {args.faces:,} faces\n")
    print(
        "| part | F (file → refined) | objective | wall s | CPU s | faces replaced | primitives |\n"
        "|---|---|---|---|---|---|---|"
    )
    for p, mesh in meshes:
        big = refined_mesh(mesh, args.faces)
        for obj in args.objective:
            runs = [measure(big, args.budget, obj) for _ in range(args.repeat)]
            wall = " / ".join(f"{r[0]:.2f}" for r in runs)
            cpu = " / ".join(f"{r[1]:.2f}" for r in runs)
            print(
                f"| {p.stem} | {mesh.n_faces:,} → {big.n_faces:,} | {obj} | {wall} | {cpu} | {runs[-1][2]:.1f} % "
                f"| {runs[-1][3]} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

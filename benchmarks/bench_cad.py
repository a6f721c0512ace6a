"""Coverage on machined parts: the engine beside CGAL's Efficient RANSAC.

Run ``python benchmarks/bench_cad.py`` (``--models DIR``, default ``../shared/models/cad``;
``--budget`` default 0.001, a fraction of the bounding-box diagonal). On each part in the
folder (it skips cleanly when the folder is absent) it prints two rows:

- **ours** (two rows, the objectives ``bytes`` and ``coverage``):
  ``houghcore.detectors.engine.run(mesh, Parameters(kinds=all_kinds(), max_error=budget, objective=...))``;
  the share of faces replaced by primitives, the primitives by kind, the bytes of the
  simplified OBJ against the welded input written as OBJ (:func:`houghcore.pipeline.table_row`),
  the decoded model (the simplified OBJ written, read back and rebuilt by
  :mod:`houghcore.model.decode`, what a reader of the file gets) against the input: its
  Hausdorff distance (:func:`houghcore.assess.error.compare_meshes`, % of the diagonal) and its
  area change; and the time of the run (warm: the JIT is compiled on a first part first).
- **CGAL**: Efficient RANSAC (Schnabel et al.) through the ``cgal`` Python bindings (the
  optional extra ``bench``), every kind it has (plane, sphere, cylinder, cone, torus), at
  ``epsilon = budget * diagonal``, on the face centroids with their normals plus
  ``--samples`` area-uniform points with the normals of their faces. Shown: the shapes by
  kind, the share of faces whose centroid is an inlier of some shape and the time. It only
  labels points, so it writes no model: no bytes and no Hausdorff error. Without the
  bindings the row says so.

With ``--machined`` it also measures the machined parts :mod:`houghcore.synthetic` makes by
mesh booleans (:func:`machined_parts`), parts no file of ``../shared`` holds.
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

KINDS = ("plane", "cylinder", "sphere", "cone", "torus")
SUFFIXES = (".stl", ".obj", ".ply", ".off")


def _kinds(count: Counter) -> str:
    return " ".join(f"{k} {count[k]}" for k in KINDS if count.get(k)) or "none"


def ours(mesh, budget: float, objective: str = "bytes") -> tuple:
    import trimesh

    from houghcore.assess.error import compare_meshes
    from houghcore.detectors.engine import run
    from houghcore.io.decoded import decoded_model
    from houghcore.parameters import Parameters, all_kinds
    from houghcore.pipeline import simplify, table_row

    t0 = time.perf_counter()
    res = run(mesh, Parameters(kinds=all_kinds(), max_error=budget, objective=objective))
    took = time.perf_counter() - t0
    simp = simplify(mesh, res.primitives, budget=res.budget)
    row = table_row(mesh, simp)
    dv, df = decoded_model(mesh, simp)  # the file a reader gets, decoded
    err = compare_meshes(mesh, dv, df, rng=0).relative["hausdorff"]
    area = (
        trimesh.Trimesh(dv, df, process=False).area / trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).area - 1
    )
    replaced = len(np.unique(np.concatenate([np.asarray(p.faces) for p in res.primitives]))) if res.primitives else 0
    count = Counter(p.kind for p in res.primitives)
    return (
        f"{100 * replaced / mesh.n_faces:.1f} %",
        _kinds(count),
        f"{row.before.bytes:,} → {row.after.bytes:,} ({row.decrease('bytes'):.1f} %)",
        f"{100 * err:.3f} %, area {100 * area:+.2f} %",
        f"{took:.2f} s",
    )


def _samples(mesh, n: int, seed: int = 0):
    """Face centroids with their normals, then ``n`` area-uniform points with their faces' normals."""
    from houghcore.vote.normals import face_frames

    v, f = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    fr = face_frames(v, f)
    ok = fr.valid
    tri = v[f]
    p = fr.areas / fr.areas.sum()
    rng = np.random.default_rng(seed)
    fi = rng.choice(len(f), size=n, p=p)
    a, b = rng.random((2, n))
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    q = tri[fi, 0] + a[:, None] * (tri[fi, 1] - tri[fi, 0]) + b[:, None] * (tri[fi, 2] - tri[fi, 0])
    pts = np.concatenate([fr.centroids[ok], q])
    nrm = np.concatenate([fr.normals[ok], fr.normals[fi]])
    return pts, nrm, np.flatnonzero(ok)


def efficient_ransac(pts, nrm, eps: float, *, labels: bool = True):
    """CGAL's Efficient RANSAC with this benchmark's settings (all five kinds, ``epsilon``
    ``eps`` in mesh units, cluster epsilon ten times that, normal threshold 0.9, probability
    0.01, at least 20 points or a thousandth) on points ``pts`` with normals ``nrm``:
    ``(shapes, labels, seconds)``, the shapes' descriptions, each point's shape (-1: none) in
    the order given (None without ``labels``), and the time of the detection itself."""
    from CGAL.CGAL_Kernel import Point_3, Vector_3
    from CGAL.CGAL_Point_set_3 import Point_set_3
    from CGAL.CGAL_Shape_detection import efficient_RANSAC

    ps = Point_set_3()
    ps.add_normal_map()
    for p, n in zip(np.asarray(pts).tolist(), np.asarray(nrm).tolist()):
        ps.insert(Point_3(*p), Vector_3(*n))
    # Efficient RANSAC permutes the point set's indices (its shapes' inliers end up together):
    # each point carries the place it was inserted at, to read the labels back in that order
    origin = ps.add_int_map("origin") if labels else None
    if origin is not None:
        for k, i in enumerate(ps.indices()):
            origin.set(i, k)
    label = ps.add_int_map("shape")
    t0 = time.perf_counter()
    shapes = efficient_RANSAC(
        ps,
        label,
        min_points=max(20, len(pts) // 1000),
        epsilon=eps,
        cluster_epsilon=10 * eps,
        normal_threshold=0.9,
        probability=0.01,
        planes=True,
        cones=True,
        cylinders=True,
        spheres=True,
        tori=True,
    )
    took = time.perf_counter() - t0
    if origin is None:
        return list(shapes), None, took
    lab = np.full(len(pts), -1, np.int64)
    for i in ps.indices():
        lab[origin.get(i)] = label.get(i)
    return list(shapes), lab, took


def cgal_shapes(mesh, budget: float, samples: int):
    """CGAL's Efficient RANSAC (:func:`efficient_ransac`) on ``mesh``'s samples
    (:func:`_samples`): ``(shapes, labels, faces, seconds)``, the shapes' descriptions, each
    sample's shape (-1: none) in the order of the samples, the faces whose centroids are the
    first samples, and the time; None without the bindings."""
    try:
        import CGAL  # noqa: F401
    except ImportError:
        return None
    pts, nrm, faces = _samples(mesh, samples)
    shapes, lab, took = efficient_ransac(pts, nrm, budget * float(mesh.diagonal))
    return shapes, lab, faces, took


def cgal(mesh, budget: float, samples: int) -> tuple:
    found = cgal_shapes(mesh, budget, samples)
    if found is None:
        return ("-", "cgal bindings not installed (pip install .[bench])", "-", "-", "-")
    shapes, lab, faces, took = found
    inlier = lab[: len(faces)] >= 0
    count = Counter(s.split()[1] for s in shapes)
    return (f"{100 * inlier.sum() / mesh.n_faces:.1f} %", _kinds(count), "-", "-", f"{took:.2f} s")


def cad_parts(models: Path, only=None) -> list:
    """``[(path, mesh)]`` of the parts in ``models`` (the file stems in ``only``, when given);
    empty, with a line saying so, when there are none (``../shared`` absent)."""
    from houghcore.io.load import load_mesh

    paths = sorted(p for p in models.glob("*") if p.suffix.lower() in SUFFIXES) if models.is_dir() else []
    if only:
        paths = [p for p in paths if p.stem in only]
    if not paths:
        print(f"no CAD parts at {models}: nothing to measure")
    return [(p, load_mesh(p)) for p in paths]


def machined_parts(only=None) -> list:
    """``[(name, mesh)]`` of the machined parts :mod:`houghcore.synthetic` makes by mesh
    booleans (needs manifold3d): a block with 30 holes, a bearing holder, a sensor housing,
    the bearing holder with the creases a boolean of two tessellations of one circle leaves,
    a plate of 24 filleted pockets in rows and one of 20 turned octagonal pockets."""
    from houghcore import synthetic
    from houghcore.io.load import from_arrays

    made = {
        "bored_block": synthetic.bored_block,
        "bearing_holder": synthetic.bearing_holder,
        "sensor_housing": synthetic.sensor_housing,
        "bearing_holder_creases": lambda: synthetic.bearing_holder(creases=True),
        "pocketed_plate": synthetic.pocketed_plate,
        "polygon_pockets": synthetic.polygon_pockets,
    }
    out = []
    for name, build in made.items():
        if not only or name in only:
            part = build().part
            out.append((Path(name), from_arrays(part.vertices, part.faces)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", type=Path, default=REPO.parent / "shared" / "models" / "cad")
    ap.add_argument("--budget", type=float, default=0.001)
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--only", nargs="*", help="part names (file stems) to run")
    ap.add_argument("--machined", action="store_true", help="also the machined parts houghcore.synthetic makes")
    args = ap.parse_args()
    meshes = cad_parts(args.models, args.only) + (machined_parts(args.only) if args.machined else [])
    if not meshes:
        return
    ours(min((m for _, m in meshes), key=lambda m: m.n_faces), args.budget)  # compile the JIT
    print(f"Budget {100 * args.budget:g} % of the diagonal\n")
    print(
        "| part | F | method | faces replaced | primitives | OBJ bytes (welded → simplified) "
        "| decoded: Hausdorff (% diag), area "
        "| time |\n|---|---|---|---|---|---|---|---|"
    )
    for p, mesh in meshes:
        for name, fn in (
            ("ours, bytes", lambda: ours(mesh, args.budget)),
            ("ours, coverage", lambda: ours(mesh, args.budget, "coverage")),
            ("CGAL RANSAC", lambda: cgal(mesh, args.budget, args.samples)),
        ):
            print(f"| {p.stem} | {mesh.n_faces:,} | {name} | " + " | ".join(fn()) + " |", flush=True)


if __name__ == "__main__":
    main()

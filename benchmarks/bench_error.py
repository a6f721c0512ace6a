"""Cost of the geometric error, and the error of primitives against decimation at equal bytes.

Run ``python benchmarks/bench_error.py [--json]``. Prints

1. ``point_to_mesh_distance``: 100 k points against a ~100 k-face jittered icosphere, at
   increasing offsets from the surface (seconds, best of 3 after a warm-up that loads the
   cached JIT);
2. ``hausdorff`` with default samples on each model in ../shared/models with one detected
   sphere (seconds, best of 3), its error, and quadric decimation to the same OBJ bytes with
   its error (``houghcore.assess.baseline.baseline_error``). The bytes compared are geometry only
   (``v``, primitive and ``f`` lines): decimation keeps no texture coordinates, so a model
   with ``vt`` lines (spot) would otherwise give the decimation its whole ``vt`` budget.

Goal: 100 k samples x 100 k faces in a few seconds on the surface.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

import trimesh

from houghcore.assess.baseline import baseline_error
from houghcore.assess.error import hausdorff
from houghcore.assess.sampling import surface_samples
from houghcore.closest import point_to_mesh_distance
from houghcore.detectors.engine import run
from houghcore.io.load import load_mesh
from houghcore.io.objtext import obj_text
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify

MODELS = REPO.parent / "shared" / "models"


def best_of(f, repeats=3):
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def bench_distance(rows):
    ico = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces
    rng = np.random.default_rng(0)
    sigma = 0.2 * ico.edges_unique_length.mean()
    v, f = ico.vertices + rng.normal(scale=sigma, size=ico.vertices.shape), np.asarray(ico.faces)
    v, f = np.concatenate([v, v[:9000] * 1.5]), np.concatenate([f, f[:18000]])  # ~100 k faces
    f = f[np.all(f < len(v), axis=1)]
    pts, _ = surface_samples(v, f, 100_000, rng=1)
    point_to_mesh_distance(pts[:10], v, f)  # JIT from the cache
    for offset in (0.0, 0.01, 0.05, 0.2):
        q = pts + offset * rng.normal(size=pts.shape)
        t, _ = best_of(lambda: point_to_mesh_distance(q, v, f))
        rows.append(
            {
                "bench": "point_to_mesh_distance",
                "points": len(q),
                "faces": len(f),
                "offset": offset,
                "seconds": round(t, 3),
            }
        )
        print(f"point_to_mesh_distance  {len(q):>7,} pts x {len(f):>7,} faces  offset {offset:<5}  {t:6.3f} s")


def bench_models(rows):
    for path in sorted(MODELS.glob("*.obj")):
        mesh = load_mesh(path)
        spheres = run(mesh, Parameters(spheres=1)).primitives
        simp = simplify(mesh, spheres)
        t, rep = best_of(lambda: hausdorff(mesh, simp))
        target = len(
            obj_text(simp.vertices, simp.faces, primitives=simp.primitives, number_format=mesh.number_format).encode()
        )
        tb, base = best_of(lambda: baseline_error(mesh, target), repeats=1)
        row = {
            "model": path.stem,
            "faces": mesh.n_faces,
            "replaced": int(sum(len(s.faces) for s in spheres)),
            "bytes": target,
            "hausdorff_seconds": round(t, 3),
            "n_samples": rep.n_samples,
            "spheres": rep.as_dict(),
            "decimation": base,
            "decimation_seconds": round(tb, 3),
        }
        rows.append(row)
        d = base["error"]
        print(
            f"{path.stem:<10} F={mesh.n_faces:>6,} replaced={row['replaced']:>5,} bytes={target:>8,}  "
            f"hausdorff {t:5.2f} s ({rep.n_samples:,} samples/direction)\n"
            f"    sphere     H={rep.hausdorff:.4g} ({100 * rep.relative['hausdorff']:.3f} % diag)  "
            f"mean={rep.mean:.3g}  rms={rep.rms:.3g}\n"
            f"    decimation H={d['hausdorff']:.4g} ({100 * d['relative']['hausdorff']:.3f} % diag)  "
            f"mean={d['mean']:.3g}  rms={d['rms']:.3g}  ({base['faces']:,} F, {base['bytes']:,} B, {tb:.2f} s)"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="also print all rows as JSON")
    args = ap.parse_args(argv)
    rows = []
    bench_distance(rows)
    if MODELS.is_dir():
        bench_models(rows)
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()

"""Dense against sparse accumulation in :func:`houghcore.detectors.engine.run`: time and peak memory.

Run ``python benchmarks/bench_sparse.py``. Builds a mesh of noisy icospheres in a cube (about 1 M
faces by default, :mod:`houghcore.synthetic`), then runs each case in a fresh Python process and
prints: resolution, grid shape, path (dense or sparse), seconds of ``detect`` (after a warm-up
detect on a tiny mesh, so JIT loading is not counted), the process's peak resident memory
(``resource.getrusage(...).ru_maxrss``), the same for the process that only loads the mesh
and its face frames (the baseline every case pays), and the spheres found.

Sparse cases are forced (a dense grid may fit this machine even at 1024) and run under the
machine's memory budget, or ``--budget-mib``; a 1024^3 int32 grid alone needs 4 GiB.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

from houghcore import synthetic as synthetic

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {repo!r})
import numpy as np
import houghcore.vote.grid as grid_mod
from houghcore import pipeline
from houghcore.io.load import from_arrays
from houghcore.vote.normals import face_frames

case = json.loads(sys.argv[1])
d = np.load(case["mesh"])
mesh = from_arrays(d["vertices"], d["faces"])
frames = face_frames(mesh.vertices, mesh.faces)
tiny = from_arrays(d["vertices"], d["faces"][:2000])           # part of the first sphere: warm-up
if case["path"] == "sparse":
    budget = case["budget"]
    if budget:
        grid_mod.memory_budget = lambda: budget                  # the sparse guard's budget
    import houghcore.vote.votes as votes_mod
    votes_mod.dense_fits = lambda grid, area_weighted=False, **kw: False
out = {{}}
if case["path"] != "baseline":
    from houghcore.detectors.engine import run
    run(tiny, pipeline.Parameters(resolution=64))
    t = time.perf_counter()
    res = run(mesh, pipeline.Parameters(resolution=case["res"], spheres=case["spheres"]), frames=frames)
    votes = res.state.memory["sphere"]["votes"][0][1]
    out = dict(seconds=time.perf_counter() - t, sparse=not isinstance(votes, np.ndarray), shape=list(res.grid.shape),
               spheres=[[*map(float, p.center), float(p.radius), len(p.faces)] for p in res.primitives])
out["maxrss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def scene(counts, subdivisions: int, noise: float, seed: int = 0):
    """``counts`` (nx, ny, nz) unit icospheres about 3 apart in a block, vertices jittered by
    ``noise``; the bounding box is about a cube, so every axis gets the full resolution."""
    nx, ny, nz = counts
    step = 3.0 * (max(counts) - 1) / np.maximum(np.asarray(counts) - 1, 1)
    parts = [
        synthetic.icosphere((step[0] * i, step[1] * j, step[2] * k + 0.1 * ((i + j) % 3)), 1.0, subdivisions)
        for i in range(nx)
        for j in range(ny)
        for k in range(nz)
    ]
    return synthetic.add_noise(synthetic.combine(*parts), noise, seed)


def run(case: dict) -> dict:
    res = subprocess.run(
        [sys.executable, "-c", CHILD.format(repo=str(REPO)), json.dumps(case)], capture_output=True, text=True
    )
    if res.returncode:
        return {"error": (res.stderr.strip().splitlines() or [f"exit code {res.returncode}"])[-1]}
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", type=int, nargs=3, default=(4, 4, 3), help="spheres along x, y, z (4 4 3: 48 spheres)")
    ap.add_argument("--subdivisions", type=int, default=5, help="icosphere subdivisions (5: 20480 faces)")
    ap.add_argument("--noise", type=float, default=0.002)
    ap.add_argument("--spheres", type=int, default=1, help="spheres detect looks for")
    ap.add_argument(
        "--budget-mib",
        type=int,
        default=0,
        help="memory budget of the sparse cases (0: houghcore.vote.grid.memory_budget())",
    )
    args = ap.parse_args(argv)
    sc = scene(args.counts, args.subdivisions, args.noise)
    with tempfile.TemporaryDirectory() as tmp:
        mesh = str(Path(tmp) / "mesh.npz")
        np.savez(mesh, vertices=sc.vertices, faces=sc.faces)
        print(f"mesh: {len(sc.faces):,} faces, {len(sc.parts)} noisy icospheres (noise {args.noise:g})")
        base = run(dict(mesh=mesh, path="baseline"))
        print(f"baseline (load mesh + face frames): peak RSS {base['maxrss_mib']:.0f} MiB")
        print(
            f"{'res':>5} {'grid':>15} {'path':>7} {'seconds':>8} {'peak RSS MiB':>13} {'dense grid MiB':>15}  spheres"
        )
        for res, path in ((256, "dense"), (512, "dense"), (512, "sparse"), (1024, "sparse")):
            r = run(dict(mesh=mesh, path=path, res=res, spheres=args.spheres, budget=args.budget_mib * 2**20))
            if "error" in r:
                print(f"{res:>5} {path}: {r['error']}", flush=True)
                continue
            shape = "x".join(map(str, r["shape"]))
            dense_mib = np.prod(r["shape"]) * 4 / 2**20
            found = "; ".join(f"c=({s[0]:.3f},{s[1]:.3f},{s[2]:.3f}) r={s[3]:.4f} faces={s[4]}" for s in r["spheres"])
            print(
                f"{res:>5} {shape:>15} {'sparse' if r['sparse'] else 'dense':>7} {r['seconds']:>8.2f} "
                f"{r['maxrss_mib']:>13.0f} {dense_mib:>15.0f}  {found}",
                flush=True,
            )


if __name__ == "__main__":
    main()

"""Tessellation invariance (issue 18): does a finer cut of the same surface give the same
primitives?

Run ``python benchmarks/bench_invariance.py`` (``--levels`` midpoint subdivisions, default
``0 1 2``: 1, 4 and 16 times the faces; ``--only`` file names). Each shared mesh (default
budget) and CAD part (``--kinds all --max-error 0.001``) is welded, subdivided by midpoints
(``trimesh.remesh.subdivide``: the same surface, every face cut in four) and detected again.
For each level it prints the faces, the primitives per kind, how many of the unsubdivided
run's primitives come back (a primitive of the same kind whose surface's numbers all agree
within :data:`TOLERANCE`: positions, radii and offsets over the diagonal, axes and normals as
unit vectors, a cone's half-angle in radians; the extent is not compared), the share of the
faces replaced, and the time of the detection (warm). Benchmarks print figures; they are not tests.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _shared import SHARED, shared_inputs

ORGANIC = ["cow.obj", "spot.obj", "penguin.obj", "sphere.obj"]
#: Two primitives are the same when every number agrees to this share of the diagonal (issue 18).
TOLERANCE = 1e-3
KINDS = ("sphere", "cylinder", "plane", "cone", "torus")


def _signature(prim, diagonal: float) -> np.ndarray:
    """A primitive's surface, lengths over the diagonal, without its extent: a sphere's centre
    and radius, a plane's normal and offset, a cylinder's axis line (its point nearest the
    origin) and radius, a cone's apex, axis and half-angle, a torus's centre, axis and radii.
    An axis or normal has its sign made canonical (its largest component positive)."""
    x = np.asarray(prim.numbers(), np.float64)

    def canonical(a):
        return a * np.sign(a[np.argmax(np.abs(a))])

    if prim.kind == "sphere":
        return x / diagonal
    if prim.kind == "plane":
        s = np.sign(x[np.argmax(np.abs(x[:3]))])
        return np.r_[s * x[:3], s * x[3] / diagonal]
    p, a = x[:3], canonical(x[3:6])
    if prim.kind == "cylinder":
        return np.r_[(p - (p @ a) * a) / diagonal, a, x[6] / diagonal]
    if prim.kind == "cone":
        return np.r_[p / diagonal, a, x[6]]
    return np.r_[p / diagonal, a, x[6:8] / diagonal]  # torus


def _found(base, other) -> int:
    """How many of ``base`` (kind, signature) have a match in ``other`` (each used once)."""
    used = np.zeros(len(other), bool)
    n = 0
    for kind, sig in base:
        for j, (k2, s2) in enumerate(other):
            if not used[j] and k2 == kind and len(s2) == len(sig) and np.abs(s2 - sig).max() <= TOLERANCE:
                used[j] = True
                n += 1
                break
    return n


def main() -> None:
    import trimesh

    import houghcore as hc
    from houghcore.io.load import from_arrays
    from houghcore.io.objsize import working_parts

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()
    files = shared_inputs(ORGANIC, {}, {"kinds": "all", "max_error": 1e-3}, args.only)
    if not files:
        print(f"no input: {SHARED} is absent")
        return
    print("| file | x faces | F | " + " | ".join(KINDS) + " | found again | replaced | time |")
    print("|---|---|---|" + "---|" * len(KINDS) + "---|---|---|")
    warm = False
    for path, kw in files:
        v, f = working_parts(hc.load_mesh(path))
        base = None
        for level in sorted(set(args.levels)):
            vv, ff = v, f
            for _ in range(level):
                vv, ff = trimesh.remesh.subdivide(vv, ff)
            mesh = from_arrays(vv, ff)
            if not warm:  # the JIT's cache loaded once, outside every figure
                hc.detect(from_arrays(v, f), **kw)
                warm = True
            t0 = time.perf_counter()
            result = hc.detect(mesh, **kw)
            took = time.perf_counter() - t0
            sigs = [(p.kind, _signature(p, float(mesh.diagonal))) for p in result.primitives]
            base = sigs if base is None else base
            counts = [sum(p.kind == k for p in result.primitives) for k in KINDS]
            taken = sum(len(p.faces) for p in result.primitives) / max(len(ff), 1)
            print(
                f"| {path.name} | {4**level} | {len(ff):,} | " + " | ".join(map(str, counts)) + " | "
                f"{_found(base, sigs)} of {len(base)} | {100 * taken:.1f} % | {took:.2f} s |",
                flush=True,
            )


if __name__ == "__main__":
    main()

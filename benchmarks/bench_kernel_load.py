"""What one kernel costs to bring in and to run three ways (issue 19, start-up): from numba's
on-disk cache, as an ahead-of-time compiled extension module (``numba.pycc``, built here into a
temporary directory from the same Python function), and as the numpy expression it replaces.

The kernel is the exact byte count of the simplified OBJ (``houghcore.io.objsize._size_kernel_py``),
the first kernel every ``simplify`` calls, so its numba figure carries numba's own start: its
import, the CPU target's registries and the scipy.linalg numba loads for its BLAS check. Each
way runs in a fresh process per mesh: ``sphere.obj`` (1,280 faces) and the cow subdivided 3 and
4 times (371 k and 1.5 M faces), with a fixed random 70 % of the faces kept and 200 loop
vertices. Printed: the CPU and wall time of the import and the first call, then the best of 7
calls (wall); every way gives the same count. Building the extension takes half a minute.

    PYTHONPATH=. python benchmarks/bench_kernel_load.py [--repeat N]

Benchmarks print figures; they are not tests.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "models"
WAYS = ("numba", "aot", "numpy")


def build(out: Path) -> None:
    """The kernel as the extension module ``aot_size`` in ``out``, with the signature the
    engine calls it with (faces read-only, as :mod:`houghcore._kernel_args` passes them)."""
    from numba import types
    from numba.pycc import CC

    from houghcore.io.objsize import _size_kernel_py

    def arr(dtype, ndim, readonly=False):
        return types.Array(dtype, ndim, "C", readonly=readonly)

    cc = CC("aot_size")
    cc.output_dir = str(out)
    i8, b1 = types.int64, types.boolean
    cc.export("size", i8(arr(i8, 2, True), arr(b1, 1), arr(i8, 1), b1, arr(i8, 1), arr(i8, 1)))(_size_kernel_py)
    cc.compile()


def meshes(out: Path) -> list[str]:
    """The meshes' arrays as ``.npz`` in ``out``: sphere.obj and the cow subdivided 3 and 4 times."""
    import numpy as np
    import trimesh

    from houghcore.io.load import load_mesh

    names = []
    m = load_mesh(SHARED / "sphere.obj")
    np.savez(out / "sphere.npz", v=m.vertices, f=m.faces)
    names.append("sphere")
    m = load_mesh(SHARED / "cow.obj")
    v, f = m.vertices, m.faces
    for level in range(1, 5):
        v, f = trimesh.remesh.subdivide(v, f)
        if level >= 3:
            np.savez(out / f"cow_x{level}.npz", v=v, f=f)
            names.append(f"cow_x{level}")
    return names


def one(way: str, npz: str, aot_dir: str) -> dict:
    """One way on one mesh, in this (fresh) process."""
    import numpy as np

    data = np.load(npz)
    faces = np.ascontiguousarray(data["f"], np.int64)
    faces.flags.writeable = False
    rng = np.random.default_rng(0)
    keep = rng.random(len(faces)) > 0.3
    ids = rng.integers(0, len(data["v"]), 200).astype(np.int64)
    vbytes = rng.integers(20, 30, len(data["v"])).astype(np.int64)
    pow10 = 10 ** np.arange(1, 19, dtype=np.int64)

    def numpy_size(faces, keep, ids, mark, vbytes, pow10):
        sub = faces[keep]
        used = np.zeros(len(vbytes), bool)
        used[sub.reshape(-1)] = True
        if mark:
            used[ids] = True
        rank = np.cumsum(used)
        digits = np.searchsorted(pow10, np.maximum(rank[ids], 1), side="right") + 1
        corners = np.searchsorted(pow10, np.maximum(rank[sub], 1), side="right") + 1
        return int(vbytes[used].sum()) + int(digits.sum()) + int(corners.sum()) + 5 * len(sub)

    c0, w0 = time.process_time(), time.perf_counter()
    if way == "numba":
        from numba import njit

        from houghcore.io.objsize import _size_kernel_py

        kernel = njit(cache=True)(_size_kernel_py)
    elif way == "aot":
        sys.path.insert(0, aot_dir)
        import aot_size  # type: ignore[import-not-found]

        kernel = aot_size.size
    else:
        kernel = numpy_size
    got = kernel(faces, keep, ids, True, vbytes, pow10)
    first = (time.process_time() - c0, time.perf_counter() - w0)
    best = float("inf")
    for _ in range(7):
        t = time.perf_counter()
        kernel(faces, keep, ids, True, vbytes, pow10)
        best = min(best, time.perf_counter() - t)
    assert got == numpy_size(faces, keep, ids, True, vbytes, pow10)
    return {"faces": len(faces), "first_cpu": first[0], "first_wall": first[1], "call": best, "count": int(got)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per way and mesh, the best kept")
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)  # a measuring process's own call
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    if args.one:
        print(json.dumps(one(*args.one)))
        return
    if not (SHARED / "sphere.obj").exists() or not (SHARED / "cow.obj").exists():
        print(f"no input: {SHARED} is absent")
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        build(out)
        names = meshes(out)
        print("| mesh | F | way | import and first call, CPU ms | wall ms | a call, ms |")
        print("|---|---|---|---|---|---|")
        for name in names:
            for way in WAYS:
                runs = []
                for _ in range(args.repeat):
                    cmd = [sys.executable, __file__, "--one", way, str(out / f"{name}.npz"), str(out)]
                    done = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
                    if done.returncode:
                        raise RuntimeError(done.stderr.strip().splitlines()[-1])
                    runs.append(json.loads(done.stdout))
                r = min(runs, key=lambda r: r["first_cpu"])
                print(
                    f"| {name} | {r['faces']:,} | {way} | {1000 * r['first_cpu']:.1f} | {1000 * r['first_wall']:.1f} "
                    f"| {1000 * min(x['call'] for x in runs):.3f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()

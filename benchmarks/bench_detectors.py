"""Time and count of :func:`houghcore.detectors.cylinder.detector.find_cylinders` and
:func:`houghcore.detectors.plane.find_planes`.

Run ``python benchmarks/bench_detectors.py`` (``--repeat N``: best of N, default 3). For each
shared organic mesh (``/work/shared/models/*.obj``, or ``$HOUGH_SHARED_MODELS``) and each CAD
part (``cad/*.STL``), welded and framed as the engine does, prints the best wall time and
the count of each detector called as the engine calls it (all faces active, no max_count),
with the best CPU time of the process beside each wall time (steadier on a shared machine).
Skips cleanly when the models are absent. Numba kernels are compiled (or loaded from the
cache) by a warm-up run on a small mesh first, so that is not counted.

``--dump FILE`` writes every detection (radius, face count and a hash of the face set;
normal, offset and face count for planes) as JSON, to compare two versions of the code.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

import numpy as np

SHARED = Path(os.environ.get("HOUGH_SHARED_MODELS", "/work/shared/models"))


def meshes() -> list[Path]:
    organic = sorted(p for p in SHARED.glob("*.obj") if p.name != "sphere.obj")
    cad = sorted(p for p in (SHARED / "cad").glob("*") if p.suffix.lower() == ".stl")
    return organic + cad


def prepare(path: Path):
    from houghcore.io.load import load_mesh
    from houghcore.io.objsize import working_parts
    from houghcore.vote.normals import face_frames

    v, f = working_parts(load_mesh(path))
    return v, f, face_frames(v, f)


def _hash(faces) -> str:
    return hashlib.sha1(np.sort(np.asarray(faces, np.int64)).tobytes()).hexdigest()[:10]


def run(v, f, frames, repeat: int):
    from houghcore.detectors.cylinder.detector import find_cylinders
    from houghcore.detectors.plane import find_planes

    out = {}
    for name, fn in (("cylinders", find_cylinders), ("planes", find_planes)):
        best, cpu, fits = np.inf, np.inf, None
        for _ in range(repeat):
            t, c = time.perf_counter(), time.process_time()
            fits = fn(v, f, frames)
            best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)
        out[name] = (best, fits, cpu)
    return out


def describe(result) -> dict:
    cyl = [
        {"r": round(float(x.cylinder.radius), 6), "faces": len(x.faces), "hash": _hash(x.faces)}
        for x in result["cylinders"][1]
    ]
    pl = [
        {
            "n": [round(float(c), 5) for c in x.plane.normal],
            "d": round(float(x.plane.offset), 6),
            "faces": len(x.faces),
            "hash": _hash(x.faces),
        }
        for x in result["planes"][1]
    ]
    return {"cylinders": cyl, "planes": pl}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dump", type=Path)
    ap.add_argument("--only", nargs="*", help="mesh file names to run (default all)")
    args = ap.parse_args(argv)
    paths = meshes()
    if args.only:
        paths = [p for p in paths if p.name in args.only]
    if not paths:
        print(f"no shared models under {SHARED}: skipped")
        return 0
    warm = prepare(min(paths, key=lambda p: p.stat().st_size))
    run(*warm, repeat=1)  # numba compile / cache load, imports
    dump = {}
    print(f"{'mesh':24s} {'faces':>7s} {'cyl s':>7s} {'cpu':>6s} {'#cyl':>5s} {'plane s':>8s} {'cpu':>6s} {'#pl':>4s}")
    for p in paths:
        v, f, frames = prepare(p)
        res = run(v, f, frames, args.repeat)
        (tc, cyl, cc), (tp, pl, cp) = res["cylinders"], res["planes"]
        print(
            f"{p.name:24s} {len(f):7d} {tc:7.3f} {cc:6.3f} {len(cyl):5d} {tp:8.3f} {cp:6.3f} {len(pl):4d}", flush=True
        )
        dump[p.name] = describe(res)
    if args.dump:
        args.dump.write_text(json.dumps(dump, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

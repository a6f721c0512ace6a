"""The engine on the shared meshes: the paper's Table I at a stated budget, and every kind.

Run ``python benchmarks/bench_engine.py`` (``--models DIR``, default ``../shared/models``).
It prints, on each shared mesh (it skips cleanly when the folder is absent):

1. **Table I, one sphere** (``--spheres 1``) at the budgets 2 % and the default (0.5 %):
   V, E, F and bytes before and after, the decrease, the sphere and its error, beside the
   paper's decrease where the paper has the model;
2. **every kind** (``--kinds sphere,cylinder,plane``) at the default budget: primitives by
   kind, faces replaced, the decrease, and the time of ``houghcore simplify`` as a fresh
   process (Python start, imports and the cached JIT included, best of ``--repeat``) and of
   the warm engine run alone, wall and CPU (user + system: less sensitive to a busy machine).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))

#: The paper's Table I decrease in bytes, one sphere each.
PAPER = {"cow": 4.32, "cheburashka": 15.25, "homer": 6.08}
MODELS = ("cow", "spot", "penguin", "human_man", "sphere")


def table_one(path: Path, budget: float | None) -> str:
    from houghcore.detectors.engine import run
    from houghcore.io.load import load_mesh
    from houghcore.parameters import Parameters
    from houghcore.pipeline import simplify, table_row

    mesh = load_mesh(path)
    res = run(mesh, Parameters(spheres=1, max_error=budget))
    row = table_row(mesh, simplify(mesh, res.primitives, budget=res.budget))
    b, a = row.before, row.after
    s = res.steps[0] if res.steps else None
    sphere = f"r {s.primitive.radius:.4g}, {len(s.faces):,} faces, error {100 * s.error:.3f} %" if s else "none"
    paper = f"{PAPER[path.stem]:.2f} %" if path.stem in PAPER else "-"
    return (
        f"| {path.stem} | {100 * res.budget:g} % | {b.vertices:,} → {a.vertices:,} | {b.edges:,} → {a.edges:,} "
        f"| {b.faces:,} → {a.faces:,} | {b.bytes:,} → {a.bytes:,} | {row.decrease('bytes'):.2f} % | {paper} "
        f"| {sphere} |"
    )


def every_kind(path: Path, repeat: int) -> str:
    from collections import Counter

    from houghcore.detectors.engine import run
    from houghcore.io.load import load_mesh
    from houghcore.parameters import Parameters
    from houghcore.pipeline import simplify, table_row

    kinds = "sphere,cylinder,plane"
    import resource

    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "houghcore",
                    "simplify",
                    str(path),
                    "--kinds",
                    kinds,
                    "-o",
                    str(Path(tmp) / "out.obj"),
                ],
                check=True,
                capture_output=True,
            )
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            walls.append(time.perf_counter() - t0)
            cpus.append(c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime)
    mesh = load_mesh(path)
    t0, c0 = time.perf_counter(), time.process_time()
    res = run(mesh, Parameters(kinds=tuple(kinds.split(","))))
    warm, warm_cpu = time.perf_counter() - t0, time.process_time() - c0
    row = table_row(mesh, simplify(mesh, res.primitives, budget=res.budget))
    count = Counter(p.kind for p in res.primitives)
    replaced = sum(len(p.faces) for p in res.primitives)
    return (
        f"| {path.stem} | {count['sphere']} / {count['cylinder']} / {count['plane']} | "
        f"{replaced:,} of {mesh.n_faces:,} | {row.decrease('bytes'):.2f} % | {min(walls):.2f} s "
        f"(CPU {min(cpus):.2f} s) | {warm:.2f} s (CPU {warm_cpu:.2f} s) |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", type=Path, default=REPO.parent / "shared" / "models")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    paths = [args.models / f"{m}.obj" for m in MODELS if (args.models / f"{m}.obj").is_file()]
    if not paths:
        print(f"no shared meshes at {args.models}: nothing to measure")
        return
    subprocess.run([sys.executable, "-m", "houghcore", "detect", str(paths[0])], capture_output=True)  # warm JIT
    print("Table I, one sphere (--spheres 1)\n")
    print("| model | budget | V | E | F | bytes | decrease | paper | sphere |\n|---|---|---|---|---|---|---|---|---|")
    for budget in (0.02, None):
        for p in paths:
            print(table_one(p, budget), flush=True)
    print("\nEvery kind (--kinds sphere,cylinder,plane), default budget\n")
    print(
        "| model | spheres / cylinders / planes | faces replaced | decrease | simplify, whole process | "
        "engine, warm |\n|---|---|---|---|---|---|"
    )
    for p in paths:
        print(every_kind(p, args.repeat), flush=True)


if __name__ == "__main__":
    main()

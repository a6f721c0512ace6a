"""A signature of every engine run, to tell a refactor from a change of behaviour.

For each input (``../shared/models``, ``../shared/models/cad`` and the machined parts of
:mod:`houghcore.synthetic`) and each setting (the defaults; ``--kinds all --max-error 0.001``),
the engine runs to the end and the signature is the SHA-256 of every primitive's sidecar
record in the order taken (kind, parameters, faces, bytes saved, error, provenance), then of
the simplified OBJ text. Prints one line per input and setting, and with ``--json FILE``
writes them; with ``--against FILE`` prints only what differs and exits 1 if anything does.

    PYTHONPATH=. python benchmarks/signature.py [--json FILE] [--against FILE] [--jobs N]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
SHARED = REPO.parent / "shared" / "models"
MACHINED = ("bored_block", "bearing_holder", "sensor_housing", "pocketed_plate", "polygon_pockets")
SETTINGS = {"defaults": {}, "all-0.1%": {"kinds": "all", "max_error": 0.001}}


def inputs() -> list[str]:
    found = sorted(str(p) for p in SHARED.glob("*.obj"))
    found += sorted(str(p) for p in (SHARED / "cad").glob("*") if p.suffix.lower() == ".stl")
    return found + [f"synthetic:{name}" for name in MACHINED]


def _mesh(name: str):
    from houghcore import synthetic
    from houghcore.io.load import from_arrays, load_mesh

    if name.startswith("synthetic:"):
        part = getattr(synthetic, name.split(":", 1)[1])()
        part = getattr(part, "part", part)  # a machined part carries its ground truth beside it
        return from_arrays(part.vertices, part.faces, number_format="%.6f")
    return load_mesh(name)


def signature(task) -> tuple[str, str, str, int]:
    """``(input, setting, sha256, primitives)`` of one engine run."""
    name, setting = task
    from houghcore.detectors.engine import run
    from houghcore.io.export import simplified_obj_text
    from houghcore.io.sidecar import sidecar_text
    from houghcore.parameters import Parameters, all_kinds
    from houghcore.pipeline import simplify

    mesh = _mesh(name)
    opts = dict(SETTINGS[setting])
    if opts.get("kinds") == "all":
        opts["kinds"] = tuple(all_kinds())
    result = run(mesh, Parameters(**opts))
    simp = simplify(mesh, result.primitives, budget=result.budget)
    h = hashlib.sha256()
    h.update(sidecar_text(source=None, parameters={}, primitives=result.primitives).encode("utf-8"))
    h.update(simplified_obj_text(mesh, simp).encode("utf-8"))
    return name, setting, h.hexdigest(), len(result.primitives)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the signatures here")
    ap.add_argument("--against", help="compare with signatures written before")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    tasks = [(name, s) for name in inputs() for s in SETTINGS]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(signature, tasks))
    out = {f"{Path(n).name} {s}": {"sha256": d, "primitives": k} for n, s, d, k in rows}
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    if args.against:
        before = json.loads(Path(args.against).read_text())
        changed = [k for k in out.keys() | before.keys() if out.get(k) != before.get(k)]
        for k in sorted(changed):
            print(f"{k}: {before.get(k)} -> {out.get(k)}")
        print(f"{len(out) - len(changed)} of {len(out)} runs the same")
        return 1 if changed else 0
    for k, v in out.items():
        print(f"{k:<40} {v['primitives']:>4} {v['sha256'][:16]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

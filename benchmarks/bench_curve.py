"""Rate against distortion on the shared meshes: bytes of each model at a few error levels.

Runs :func:`houghcore.assess.curve.curve` (default budgets and sweeps, converged Hausdorff) on
cow, spot, penguin, human_man and sphere from ``../shared/models`` and prints, per mesh and
error level, the fewest geometry bytes each model needs to stay within it, and where the
hybrid beats decimation. With ``-o DIR`` the CSV, PNG and PDF of each mesh are written too.

    PYTHONPATH=. python benchmarks/bench_curve.py [-o DIR] [MESH ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from houghcore.assess.curve import bytes_at, curve, curve_csv, curve_figure
from houghcore.assess.error import warmup
from houghcore.io.load import load_mesh

MODELS_DIR = Path(__file__).resolve().parents[2] / "shared" / "models"
MESHES = ("cow", "spot", "penguin", "human_man", "sphere")
#: Error levels of the table, % of the bounding-box diagonal.
LEVELS_PCT = (0.1, 0.2, 0.5, 1.0, 2.0)


def _fmt(b: float) -> str:
    return "-" if math.isinf(b) else f"{int(b):,}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", default=list(MESHES))
    ap.add_argument("-o", "--output", help="write <mesh>.curve.{csv,png,pdf} here")
    args = ap.parse_args(argv)
    warmup()
    print(
        f"{'mesh':<10} {'faces':>6} {'error %':>8} {'primitives B':>13} {'decimation B':>13} {'hybrid B':>10} "
        f"{'hybrid/dec':>10}  hybrid from"
    )
    for name in args.meshes:
        path = MODELS_DIR / f"{name}.obj"
        if not path.is_file():
            print(f"{name}: not found at {path}, skipped")
            continue
        mesh = load_mesh(path)
        t = time.perf_counter()
        points = curve(mesh)
        took = time.perf_counter() - t
        for level in LEVELS_PCT:
            e = level / 100
            b = {m: bytes_at(points, m, e) for m in ("primitives", "decimation", "hybrid")}
            best = [p for p in points if p.model == "hybrid" and p.hausdorff <= e and p.bytes == b["hybrid"]]
            src = (
                "-"
                if not best
                else "decimation alone"
                if best[0].primitives == 0
                else f"{best[0].primitives} prims @ {best[0].budget:g}, rest x{best[0].fraction:g}"
            )
            ratio = (
                "-"
                if math.isinf(b["decimation"]) or math.isinf(b["hybrid"])
                else f"{b['hybrid'] / b['decimation']:.3f}"
            )
            print(
                f"{name:<10} {mesh.n_faces:>6} {level:>8g} {_fmt(b['primitives']):>13} {_fmt(b['decimation']):>13} "
                f"{_fmt(b['hybrid']):>10} {ratio:>10}  {src}"
            )
        print(f"{name:<10} ({len(points)} models measured in {took:.0f} s)")
        if args.output:
            out = Path(args.output)
            out.mkdir(parents=True, exist_ok=True)
            (out / f"{name}.curve.csv").write_text(curve_csv(points))
            png, pdf = curve_figure(points, name)
            (out / f"{name}.curve.png").write_bytes(png)
            (out / f"{name}.curve.pdf").write_bytes(pdf)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

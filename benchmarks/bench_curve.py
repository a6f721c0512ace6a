"""Rate against distortion on the shared meshes and CAD parts: primitives alone, decimation
alone and the hybrid (``--rest decimate``) at each budget, every error measured on the file
decoded.

Runs :func:`houghcore.assess.curve.curve` with ``rest_mode="decimate"`` (what ``houghcore
curve --rest decimate`` runs) on cow, spot, penguin, human_man and sphere from
``../shared/models`` at 0.2, 0.5 and 2 % and on the CAD parts of ``../shared/models/cad`` at
0.1 % (``--kinds all``). Per mesh and budget it prints:

- ``keep``: the primitives alone (the paper's file, ``--rest keep``): bytes and error;
- ``hybrid``: the ``--rest decimate`` file: bytes, error and the primitives it holds (0 where
  no primitive pays and the file is plain decimation, :class:`houghcore.model.hybrid.Choice`);
- ``dec@B``: quadric decimation (fast-simplification) of the welded mesh at the hybrid's
  bytes, at its best of the hybrid's aggressiveness values
  (:func:`houghcore.assess.baseline.best_decimation`; ``none``: even its smallest decimation is
  larger), and ``x`` its error over the hybrid's (above 1: the hybrid is more accurate; 1.00
  where the file is that decimation);
- ``dec<=E``: the fewest bytes of the decimation sweep within the hybrid's error (the sweep's
  resolution: face fractions 1 to 0.01), and ``/`` those over the hybrid's bytes;
- time: detection and simplification with ``--rest keep`` and with ``--rest decimate``, and
  what the hybrid adds itself (the pricing's decimation, made once per run, and the rest's).

Errors are two-sided Hausdorff distances measured to convergence, % of the diagonal; bytes are
geometry bytes (``v``, ``f``, primitive and ``#loop`` lines). ``-o DIR`` also writes each
mesh's CSV, PNG and PDF.

    PYTHONPATH=. python benchmarks/bench_curve.py [-o DIR] [--cad | --organic] [MESH ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import houghcore.assess.curve as C
import houghcore.detectors.pricing as P
import houghcore.model.hybrid as H
from houghcore.assess.error import warmup
from houghcore.io.load import load_mesh

SHARED = Path(__file__).resolve().parents[2] / "shared" / "models"
ORGANIC = ("cow", "spot", "penguin", "human_man", "sphere")
ORGANIC_BUDGETS = (0.002, 0.005, 0.02)
CAD_BUDGETS = (0.001,)
#: The decimation sweep: fine near 1 (a CAD part decimates little within 0.1 %).
FRACTIONS = (0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05, 0.03, 0.02, 0.01)


class _Clock:
    """Seconds spent in the engine (per rest), the hybrid's pricing and its rest decimation."""

    def __init__(self):
        self.t: dict = {}

    def wrap(self, owner, name, key):
        fn = getattr(owner, name)

        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                k = key(*args, **kwargs) if callable(key) else key
                self.t[k] = self.t.get(k, 0.0) + time.perf_counter() - t

        setattr(owner, name, timed)


def _pct(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:.3f}"


def _b(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{int(x):,}"


def _meshes(args):
    if args.meshes:
        return [(Path(m), ORGANIC_BUDGETS, ("sphere", "cylinder", "plane")) for m in args.meshes]
    out = []
    if not args.cad:
        out += [(SHARED / f"{n}.obj", ORGANIC_BUDGETS, ("sphere", "cylinder", "plane")) for n in ORGANIC]
    if not args.organic:
        cad = sorted(p for p in (SHARED / "cad").glob("*") if p.suffix.lower() == ".stl")
        out += [(p, CAD_BUDGETS, ("sphere", "cylinder", "plane", "cone", "torus")) for p in cad]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*")
    ap.add_argument("-o", "--output", help="write <mesh>.curve.{csv,png,pdf} here")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--cad", action="store_true", help="the CAD parts only")
    g.add_argument("--organic", action="store_true", help="the organic meshes only")
    args = ap.parse_args(argv)
    warmup()
    clock = _Clock()
    clock.wrap(C, "_primitives_at", lambda mesh, budget, kinds, rest="keep": ("engine", rest, budget))
    clock.wrap(H, "decimate_rest", lambda mesh, simp, budget: ("rest", budget))
    clock.wrap(P.RestPrice, "__init__", lambda self, v, f, tol, *a: ("price", tol))
    print(
        f"{'mesh':<22} {'faces':>6} {'budget':>6} | {'keep B':>9} {'err':>6} | {'hybrid B':>9} {'err':>6} "
        f"{'prims':>5} | {'dec@B':>6} {'x':>5} | {'dec<=E B':>9} {'/':>5} | {'keep s':>6} {'hyb s':>6} "
        f"{'added s':>7}"
    )
    for path, budgets, kinds in _meshes(args):
        if not path.is_file():
            print(f"{path.name}: not found at {path}, skipped")
            continue
        mesh = load_mesh(path)
        clock.t.clear()
        try:
            points = C.curve(mesh, budgets, kinds=kinds, decimation=FRACTIONS, rest_mode="decimate")
        except ValueError as exc:
            print(f"{path.stem:<22} failed: {' '.join(str(exc).split())[:100]}")
            continue
        tol = {b: b * float(mesh.diagonal) for b in budgets}
        for b in budgets:
            keep = next(p for p in points if p.model == "primitives" and p.budget == b)
            hyb = next(p for p in points if p.model == "hybrid" and p.budget == b)
            peer = next(p for p in points if p.model == "decimation" and p.budget == b)
            sweep = [p for p in points if p.model == "decimation" and p.budget is None]
            need = min((p.bytes for p in sweep if p.hausdorff <= hyb.hausdorff), default=math.inf)
            t_keep = clock.t.get(("engine", "keep", b), math.nan)
            added = clock.t.get(("rest", b), 0.0) + clock.t.get(("price", tol[b]), 0.0)
            t_hyb = clock.t.get(("engine", "decimate", b), math.nan) + clock.t.get(("rest", b), 0.0)
            fits = peer.bytes <= hyb.bytes  # else decimation's smallest is larger than the hybrid
            at_b = _pct(peer.hausdorff) if fits else "none"
            ratio = peer.hausdorff / hyb.hausdorff if hyb.hausdorff > 0 and fits else math.nan
            smaller = need / hyb.bytes if math.isfinite(need) else math.inf
            print(
                f"{path.stem:<22} {mesh.n_faces:>6} {100 * b:>5g}% | {_b(keep.bytes):>9} {_pct(keep.hausdorff):>6} | "
                f"{_b(hyb.bytes):>9} {_pct(hyb.hausdorff):>6} {hyb.primitives:>5} | {at_b:>6} "
                f"{ratio:>5.2f} | {_b(need):>9} {smaller:>5.2f} | {t_keep:>6.1f} {t_hyb:>6.1f} {added:>7.1f}"
            )
        if args.output:
            out = Path(args.output)
            out.mkdir(parents=True, exist_ok=True)
            (out / f"{path.stem}.curve.csv").write_text(C.curve_csv(points))
            png, pdf = C.curve_figure(points, path.stem)
            (out / f"{path.stem}.curve.png").write_bytes(png)
            (out / f"{path.stem}.curve.pdf").write_bytes(pdf)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

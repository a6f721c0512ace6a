"""One primitive of the right kind for each true surface (issue 18): the engine and CGAL's
Efficient RANSAC on CAD parts whose every triangle knows its surface.

Run ``python benchmarks/bench_brep.py`` (``--budget`` default 0.001 of the diagonal,
``--only`` part names, ``--samples`` CGAL's extra points, default 20000). Each part of
:data:`houghcore.synthetic.brep.PARTS` is made in OpenCascade (build123d, the ``bench``
extra) and tessellated as an STL export does, fine (0.05 % of the diagonal, 0.1 rad) and
coarse (1 %, 0.5 rad); on each mesh it prints, for

- **ours**: ``houghcore.detect(mesh, kinds="all", objective="coverage", max_error=budget)``;
- **CGAL**: Efficient RANSAC with the settings of ``bench_cad.py`` (:func:`bench_cad.cgal_shapes`),
  each triangle given to the shape its centroid's sample is an inlier of;

the scores of :mod:`houghcore.assess.segmentation`: true surfaces (and B-rep faces), how many
of them the tessellation's chord leaves by more than the budget
(:func:`houghcore.synthetic.brep.chord_deviation`), primitives, surface mIoU
(the B-rep faces of one geometric surface merged), ABC mIoU (each B-rep face its own),
type accuracy, primitives per surface (of those some primitive is mostly on), the median
relative radius error of the matched curved pairs of the right kind, and the time (ours warm:
the JIT is compiled on a first part first). Benchmarks print figures; they are not tests.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from types import SimpleNamespace

REPO = Path(__file__).resolve().parents[1]
try:
    import houghcore  # noqa: F401
except ImportError:  # run from a checkout without ``pip install -e .``
    sys.path.insert(0, str(REPO))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_cad import cgal_shapes

#: CGAL's description of a shape's size: ``radius:R``, ``major radius = R minor radius = r``,
#: ``angle:A``.
_SIZE = {
    "radius": re.compile(r"(?<!major )(?<!minor )radius[:=]\s*([-\d.e+]+)"),
    "major_radius": re.compile(r"major radius = ([-\d.e+]+)"),
    "minor_radius": re.compile(r"minor radius = ([-\d.e+]+)"),
    "half_angle": re.compile(r"angle:([-\d.e+]+)"),
}


def ours(mesh, budget: float) -> tuple:
    import houghcore as hc

    t0 = time.perf_counter()
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=budget)
    return list(res.primitives), time.perf_counter() - t0


def cgal(mesh, budget: float, samples: int):
    """CGAL's shapes as primitives (``kind``, ``faces``, the sizes it prints), or None."""
    found = cgal_shapes(mesh, budget, samples)
    if found is None:
        return None
    shapes, lab, faces, took = found
    centroid = lab[: len(faces)]
    prims = []
    for i, text in enumerate(shapes):
        sizes = {k: float(m.group(1)) for k, rx in _SIZE.items() if (m := rx.search(text))}
        prims.append(SimpleNamespace(kind=text.split()[1], faces=faces[centroid == i], **sizes))
    return prims, took


def _row(part, name, tess, method, prims, took, budget) -> str:
    from houghcore.assess.segmentation import score_labelled
    from houghcore.synthetic.brep import chord_deviation

    s = score_labelled(part, prims)
    over = int((chord_deviation(part) > budget * part.diagonal).sum())
    rad = f"{100 * s.radius_error:.3f} % ({s.radius_pairs})" if s.radius_pairs else "-"
    return (
        f"| {name} | {tess} | {len(part.faces):,} | {s.surfaces} ({s.patches}) | {over} | {method} | {s.primitives} "
        f"| {s.surface_miou:.3f} | {s.abc_miou:.3f} | {s.type_accuracy:.3f} | {s.primitives_per_surface:.2f} "
        f"| {rad} | {took:.2f} s |"
    )


def main() -> None:
    import houghcore as hc
    from houghcore.synthetic import brep

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=0.001)
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--only", nargs="*", help="part names (keys of houghcore.synthetic.brep.PARTS)")
    args = ap.parse_args()
    names = [n for n in brep.PARTS if not args.only or n in args.only]
    first = brep.labelled(names[0], brep.COARSE)
    ours(hc.from_arrays(first.vertices, first.faces), args.budget)  # compile the JIT
    print(
        f"Budget {100 * args.budget:g} % of the diagonal; chord > budget: the true surfaces whose triangles leave "
        "them by more than the budget (under coverage a primitive fits their vertices, which lie on it)\n"
    )
    print(
        "| part | tessellation | F | surfaces (faces) | chord > budget | method | primitives | surface mIoU | ABC mIoU "
        "| type accuracy | primitives per surface | radius error (pairs) | time |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    for name in names:
        for tess, deflection in (("fine", brep.FINE), ("coarse", brep.COARSE)):
            part = brep.labelled(name, deflection)
            mesh = hc.from_arrays(part.vertices, part.faces)
            assert mesh.n_faces == len(part.faces)  # the labels are the triangles' in this order
            print(_row(part, name, tess, "ours", *ours(mesh, args.budget), args.budget), flush=True)
            found = cgal(mesh, args.budget, args.samples)
            if found is None:
                print(f"| {name} | {tess} | | | | CGAL | bindings not installed (pip install .[bench]) |")
            else:
                print(_row(part, name, tess, "CGAL", *found, args.budget), flush=True)


if __name__ == "__main__":
    main()

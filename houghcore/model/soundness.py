"""Does a primitive's region decode to what it replaces? The checks the engine makes before a
region becomes a candidate, on the very chart and loops :func:`houghcore.model.trimmed.patch`
tessellates in (:mod:`houghcore.model.decode`).

A region decodes soundly when, in its primitive's chart (:mod:`houghcore.model.charts`):

1. **its loops bound a region** without crossing: the even-odd region of the loops' polygons
   has no vertex that is not a loop vertex (a crossing would be one, and ``decode`` refuses it);
2. **it is a graph over the surface**: every face's image in the chart turns the way the
   region does (a face that turns the other way is folded over the surface: the far wall of a
   tube, the back of a thin plate), except slivers thinner than the budget and a few faces a
   noisy scan flips (:data:`FOLD_SHARE` of the area), and the images
   cover the loops' region exactly once (their areas add up to its area: no two parts of the
   region lie over one another);
3. **it stays with its faces**: the decoder's patch (the surface inside the loops moved by the
   loop vertices' offsets faded out over a skirt, :mod:`houghcore.model.skirt`) stays within
   the budget of every vertex of the region.
   Its area is measured too (:attr:`Verdict.area_change`): the engine keeps the decoded
   model's area within :data:`AREA_TOLERANCE` of the input's (a sphere much larger than the
   bump it stands for, within the budget at every point, still inflates it), forgiving the
   area a scan's noise adds to its faces (:attr:`Verdict.roughness`, :func:`forgiven`).

Faces are straight in the chart between their corners' images, as the loops' edges are in
the decoder, so 1 and 2 are exact statements about what ``decode`` builds; 3 lifts each
face's image back onto the surface (subdivided :data:`AREA_LEVELS` times) with the offsets
interpolated over the region's own vertices, as the decoder does over its tessellation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.model.skirt import on_surface, skirt
from houghcore.typed import Bool, Faces, Points

#: The largest relative change of area between the input and its decoded model: the sum of
#: the primitives' area changes (taken as absolute values) stays within this share of the
#: input's area.
AREA_TOLERANCE = 0.01
#: Midpoint subdivisions of a face's chart image when its surface area is measured.
AREA_LEVELS = 2
#: The share of a region's area that may fold over its surface inside it: a noisy scan's
#: faces flip here and there within the budget; the far wall of a tube is half the region.
FOLD_SHARE = 0.05
#: Relative slack of the chart-area balance (rounding of the chart coordinates).
_COVER_SLACK = 1e-6


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`check`.

    Parameters
    ----------
    ok : bool
    reason : str
        Why not ("" when ``ok``).
    aligned : (k,) bool or None
        Per face of the region (in its order): its chart image turns the region's way (or it
        is a sliver). None when the chart could not be made.
    area_ratio : float
        The decoded patch's area over the faces' (nan when not measured).
    area_change : float
        The decoded patch's area less the faces', in mesh units squared (0 when not measured).
    roughness : float
        The faces' area less the area they stand for on the surface (:func:`_stands_for`):
        positive where they tilt against it (a scan's noise, which a primitive removes without
        changing the model), negative where they are its chords (a coarse tessellation).
        :func:`forgiven` says how much of it the area budget forgives.
    """

    ok: bool
    reason: str = ""
    aligned: Bool | None = None
    area_ratio: float = float("nan")
    area_change: float = 0.0
    roughness: float = 0.0


def _subdivided(levels: int) -> np.ndarray:
    """Barycentric corners of the triangles of ``levels`` midpoint subdivisions, (t, 3, 3)."""
    tris = np.eye(3)[None]
    for _ in range(levels):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tris = np.concatenate([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))], axis=0)
    return tris


_SUB = {k: _subdivided(k) for k in range(4)}


def _signed(w) -> np.ndarray:
    a, b, c = w[:, 0], w[:, 1], w[:, 2]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _areas3(t) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(t[..., 1, :] - t[..., 0, :], t[..., 2, :] - t[..., 0, :]), axis=-1)


def check(prim, loops: list, vertices: Points, faces: Faces, *, tolerance: float) -> Verdict:
    """Whether the region ``prim.faces`` decodes soundly (see the module notes).

    Parameters
    ----------
    prim : primitive
        With its region's faces.
    loops : list of (k,) int
        Its boundary loops on ``vertices``, oriented as written
        (:func:`houghcore.model.loops.primitive_loops`).
    vertices, faces : arrays
        The working vertices and faces the region and loops index.
    tolerance : float
        The budget in mesh units: faces thinner than it (twice their area over their longest
        edge) may face either way, and the decoded surface stays within it of the faces.
    """
    import shapely

    from houghcore.model.trimmed import domain

    region = np.asarray(prim.faces, np.int64)
    loops3 = [np.asarray(vertices[lp], np.float64) for lp in loops if len(lp) >= 3]
    if not loops3:
        return _whole(prim, np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)[region]])
    try:
        with np.errstate(all="ignore"):
            ch, _, W, _, geom = domain(prim, loops3)
    except (ValueError, shapely.errors.ShapelyError) as exc:
        return Verdict(False, str(exc))
    tri = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)[region]]  # (k, 3, 3)
    with np.errstate(all="ignore"):
        w = ch.forward(tri.reshape(-1, 3)).reshape(-1, 3, 2)
    if not np.isfinite(w).all():
        return Verdict(False, f"a face of the {prim.kind} leaves its chart")
    a2 = _signed(w)
    side = 1.0 if a2.sum() >= 0 else -1.0
    e = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
    longest = np.sqrt(np.max(np.einsum("kij,kij->ki", e, e), axis=1))
    area3 = _areas3(tri)
    thin = 2 * area3 <= tolerance * np.maximum(longest, 1e-300)
    aligned = (side * a2 > 0) | thin
    if geom.is_empty or not geom.area > 0:
        return Verdict(False, f"a {prim.kind}'s loops bound no region", aligned)
    corners = shapely.get_coordinates(geom)
    known = {tuple(x) for x in W.tolist()}
    if any(tuple(x) not in known for x in corners.tolist()):
        return Verdict(False, f"a {prim.kind}'s loops cross each other in its chart", aligned)
    folded = float(area3[~aligned].sum())
    if folded > FOLD_SHARE * float(area3.sum()):
        return Verdict(False, f"{int((~aligned).sum())} faces fold over the {prim.kind}", aligned)
    cover = float(np.abs(a2).sum())
    region_area = float(geom.area)
    slack = _COVER_SLACK * cover + 2 * float(np.abs(a2[side * a2 < 0]).sum())  # folds count twice
    if abs(cover - region_area) > slack:
        return Verdict(False, f"parts of the region lie over one another on the {prim.kind}", aligned)
    # what decode builds inside: the surface moved by the loop vertices' offsets carried
    # inside over a skirt (houghcore.model.skirt); here on the region's own vertices
    used, local = np.unique(np.asarray(faces, np.int64)[region], return_inverse=True)
    local = local.reshape(-1, 3)
    pts = np.asarray(vertices, np.float64)[used]
    with np.errstate(all="ignore"):
        wv = ch.forward(pts)
        ground = ch.inverse(wv)
    offset = pts - ground
    rows = [np.searchsorted(used, np.asarray(lp, np.int64)) for lp in loops if len(lp) >= 3]
    rim = np.zeros(len(used), bool)
    rim[np.concatenate(rows)] = True
    edges = np.concatenate([np.stack([r, np.roll(r, -1)], 1) for r in rows])
    inner = offset.copy()  # the loop vertices are kept; the rest as the decoder lifts them
    if not on_surface(pts[rim], offset[rim]):
        ids = np.flatnonzero(rim)
        remap = np.full(len(used), -1, np.int64)
        remap[ids] = np.arange(len(ids))
        inner[~rim] = skirt(ground[~rim], pts[ids], offset[ids], remap[edges])
    else:
        inner[~rim] = 0.0
    gap = np.linalg.norm(inner - offset, axis=1)
    if gap.max(initial=0.0) > tolerance:
        return Verdict(
            False, f"its decoded {prim.kind} passes {gap.max() / tolerance:.2f} budgets from its faces", aligned
        )
    sub = _SUB[AREA_LEVELS]
    wb = np.einsum("tcb,kbx->ktcx", sub, wv[local])  # (k, t, 3, 2)
    ob = np.einsum("tcb,kbx->ktcx", sub, inner[local])
    with np.errstate(all="ignore"):
        base = ch.inverse(wb.reshape(-1, 2)).reshape(ob.shape)
    patch_area = float(np.nansum(_areas3(base + ob)))
    faces_area = float(area3.sum())
    ratio = patch_area / faces_area if faces_area > 0 else float("nan")
    stands = _stands_for(tri, ground[local], np.nansum(_areas3(base), axis=1))
    rough = float(np.nansum(area3 - stands))  # summed: a face's chart image is not its own footprint
    return Verdict(True, "", aligned, ratio, patch_area - faces_area, rough)


def _whole(prim, tri: np.ndarray) -> Verdict:
    """The verdict of a region without loops: the whole closed surface, decoded whole (a
    graph over it by the detector's one side), its area measured on the tessellation ``decode``
    builds and the faces' roughness on the feet of their corners (found in the chart of a
    face's own corners: their chart images need not tile the closed surface, so each face
    stands for its share of the whole)."""
    from houghcore.model.charts import chart
    from houghcore.model.decode import DEFAULT_SEGMENTS
    from houghcore.model.trimmed import patch

    try:
        with np.errstate(all="ignore"):
            pv, pf = patch(prim, [], DEFAULT_SEGMENTS)
            ch = chart(prim, [tri[0]])
            feet = ch.inverse(ch.forward(tri.reshape(-1, 3))).reshape(tri.shape)
    except (ValueError, ArithmeticError):
        return Verdict(True)  # not measured
    whole = float(_areas3(pv[pf]).sum())
    area3 = _areas3(tri)
    faces_area = float(area3.sum())
    projected, twice = _projected(tri, feet)
    ok = np.isfinite(projected)
    stands = whole * float(projected[ok].sum()) / float(twice[ok].sum()) if ok.any() else whole
    ratio = whole / faces_area if faces_area > 0 else float("nan")
    return Verdict(True, "", np.ones(len(tri), bool), ratio, whole - faces_area, faces_area - stands)


def _stands_for(tri: np.ndarray, feet: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """The area of the surface each face stands for, (k,): its area projected on the triangle
    of its corners' feet on the surface, scaled by the surface over that triangle (``surface``,
    over the face's chart image).

    A face tilted against the surface (a scan's noise) stands for less than its area; a chord
    of it (a coarse tessellation, corners on the surface) for more; a face whose corners lie
    off the surface on its curved side by ``d`` for ``J(d)`` times its projected extent (a
    sphere's ``(r / (r - d)) ** 2``): that is the change the primitive makes."""
    projected, twice = _projected(tri, feet)
    with np.errstate(all="ignore"):
        scale = projected / twice
    return surface * np.where(np.isfinite(scale), scale, 1.0)


def _projected(tri: np.ndarray, feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Twice each face's area projected on the plane of its feet triangle (nan where that
    triangle is degenerate or not finite), and twice the feet triangle's area, (k,) each."""
    n = np.cross(feet[:, 1] - feet[:, 0], feet[:, 2] - feet[:, 0])
    twice = np.linalg.norm(n, axis=1)
    crossed = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    with np.errstate(all="ignore"):
        projected = np.abs(np.einsum("kx,kx->k", crossed, n)) / np.where(twice > 0, twice, np.nan)
    return projected, twice


def forgiven(roughness: float, objective: str) -> float:
    """The share of a region's ``roughness`` (:attr:`Verdict.roughness`) that is no change of
    the model's area: its noise always; its chords too under ``coverage``, which judges a
    primitive by the input's vertices (the true surface a coarse export cuts chords of), but
    not under ``bytes``, which judges the file against the mesh as given."""
    return roughness if objective == "coverage" else max(roughness, 0.0)


def patch_error(
    prim, loops: list, vertices: Points, faces: Faces, *, segments: int, rule: str = "hausdorff"
) -> tuple[float, float]:
    """The two-sided distance between the region's faces ``faces[prim.faces]`` and the patch
    ``decode`` builds for it from ``loops`` at ``segments`` (inf when it builds none), and the
    patch's area less the faces'.

    Sampled exactly at the patch's vertices, triangle centroids and edge midpoints, and at the
    faces' corners, edge midpoints, centroids and the midpoints of the centroid's spokes.

    With ``rule="vertices"`` (the objective ``coverage``, :data:`houghcore.detectors.regions.RULES`)
    the faces' side is measured at their corners only, and the patch's side less the faces'
    own chord error (the largest distance of their samples to the surface): the patch stands
    for the surface the vertices lie on, which a coarse export's facets cut chords of."""
    import shapely

    from houghcore.closest import build_triangles, nearest_faces
    from houghcore.model.trimmed import patch

    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)[np.asarray(prim.faces, np.int64)]
    try:
        with np.errstate(all="ignore"):
            pv, pf = patch(prim, [v[np.asarray(lp, np.int64)] for lp in loops if len(lp) >= 3], segments)
    except (ValueError, ArithmeticError, RuntimeError, shapely.errors.ShapelyError):
        return float("inf"), 0.0
    if not len(pf) or not np.isfinite(pv).all():
        return float("inf"), 0.0
    t = pv[pf]
    mine = np.concatenate([pv, t.mean(axis=1), 0.5 * (t + np.roll(t, -1, axis=1)).reshape(-1, 3)])
    tri = v[f]
    w = np.array([[1, 0, 0], [0.5, 0.5, 0], [1 / 3, 1 / 3, 1 / 3], [2 / 3, 1 / 6, 1 / 6]])
    theirs = np.concatenate([np.einsum("pc,kcx->kpx", np.roll(w, r, axis=1), tri).reshape(-1, 3) for r in range(3)])
    there = nearest_faces(build_triangles(v, f), mine)[0].max(initial=0.0)
    if rule == "vertices":
        from houghcore.kinds import kind_of

        chord = float(kind_of(prim).distance(prim, theirs).max(initial=0.0))
        there = max(there - chord, 0.0)
        theirs = tri.reshape(-1, 3)
    back = nearest_faces(build_triangles(pv, pf), theirs)[0].max(initial=0.0)
    return float(max(there, back)), float(_areas3(t).sum() - _areas3(tri).sum())


__all__ = ["AREA_LEVELS", "AREA_TOLERANCE", "FOLD_SHARE", "Verdict", "check", "forgiven", "patch_error"]

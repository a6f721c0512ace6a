"""Tessellate a primitive inside its boundary loops: the loops in its chart
(:mod:`houghcore.model.charts`), triangulated there, lifted back.

The loops' vertices are kept exactly (the same coordinates as in the file) and the loops'
edges are never split, so the patch meets its neighbours edge to edge: on curved kinds the
chart's Delaunay triangulation of the loop vertices and of surface points about
``2 pi r / segments`` apart inside them is used when every loop edge is one of its edges
(points in a missing edge's way are dropped, a few times), else shapely's constrained
Delaunay triangulation of the loops (it adds no point) refined by bisecting interior edges;
a plane is the constrained triangulation alone. The region is the inside of the loops by the
even-odd rule.
"""

from __future__ import annotations

import math

import numpy as np

from houghcore.kinds import kind_of
from houghcore.model.charts import chart, curvature_radius
from houghcore.model.frames import plane_basis
from houghcore.model.skirt import SKIRT, on_surface, rim_offsets, skirt
from houghcore.typed import Faces, Points

#: How much farther apart than across it a patch's surface points lie along a ruling of its
#: surface (:meth:`houghcore.kinds._base.Kind.ruling`, a cylinder's axis) when its loops lie on
#: it: chords along a ruling are exact, and a long round of a small radius (a plate's edge) is
#: so a few hundred triangles, not tens of thousands (plate_holes' hybrid decoded to 145 k, now 26.6 k).
RULED_ASPECT = 16.0

#: Most bisection passes (each halves the longest interior edges).
MAX_PASSES = 12

#: Lattice rows across a plane's skirt (:data:`houghcore.model.skirt.SKIRT` times its loops'
#: largest offset ``o``): the skirt fades ``o`` out as ``(1 - d / reach) ** 2``, whose linear
#: interpolation at a spacing ``h`` is off by at most ``o h**2 / (4 reach**2)``, ``o / 16`` at
#: two rows: within the tessellation's tenth of the budget, at a quarter of the triangles
#: four rows took (a CAD plate decoded 2.4 times faster).
SKIRT_ROWS = 2

#: Most points of a plane's skirt lattice (about as many triangles as five checked patches,
#: :data:`houghcore.model.decode.CHECK_TRIANGLES`): a skirt narrow beside long loops (offsets
#: near the file's digits, on a finely cut part) is laid coarser than its rows, its fade then
#: resolved to about its own tiny offset. An 8-face plane of plate_holes subdivided once took
#: 590 k points and 12 s; the widest skirt of the shared parts takes 17 k.
MAX_SKIRT_POINTS = 50_000


def _whole(p, segments: int) -> tuple[Points, Faces]:
    """A primitive without loops: its whole surface (a plane's outline when it has one)."""
    return kind_of(p).whole(p, segments, patch)


def patch(p, loops, segments: int) -> tuple[Points, Faces]:
    """The primitive ``p`` tessellated inside ``loops`` ((k, 3) coordinates each).

    The first vertices are the loops' distinct vertices, exactly; faces face the
    primitive's outside. ``segments``: edges per full turn of the smallest radius of
    curvature (the longest interior edge is about ``2 pi r / segments``).

    Raises
    ------
    ValueError
        The loops cross or bound nothing.
    """
    import shapely

    loops = [np.asarray(lp, np.float64) for lp in loops if len(lp) >= 3]
    if not loops:
        return _whole(p, segments)
    ch, P, W, rings, geom = domain(p, loops)
    lookup = {tuple(W[i].tolist()): i for i in range(len(W))}
    tris = []
    for g in getattr(geom, "geoms", [geom]):
        if g.geom_type != "Polygon" or g.is_empty:
            continue
        for t in shapely.constrained_delaunay_triangles(g).geoms:
            c = np.asarray(t.exterior.coords)[:3]
            tri = [lookup.get(tuple(x.tolist())) for x in c]
            if None in tri:
                raise ValueError(f"a {p.kind}'s loops cross each other")
            tris.append(tri)
    if not tris:
        raise ValueError(f"a {p.kind}'s loops bound no region")
    F = np.array(tris, np.int64)
    F = _ccw(W, F)
    boundary = set()
    for _, ids in rings:
        for a, b in zip(ids, ids[1:] + ids[:1]):
            boundary.add((min(a, b), max(a, b)))
    target = 2 * math.pi * curvature_radius(p, loops) / segments
    rim = rim_offsets(P, ch)
    off = not on_surface(P, rim)  # the loops of a mesh that only approximates the primitive
    if not math.isfinite(target) and off:
        # a plane whose loop vertices lie off it (within the budget): points in its skirt only
        # (where the loops' offsets fade out), as far apart as the loop's vertices and at least
        # SKIRT_ROWS across it, so that the offsets are carried inside smoothly rather than
        # spanned by a skin of triangles across the whole region
        reach = SKIRT * float(np.linalg.norm(rim, axis=1).max())
        target = min(float(np.median([np.linalg.norm(P[a] - P[b]) for a, b in boundary])), reach / SKIRT_ROWS)
        target = _skirt_spacing(P, boundary, reach, target)
    # on an exact part (loops on the surface) chords along a ruling lie on it: points along it
    # sparser, edges measured across it; loops off the surface are carried inside densely
    ruling = None if off else kind_of(p).ruling(p)
    if math.isfinite(target) and target > 0:
        along = None if ruling is None else RULED_ASPECT * target
        got = _delaunay(p, geom, W, P, boundary, target, ch, guard=off, rim=rim, along=along)
        if got is not None:
            W, P, F = got
        if not kind_of(p).flat or got is None:  # a plane is flat: its skirt's points are all it needs
            step = 2 * target if got is not None else target
            if kind_of(p).flat:  # no finer than the skirt's lattice could be
                step = max(step, math.sqrt(float(geom.area) / MAX_SKIRT_POINTS))
            W, P, F = _refine(W, P, F, boundary, step, ch, guard=off, ruling=ruling)
        if off and len(P) > len(lookup):  # the inner points fade from the loops' offsets
            P = P.copy()
            P[len(lookup) :] += skirt(P[len(lookup) :], P[: len(lookup)], rim, sorted(boundary))
    return P, F


def domain(p, loops):
    """The loops in the primitive's chart and the region they bound there (even-odd).

    Returns
    -------
    ch : houghcore.model.charts.Chart
    P : (n, 3) float64
        The loops' distinct vertices, in first-seen order.
    W : (n, 2) float64
        Their chart coordinates.
    rings : list of ((k, 2) float64, list of int)
        Each loop in the chart and its vertices' rows of ``P``.
    geom : shapely geometry
        The region: the symmetric difference of the loops' polygons.

    Raises
    ------
    ValueError
        The loops bound no region in any chart of the primitive.
    """
    import shapely

    ch = chart(p, loops)
    pts3: list[np.ndarray] = []
    index: dict[tuple[float, ...], int] = {}
    rings = []
    for lp in loops:
        w = ch.forward(lp)
        ids = []
        for q in lp:
            key = tuple(q.tolist())
            if key not in index:
                index[key] = len(pts3)
                pts3.append(q)
            ids.append(index[key])
        rings.append((w, ids))
    P = np.array(pts3)
    W = np.zeros((len(P), 2))
    for w, ids in rings:
        W[ids] = w
    geom = shapely.MultiPolygon()
    for w, _ in rings:
        ring = shapely.Polygon(w)
        if not ring.is_valid:
            ring = shapely.make_valid(ring)
        geom = geom.symmetric_difference(ring)
    return ch, P, W, rings, geom


#: A loop edge bows away from the surface when its midpoint's offset differs from its ends'
#: by more than this share of its length (a chord of an arc; a ruling of a cylinder does not).
BOW = 0.01


def _bowed(P, a, b, ch) -> np.ndarray:
    """Which loop edges ``P[a] - P[b]`` are chords the surface bows away from (:data:`BOW`)."""
    with np.errstate(all="ignore"):
        mid = 0.5 * (P[a] + P[b])
        off = [x - ch.inverse(ch.forward(x)) for x in (P[a], P[b], mid)]
    bow = np.linalg.norm(off[2] - 0.5 * (off[0] + off[1]), axis=1)
    return np.nan_to_num(bow, nan=np.inf) > BOW * np.linalg.norm(P[b] - P[a], axis=1)


def _skirt_spacing(P, boundary, reach: float, target: float) -> float:
    """``target``, or the coarser spacing at which the skirt's lattice (:func:`_skirt_points`:
    the points within ``reach`` and a row of the loops, either side) holds at most
    :data:`MAX_SKIRT_POINTS` points."""
    if not (reach > 0 and target > 0) or not boundary:
        return target
    a, b = np.array(sorted(boundary)).T
    length = float(np.linalg.norm(P[b] - P[a], axis=1).sum())
    cell = math.sqrt(3) / 2  # a triangular lattice's area per point, over the spacing squared
    return max(target, _band_spacing(2 * length, reach, MAX_SKIRT_POINTS / cell))


def _band_spacing(length: float, reach: float, n: float) -> float:
    """The spacing ``h`` at which a band ``length`` long and ``reach + h`` wide holds ``n``
    squares of side ``h``: the positive root of ``n h**2 - length h - length reach``."""
    return (length + math.sqrt(length * length + 4 * n * length * reach)) / (2 * n)


def _skirt_points(p, P, rim, boundary, target: float) -> Points:
    """Points of the plane ``p`` on a triangular lattice ``target`` apart, within the skirt of
    the loops (:data:`houghcore.model.skirt.SKIRT` times their largest offset ``rim``) of the
    loop edges' feet: the lattice is laid only over the squares of the skirt's width that the
    feet come near."""
    from scipy.spatial import cKDTree

    reach = SKIRT * float(np.linalg.norm(rim, axis=1).max(initial=0.0))
    if not (reach > 0 and target > 0) or not boundary:
        return np.zeros((0, 3))
    u, v = plane_basis(p.normal)
    a, b = np.array(sorted(boundary)).T
    ground = P - rim
    k = np.clip(np.ceil(4 * np.linalg.norm(ground[b] - ground[a], axis=1) / target), 1, 4096).astype(np.int64)
    row = np.repeat(np.arange(len(a)), k)
    t = ((np.arange(len(row)) - np.repeat(np.cumsum(k) - k, k)) / k[row])[:, None]
    feet = ground[a[row]] + t * (ground[b[row]] - ground[a[row]])
    fx, fy = feet @ u, feet @ v
    side = max(reach, target)  # a lattice coarser than the skirt is wide (_skirt_spacing): squares as coarse
    cells = np.unique(np.stack([np.floor(fx / side), np.floor(fy / side)], 1).astype(np.int64), axis=0)
    ring = np.array([[i, j] for i in (-1, 0, 1) for j in (-1, 0, 1)])
    cells = np.unique((cells[:, None, :] + ring).reshape(-1, 2), axis=0)
    n = max(1, math.ceil(side / target))
    gx, gy = np.meshgrid(np.arange(n) * target, np.arange(math.ceil(n * 2 / math.sqrt(3))) * target * math.sqrt(3) / 2)
    gx = gx + 0.5 * target * (np.arange(gx.shape[0]) % 2)[:, None]
    local = np.stack([gx.ravel(), gy.ravel()], 1)
    local = local[(local[:, 0] < side) & (local[:, 1] < side)]
    if len(cells) * len(local) > 5 * MAX_SKIRT_POINTS:
        return np.zeros((0, 3))
    xy = (cells[:, None, :] * side + local[None]).reshape(-1, 2)
    xy = xy[cKDTree(np.stack([fx, fy], 1)).query(xy)[0] < reach + target]  # and a row where it is faded out
    return p.offset * p.normal + xy[:, :1] * u + xy[:, 1:] * v


def _surface_points(p, loops, target: float, along: float | None = None) -> Points:
    """Points on the primitive about ``target`` apart (``along`` apart along its ruling), over
    the part of it the loops span."""
    return kind_of(p).surface_points(p, loops, target, along)


def _delaunay(
    p, geom, W, P, boundary: set, target: float, ch, tries: int = 4, *, guard: bool = False, rim=None, along=None
):
    """Delaunay of the loop vertices and surface points ``target`` apart inside them (``along``
    apart along the surface's ruling, when given), in the chart, when every loop edge is one of
    its edges (points in the way are dropped); None when that fails."""
    import shapely
    from scipy.spatial import Delaunay, QhullError, cKDTree

    if kind_of(p).flat and rim is not None:  # a flat patch needs points in its skirt only
        S = _skirt_points(p, P, rim, boundary, target)
    else:
        S = _surface_points(p, [P], target, along)
    if not len(S) or geom.is_empty:
        return None
    a = np.array([e[0] for e in boundary])
    b = np.array([e[1] for e in boundary])
    t = np.linspace(0, 1, 9)[:, None, None]
    near = cKDTree((P[a][None] * (1 - t) + P[b][None] * t).reshape(-1, 3))
    S = S[near.query(S)[0] > 0.5 * target]
    # nor inside a loop edge's diametral ball: a loop edge is a chord below the curved surface,
    # and a surface point close to it would stand on it as a fin (area, not shape)
    bowed = _bowed(P, a, b, ch) if guard else np.zeros(len(a), bool)
    if len(S) and bowed.any():
        mids, half = 0.5 * (P[a] + P[b]), 0.5 * np.linalg.norm(P[b] - P[a], axis=1)
        hits = cKDTree(S).query_ball_point(mids[bowed], half[bowed])
        inside_ball = np.zeros(len(S), bool)
        inside_ball[[i for h in hits for i in h]] = True
        S = S[~inside_ball]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        Ws = ch.forward(S)  # a sphere's pole goes to infinity
    fine = np.isfinite(Ws).all(axis=1)
    S, Ws = S[fine], Ws[fine]
    inside = shapely.contains_xy(geom, Ws[:, 0], Ws[:, 1])
    S, Ws = S[inside], Ws[inside]
    keep = np.ones(len(S), bool)
    lo, hi = a.astype(np.int64), b.astype(np.int64)  # the loop edges, as (min, max) pairs
    for _ in range(tries):
        allw = np.concatenate([W, Ws[keep]])
        try:
            tri = Delaunay(allw).simplices
        except (QhullError, ValueError):  # degenerate: too few or coplanar points
            return None
        e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1).astype(np.int64)
        n = len(allw)
        lost = ~np.isin(lo * n + hi, e[:, 0] * n + e[:, 1])  # one number per edge
        if not lost.any():
            cen = allw[tri].mean(axis=1)
            tri = tri[shapely.contains_xy(geom, cen[:, 0], cen[:, 1])]
            return allw, np.concatenate([P, S[keep]]), _ccw(allw, tri.astype(np.int64))
        i, j = lo[lost], hi[lost]
        c, r = 0.5 * (W[i] + W[j]), 0.5 * np.linalg.norm(W[i] - W[j], axis=1)
        rows = np.flatnonzero(keep)
        drop = np.zeros(len(rows), bool)
        if len(rows):
            hits = cKDTree(Ws[rows]).query_ball_point(c, 1.05 * r)
            drop[[h for hit in hits for h in hit]] = True
        if not drop.any():
            return None
        keep[rows[drop]] = False
    return None


def _ccw(W, F) -> Faces:
    a, b, c = W[F[:, 0]], W[F[:, 1]], W[F[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    F = F.copy()
    F[cross < 0] = F[cross < 0][:, ::-1]
    return F


def _refine(W, P, F, boundary: set, target: float, ch, *, guard: bool = False, ruling=None):
    """Bisect every interior edge longer than ``target`` (3-D chord; across the surface's
    ``ruling`` when it has one, along which chords are exact), red-green, until none is;
    an edge from a loop vertex only while it is longer than the bowed loop edges there too
    (:func:`_bowed`): such a loop edge is a chord below the curved surface, and midpoints
    lifted onto the surface close beside it would stand on it as fins, adding area, not shape."""
    rim = np.zeros(len(P))
    if boundary and guard:
        a, b = np.array(sorted(boundary)).T
        length = np.where(_bowed(P, a, b, ch), np.linalg.norm(P[a] - P[b], axis=1), 0.0)
        np.maximum.at(rim, a, length)
        np.maximum.at(rim, b, length)
    loop = np.array(sorted(boundary), np.int64).reshape(-1, 2)
    for _ in range(MAX_PASSES):
        x, y = np.concatenate([F[:, 0], F[:, 1], F[:, 2]]), np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
        n = np.int64(len(P))  # an edge (a, b), a < b, as the one integer a n + b: sorts as the pair
        keys, inv = np.unique(np.minimum(x, y) * n + np.maximum(x, y), return_inverse=True)
        uniq = np.stack([keys // n, keys % n], axis=1)
        inv = inv.reshape(-1)
        e = P[uniq[:, 0]] - P[uniq[:, 1]]
        if ruling is not None:
            e = e - np.outer(e @ ruling, ruling)
        length = np.linalg.norm(e, axis=1)
        fixed = np.zeros(len(keys), bool)  # a loop edge is never split (found in the sorted keys)
        lk = loop[:, 0] * n + loop[:, 1]
        at = np.minimum(np.searchsorted(keys, lk), len(keys) - 1)
        fixed[at[keys[at] == lk]] = True
        longest = np.maximum(rim[uniq[:, 0]], rim[uniq[:, 1]])
        split = (length > np.maximum(target, longest)) & ~fixed
        if not split.any():
            break
        mid = np.full(len(uniq), -1, np.int64)
        mid[split] = len(P) + np.arange(int(split.sum()))
        wm = 0.5 * (W[uniq[split, 0]] + W[uniq[split, 1]])
        W = np.concatenate([W, wm])
        P = np.concatenate([P, ch.inverse(wm)])
        rim = np.concatenate([rim, np.zeros(len(wm))])
        m = mid[inv].reshape(3, -1).T  # midpoint of edges (01, 12, 20) or -1
        F = _split(F, m)
    return W, P, F


def _split(F, m) -> Faces:
    """Red-green split of each triangle by its edge midpoints ``m`` (-1: edge not split)."""
    out = []
    s = (m >= 0).sum(1)
    out.append(F[s == 0])
    for r in range(3):  # rotate so the pattern is canonical
        a, b, c = F[:, r], F[:, (r + 1) % 3], F[:, (r + 2) % 3]
        m0, m1, m2 = m[:, r], m[:, (r + 1) % 3], m[:, (r + 2) % 3]
        one = (s == 1) & (m0 >= 0)  # each pattern's rows picked first: most triangles have none
        a1, b1, c1, k1 = a[one], b[one], c[one], m0[one]
        out += [np.stack([a1, k1, c1], 1), np.stack([k1, b1, c1], 1)]
        two = (s == 2) & (m2 < 0)
        a2, b2, c2, k0, k1 = a[two], b[two], c[two], m0[two], m1[two]
        out += [np.stack([k0, b2, k1], 1), np.stack([a2, k0, k1], 1), np.stack([a2, k1, c2], 1)]
    three = s == 3
    a, b, c = F[three, 0], F[three, 1], F[three, 2]
    m0, m1, m2 = m[three, 0], m[three, 1], m[three, 2]
    out += [np.stack(x, 1) for x in ((a, m0, m2), (m0, b, m1), (m2, m1, c), (m0, m1, m2))]
    return np.concatenate(out).astype(np.int64)


__all__ = ["MAX_PASSES", "domain", "patch"]

"""Exact unsigned distance from points to a triangle mesh, and closest points on triangles.

Owns the nearest-triangle search: each triangle in a local orthonormal frame, a bounding-box
hierarchy over the centroids and its depth-first, box-pruned query (numba kernels, compiled
once and cached on disk), behind :func:`point_to_mesh_distance`; the closest point of each
of a batch of triangles to a point (:func:`closest_points_on_triangles`); and the validation
of point and mesh arrays at the public boundary, which :mod:`houghcore.model.patches` and
:mod:`houghcore.assess.error` share.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from houghcore._threads import threads_for
from houghcore.typed import Faces, Float, Int, Points

_LEAF = 4  # triangles per leaf of the bounding-volume hierarchy
PARALLEL_MIN_POINTS = 2000  # fewer query points run on the calling thread (houghcore._threads)


# -- validation -------------------------------------------------------------------------------
def as_points(points) -> Points:
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return p.reshape(0, 3)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise ValueError(f"points must be a finite (n, 3) array, got shape {p.shape}")
    return p


def as_mesh(vertices, faces) -> tuple[Points, Faces]:
    v = as_points(vertices)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3) if np.size(faces) == 0 else np.asarray(faces, np.int64)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"face indices must lie in 0..{len(v) - 1}, got {f.min()}..{f.max()}")
    return v, f


def closest_points_on_triangles(triangles, point) -> Points:
    """(k, 3) closest point of each triangle (k, 3, 3) to ``point`` (3,) or (k, 3): Ericson's
    Voronoi regions (*Real-Time Collision Detection*, 5.1.5); zero-area triangles by their edges."""
    t = np.asarray(triangles, dtype=np.float64)
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    p = np.broadcast_to(np.asarray(point, dtype=np.float64), a.shape)
    ab, ac = b - a, c - a
    dot = lambda x, y: np.einsum("ij,ij->i", x, y)  # noqa: E731
    d1, d2, d3, d4 = dot(ab, p - a), dot(ac, p - a), dot(ab, p - b), dot(ac, p - b)
    d5, d6 = dot(ab, p - c), dot(ac, p - c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        s_ab, s_ac, s_bc = d1 / (d1 - d3), d2 / (d2 - d6), (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v, w = vb / (va + vb + vc), vc / (va + vb + vc)
        choices = [a, b, a + s_ab[:, None] * ab, c, a + s_ac[:, None] * ac, b + s_bc[:, None] * (c - b)]
        conditions = [
            (d1 <= 0) & (d2 <= 0),
            (d3 >= 0) & (d4 <= d3),
            (vc <= 0) & (d1 >= 0) & (d3 <= 0),
            (d6 >= 0) & (d5 <= d6),
            (vb <= 0) & (d2 >= 0) & (d6 <= 0),
            (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
        ]
        out = np.select([m[:, None] for m in conditions], choices, a + v[:, None] * ab + w[:, None] * ac)
    flat = ~(np.linalg.norm(np.cross(ab, ac), axis=1) > 0) | ~np.isfinite(out).all(axis=1)
    if flat.any():  # a segment or a point: the nearest edge point
        ends = [(a[flat], b[flat]), (b[flat], c[flat]), (c[flat], a[flat])]
        cands = []
        for x, y in ends:
            e = y - x
            ee = dot(e, e)
            s = np.clip(np.divide(dot(p[flat] - x, e), ee, out=np.zeros_like(ee), where=ee > 0), 0, 1)
            cands.append(x + s[:, None] * e)
        gap = np.stack([np.linalg.norm(q - p[flat], axis=1) for q in cands])
        out[flat] = np.stack(cands)[np.argmin(gap, axis=0), np.arange(flat.sum())]
    return out


# -- exact point-to-triangle-mesh distance ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Triangles:
    """Triangles in local frames, in the leaf order of a bounding-volume hierarchy.

    ``params`` rows: origin a (3), u (3), w (3), n (3), bx, cx, cy, 1/|ab|^2, 1/|bc|^2, 1/|ca|^2;
    in the orthonormal frame (u, w, n) at ``a`` the triangle is (0, 0), (bx, 0), (cx, cy) with
    ``ab`` its longest edge and cy >= 0, built by Gram-Schmidt from the edges so that it
    represents the triangle to rounding even when it is a sliver, a segment or a point.
    ``faces[i]`` is the input face of row ``i``; ``nodes`` are the hierarchy's arrays
    (first row, end row, first child or -1 (the second is the next node), box min (3), box
    max (3)).
    """

    params: Float
    faces: Int
    nodes: tuple


def _frames(t: Float) -> Float:
    """``Triangles.params`` of triangles ``t`` (m, 3, 3)."""
    edge = np.linalg.norm(t[:, [1, 2, 0]] - t, axis=2)  # |ab|, |bc|, |ca|
    t = np.take_along_axis(t, ((np.argmax(edge, axis=1)[:, None] + np.arange(3)) % 3)[:, :, None], axis=1)
    a, ab, ac = t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]  # ab is now the longest edge
    lab = np.linalg.norm(ab, axis=1)
    u = np.divide(ab, lab[:, None], out=np.tile([1.0, 0.0, 0.0], (len(t), 1)), where=lab[:, None] > 0)
    cx = np.einsum("ij,ij->i", ac, u)
    perp = ac - cx[:, None] * u
    perp -= np.einsum("ij,ij->i", perp, u)[:, None] * u  # twice: orthogonal even for slivers
    cy = np.linalg.norm(perp, axis=1)
    line = cy == 0
    if line.any():  # collinear: any plane through the line
        perp[line] = np.cross(u[line], np.eye(3)[np.argmin(np.abs(u[line]), axis=1)])
    w = perp / np.linalg.norm(perp, axis=1, keepdims=True)
    inv = [
        np.divide(1.0, s2, out=np.zeros_like(s2), where=s2 > 0)
        for s2 in (lab**2, (cx - lab) ** 2 + cy**2, cx**2 + cy**2)
    ]
    return np.column_stack([a, u, w, np.cross(u, w), lab, cx, cy, *inv])


def build_triangles(v: Points, f: Faces) -> Triangles:
    t = v[f]
    order, *nodes = _build(np.ascontiguousarray(t.mean(axis=1)), _LEAF)
    rows = t[order]
    lo, hi, left = nodes[0], nodes[1], nodes[2]
    bmin, bmax = _boxes(rows.min(axis=1), rows.max(axis=1), lo, hi, left, nodes[3])
    return Triangles(np.ascontiguousarray(_frames(rows)), order, (lo, hi, left, bmin, bmax))


def nearest_faces(tri: Triangles, points: Points) -> tuple[Float, Int]:
    """Exact distance and a closest face of every point."""
    if not len(points):
        return np.zeros(0), np.zeros(0, np.int64)
    with threads_for(len(points), PARALLEL_MIN_POINTS):
        d2, row = _query(np.ascontiguousarray(points, dtype=np.float64), tri.params, *tri.nodes)
    return np.sqrt(d2), tri.faces[row]


@njit(cache=True, nogil=True)
def _build(centroids, leaf):
    """Median-split hierarchy over the centroids: the row order and, per node (parents before
    children), its row range ``[lo, hi)`` and children (-1 for a leaf)."""
    m = len(centroids)
    order = np.arange(m)
    cap = 2 * m + 1
    lo, hi = np.zeros(cap, np.int64), np.zeros(cap, np.int64)
    left, right = np.full(cap, -1, np.int64), np.full(cap, -1, np.int64)
    hi[0] = m
    low, high, key = np.empty(3), np.empty(3), np.empty(m)
    count, node = 1, 0
    while node < count:
        a, b = lo[node], hi[node]
        if b - a > leaf:
            for k in range(3):
                low[k], high[k] = np.inf, -np.inf
            for i in range(a, b):
                for k in range(3):
                    x = centroids[order[i], k]
                    low[k], high[k] = min(low[k], x), max(high[k], x)
            axis, widest = 0, -1.0
            for k in range(3):
                if high[k] - low[k] > widest:
                    axis, widest = k, high[k] - low[k]
            for i in range(a, b):
                key[i - a] = centroids[order[i], axis]
            span = order[a:b].copy()
            sort = np.argsort(key[: b - a], kind="mergesort")
            for i in range(b - a):
                order[a + i] = span[sort[i]]
            mid = (a + b) // 2
            left[node], right[node] = count, count + 1
            lo[count], hi[count], lo[count + 1], hi[count + 1] = a, mid, mid, b
            count += 2
        node += 1
    return order, lo[:count], hi[:count], left[:count], right[:count]


@njit(cache=True, nogil=True)
def _boxes(tmin, tmax, lo, hi, left, right):
    """Bounding box of every node (children come after their parent)."""
    bmin, bmax = np.empty((len(lo), 3)), np.empty((len(lo), 3))
    for node in range(len(lo) - 1, -1, -1):
        for k in range(3):
            if left[node] < 0:
                low, high = tmin[lo[node], k], tmax[lo[node], k]
                for r in range(lo[node] + 1, hi[node]):
                    if tmin[r, k] < low:
                        low = tmin[r, k]
                    if tmax[r, k] > high:
                        high = tmax[r, k]
                bmin[node, k], bmax[node, k] = low, high
            else:
                bmin[node, k] = min(bmin[left[node], k], bmin[right[node], k])
                bmax[node, k] = max(bmax[left[node], k], bmax[right[node], k])
    return bmin, bmax


@njit(cache=True, inline="always")
def _box_sq(bmin, bmax, node, x, y, z):
    dx = max(bmin[node, 0] - x, 0.0, x - bmax[node, 0])
    dy = max(bmin[node, 1] - y, 0.0, y - bmax[node, 1])
    dz = max(bmin[node, 2] - z, 0.0, z - bmax[node, 2])
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, inline="always")
def _seg_sq(x, y, x0, y0, ex, ey, inv):
    s = min(max(((x - x0) * ex + (y - y0) * ey) * inv, 0.0), 1.0)
    return (x - x0 - s * ex) ** 2 + (y - y0 - s * ey) ** 2


@njit(cache=True, inline="always")
def _triangle_sq(t, px, py, pz, best):
    """Squared distance from a point to the triangle of ``params`` row ``t``: the offset along
    its normal, and in its plane 0 inside the triangle or the nearest of its three edges; or
    ``best`` untouched once the offset alone is no nearer (the sum of it and the in-plane
    part, both not negative, rounds to no less than it: a triangle skipped so could not
    have beaten ``best``)."""
    dx, dy, dz = px - t[0], py - t[1], pz - t[2]
    z = dx * t[9] + dy * t[10] + dz * t[11]
    if z * z >= best:
        return best
    x = dx * t[3] + dy * t[4] + dz * t[5]
    y = dx * t[6] + dy * t[7] + dz * t[8]
    bx, cx, cy = t[12], t[13], t[14]
    if cy > 0 and y >= 0 and (cx - bx) * y - cy * (x - bx) >= 0 and cy * x - cx * y >= 0:
        return z * z
    e = min(
        _seg_sq(x, y, 0.0, 0.0, bx, 0.0, t[15]),
        _seg_sq(x, y, bx, 0.0, cx - bx, cy, t[16]),
        _seg_sq(x, y, cx, cy, -cx, -cy, t[17]),
    )
    return z * z + e


@njit(cache=True, inline="always")  # in each kernel's loop: called, it cost 30 % more (13 k points)
def _search(x, y, z, stop, params, lo, hi, left, bmin, bmax, stack, gap):
    """Depth-first, nearer child first, pruned by box distance: the squared distance to the
    nearest triangle row and that row, or (``stop >= 0``) the first found within ``stop`` (as
    :func:`nearest_faces` rounds it: the square root of the square). ``stack`` and ``gap``
    (the box distance of each stacked node, as it was found when pushed) are scratch space
    of the caller, reused from point to point."""
    stack[0], gap[0], top = 0, _box_sq(bmin, bmax, 0, x, y, z), 1
    best, arg = np.inf, -1
    while top:
        top -= 1
        node = stack[top]
        if gap[top] >= best:
            continue
        a = left[node]
        if a < 0:
            for r in range(lo[node], hi[node]):
                d = _triangle_sq(params[r], x, y, z, best)
                if d < best:
                    best, arg = d, r
                    if stop >= 0 and np.sqrt(best) <= stop:
                        return best, arg
            continue
        b = a + 1  # the two children of a node are consecutive (_build)
        da, db = _box_sq(bmin, bmax, a, x, y, z), _box_sq(bmin, bmax, b, x, y, z)
        if da > db:
            a, b, da, db = b, a, db, da
        if db < best:
            stack[top], gap[top] = b, db
            top += 1
        if da < best:
            stack[top], gap[top] = a, da
            top += 1
    return best, arg


_CHUNK = 64  # points a kernel thread takes at a time, sharing one scratch stack


@njit(cache=True, parallel=True, nogil=True)
def _query(points, params, lo, hi, left, bmin, bmax):
    """The exact nearest triangle row of each point (:func:`_search` to the end)."""
    n = len(points)
    best_sq, best_row = np.empty(n), np.empty(n, np.int64)
    for c in prange((n + _CHUNK - 1) // _CHUNK):
        stack, gap = np.empty(128, np.int64), np.empty(128)
        for i in range(c * _CHUNK, min(n, (c + 1) * _CHUNK)):
            best_sq[i], best_row[i] = _search(
                points[i, 0], points[i, 1], points[i, 2], -1.0, params, lo, hi, left, bmin, bmax, stack, gap
            )
    return best_sq, best_row


def within_distance(tri: Triangles, points: Points, bound: float) -> bool:
    """Whether every point lies within ``bound`` of the triangles: ``nearest_faces(tri,
    points)[0].max() <= bound`` to the bit, at less cost (:func:`beyond`)."""
    return not len(beyond(tri, points, bound)[0])


def beyond(tri: Triangles, points: Points, bound: float) -> tuple[Int, Float]:
    """The points farther than ``bound`` from the triangles and their distances: those of
    ``d = nearest_faces(tri, points)[0]`` where ``d > bound``, to the bit, at less cost. Each
    point's search is :func:`nearest_faces`' own, stopped once the nearest so far is within
    ``bound`` (the nearest found later is no farther), so only a point beyond it is searched
    to the end, and its distance is the one the whole search finds."""
    if not len(points):
        return np.zeros(0, np.int64), np.zeros(0)
    with threads_for(len(points), PARALLEL_MIN_POINTS):
        d = np.sqrt(_within(np.ascontiguousarray(points, dtype=np.float64), float(bound), tri.params, *tri.nodes))
    past = np.flatnonzero(d > bound)
    return past, d[past]


@njit(cache=True, parallel=True, nogil=True)
def _within(points, bound, params, lo, hi, left, bmin, bmax):
    """:func:`_search` of each point, stopped at the first triangle within ``bound``: the
    squared distance it stopped at."""
    n = len(points)
    out = np.empty(n)
    for c in prange((n + _CHUNK - 1) // _CHUNK):
        stack, gap = np.empty(128, np.int64), np.empty(128)
        for i in range(c * _CHUNK, min(n, (c + 1) * _CHUNK)):
            out[i], _ = _search(
                points[i, 0], points[i, 1], points[i, 2], bound, params, lo, hi, left, bmin, bmax, stack, gap
            )
    return out


def point_to_mesh_distance(points, vertices, faces, *, return_faces: bool = False):
    """Exact unsigned distance from points to a triangle mesh (closest point on its triangles).

    Parameters
    ----------
    points : (n, 3) float
    vertices : (v, 3) float
    faces : (m, 3) int
        At least one face; degenerate (zero-area) faces are segments or points.
    return_faces : bool
        Also return the index of a closest face of each point.

    Returns
    -------
    distance : (n,) float64
    face : (n,) int64
        Only with ``return_faces``.

    Notes
    -----
    Each triangle is expressed in a local orthonormal frame (its plane and normal), so the
    distance is the normal offset combined with the exact 2-D distance to the triangle (to
    rounding, slivers and degenerate faces included). A bounding-box hierarchy (median splits
    of the centroids) is searched depth-first, nearer box first, and a box is skipped only
    when it is no nearer than the best triangle so far, so the result is the exact minimum;
    the cost grows with the points' distance from the surface (a point ``D`` away has every
    triangle within about ``sqrt(2 D h)`` of its foot to look at, ``h`` the triangle size).
    Points run in parallel (numba threads); the result does not depend on the thread count.
    """
    p = as_points(points)
    v, f = as_mesh(vertices, faces)
    if not len(f):
        raise ValueError("the mesh has no faces")
    d, face = nearest_faces(build_triangles(v, f), p)
    return (d, face) if return_faces else d


__all__ = ["beyond", "closest_points_on_triangles", "point_to_mesh_distance", "within_distance"]

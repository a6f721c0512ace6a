"""Tessellate a primitive inside its boundary loops: a 2-D chart of its surface, a
constrained Delaunay triangulation of the loops there, edge bisection to the density, lift.

Each chart is conformal (angles kept, so well-shaped triangles stay well shaped), keeps the
orientation of the primitive's outside and maps the region to a bounded domain:

- plane: in-plane coordinates;
- cylinder: ``exp(-h / r) (cos a, sin a)`` (angle about the axis, height): a band is an annulus;
- cone: ``s ** (-1 / sin alpha) (cos a, sin a)`` (slant distance from the apex);
- sphere: the stereographic projection from a pole outside the region;
- torus: ``exp(sigma(psi)) (cos phi, sin phi)``, the tube angle ``psi`` cut where no loop is.

The loops' vertices are kept exactly (the same coordinates as in the file) and the loops'
edges are never split, so the patch meets its neighbours edge to edge: on curved kinds the
chart's Delaunay triangulation of the loop vertices and of surface points about
``2 pi r / segments`` apart inside them is used when every loop edge is one of its edges
(points in a missing edge's way are dropped, a few times), else shapely's constrained
Delaunay triangulation of the loops (it adds no point) refined by bisecting interior edges. The
region is the inside of the loops by the even-odd rule; for the sphere and the torus, whose
charts could hold either side, it is the side on the loops' left (their orientation,
:mod:`houghcore.loops`).
"""
from __future__ import annotations

import math

import numpy as np

from .loops import outward
from .primitives import plane_basis
from .typed import Faces, Points

#: Widest range of log-radius a cylinder's chart spans (beyond it the chart is stretched
#: along the axis, no longer conformal: the radii would span more than double precision holds).
CHART_SPAN = 6.0
#: Most bisection passes (each halves the longest interior edges).
MAX_PASSES = 12


class Chart:
    """``forward(points) -> (n, 2)`` and ``inverse(w) -> (n, 3)`` of one primitive, made
    orientation-preserving for its outside on construction."""

    def __init__(self, prim, forward, inverse, probe) -> None:
        self.forward_raw, self.inverse_raw, self.sign = forward, inverse, 1.0
        p = np.asarray(probe, np.float64).reshape(1, 3)
        o = outward(prim, p)[0]
        o = o / np.linalg.norm(o)
        t1, t2 = plane_basis(o)
        eps = 1e-6 * max(1.0, float(np.linalg.norm(p)))
        w0, w1, w2 = forward(p)[0], forward(p + eps * t1)[0], forward(p + eps * t2)[0]
        d1, d2 = w1 - w0, w2 - w0
        if d1[0] * d2[1] - d1[1] * d2[0] < 0:
            self.sign = -1.0

    def forward(self, points) -> np.ndarray:
        w = self.forward_raw(np.asarray(points, np.float64).reshape(-1, 3))
        return w * np.array([1.0, self.sign])

    def inverse(self, w) -> Points:
        return self.inverse_raw(np.asarray(w, np.float64).reshape(-1, 2) * np.array([1.0, self.sign]))


def _axial(points, origin, axis):
    u, v = plane_basis(axis)
    d = np.asarray(points, np.float64) - origin
    return np.arctan2(d @ v, d @ u), d @ axis, u, v


def _plane_chart(p, probe) -> Chart:
    u, v = plane_basis(p.normal)
    c = p.offset * p.normal
    return Chart(p, lambda x: np.stack([(x - c) @ u, (x - c) @ v], 1),
                 lambda w: c + w[:, :1] * u + w[:, 1:] * v, probe)


def _cylinder_chart(p, probe, loops) -> Chart:
    a, o = p.axis, p.axis_point
    h = np.concatenate([(lp - o) @ a for lp in loops])
    hm = 0.5 * float(h.min() + h.max())
    r = p.radius * max(1.0, float(h.max() - h.min()) / (p.radius * CHART_SPAN))   # a long part: not conformal

    def fwd(x):
        ang, h, _, _ = _axial(x, o, a)
        rho = np.exp(-(h - hm) / r)
        return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

    def inv(w):
        u, v = plane_basis(a)
        ang = np.arctan2(w[:, 1], w[:, 0])
        h = hm - r * np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300))
        return o + h[:, None] * a + p.radius * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)

    return Chart(p, fwd, inv, probe)


def _cone_chart(p, probe, loops) -> Chart:
    s_al, c_al, a, o = math.sin(p.half_angle), math.cos(p.half_angle), p.axis, p.apex
    s = np.concatenate([(lp - o) @ a for lp in loops]) / c_al
    sref = float(np.sqrt(max(s.min(), 1e-12 * s.max()) * s.max())) if s.max() > 0 else 1.0
    span = math.log(max(s.max(), 1e-300) / max(s.min(), 1e-12 * s.max(), 1e-300))
    k = min(1.0 / s_al, CHART_SPAN / span) if span > 0 else 1.0 / s_al   # a slender cone: not conformal

    def fwd(x):
        ang, t, _, _ = _axial(x, o, a)
        rho = (np.maximum(t / c_al, 0) / sref) ** k
        return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

    def inv(w):
        u, v = plane_basis(a)
        ang = np.arctan2(w[:, 1], w[:, 0])
        s = sref * np.hypot(w[:, 0], w[:, 1]) ** (1 / k)
        return o + (s * c_al)[:, None] * a + (s * s_al)[:, None] * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)

    return Chart(p, fwd, inv, probe)


def _sphere_chart(p, probe, n) -> Chart:
    c, r = p.center, p.radius
    u, v = plane_basis(n)

    def fwd(x):
        d = x - c
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        den = 1 + d @ n
        return np.stack([d @ u, d @ v], 1) / den[:, None]

    def inv(w):
        q = (w * w).sum(1)
        xn = (1 - q) / (1 + q)
        return c + r * ((2 * w[:, :1] / (1 + q)[:, None]) * u + (2 * w[:, 1:] / (1 + q)[:, None]) * v + xn[:, None] * n)

    return Chart(p, fwd, inv, probe)


def _torus_chart(p, probe, cut) -> Chart:
    big, small, a, o = p.major_radius, p.minor_radius, p.axis, p.center
    tau = np.linspace(0, 2 * np.pi, 4097)
    dens = small / (big + small * np.cos(cut + tau))
    sigma = np.concatenate([[0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(tau))])

    def angles(x):
        phi, t, u, v = _axial(x, o, a)
        d = x - o
        radial = d - t[:, None] * a
        rho = np.linalg.norm(radial, axis=1)
        psi = np.arctan2(t, rho - big)
        return phi, np.mod(psi - cut, 2 * np.pi)

    def fwd(x):
        phi, psi = angles(x)
        e = np.exp(np.interp(psi, tau, sigma))
        return np.stack([e * np.cos(phi), e * np.sin(phi)], 1)

    def inv(w):
        u, v = plane_basis(a)
        phi = np.arctan2(w[:, 1], w[:, 0])
        psi = cut + np.interp(np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300)), sigma, tau)
        ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        return o + (big + small * np.cos(psi))[:, None] * ring + (small * np.sin(psi))[:, None] * a

    ch = Chart(p, fwd, inv, probe)
    ch.angles = angles
    return ch


def _signed_area(w) -> float:
    x, y = w[:, 0], w[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _chart(p, loops) -> Chart:
    probe = loops[0][0]
    k = p.kind
    if k == "plane":
        return _plane_chart(p, probe)
    if k == "cylinder":
        return _cylinder_chart(p, probe, loops)
    if k == "cone":
        return _cone_chart(p, probe, loops)
    if k == "sphere":
        m = np.concatenate(loops).mean(axis=0) - p.center
        n = m / np.linalg.norm(m) if np.linalg.norm(m) > 1e-9 * p.radius else outward(p, probe[None])[0] / p.radius
        for cand in (n, -n):
            ch = _sphere_chart(p, probe, cand)
            if sum(_signed_area(ch.forward(lp)) for lp in loops) > 0:
                return ch
        raise ValueError("a sphere's loops bound no region on it")
    if k == "torus":
        probe_ch = _torus_chart(p, probe, 0.0)
        psi = np.sort(np.concatenate([probe_ch.angles(lp)[1] for lp in loops]))
        gaps = np.diff(np.concatenate([psi, [psi[0] + 2 * np.pi]]))
        for g in np.argsort(-gaps)[:4]:
            cut = float(psi[g] + 0.5 * gaps[g])
            ch = _torus_chart(p, probe, cut)
            if sum(_signed_area(ch.forward(lp)) for lp in loops) > 0:
                return ch
        raise ValueError("a torus's loops bound no region on it that does not wrap round the tube")
    raise ValueError(f"cannot tessellate a {k} inside loops")


def _scale(p, loops) -> float:
    """The smallest radius of curvature of the primitive over its loops (inf for a plane)."""
    k = p.kind
    if k == "sphere":
        return p.radius
    if k == "cylinder":
        return p.radius
    if k == "torus":
        return p.minor_radius
    if k == "cone":
        t = np.concatenate([(lp - p.apex) @ p.axis for lp in loops]) if loops else np.array([p.t1])
        return max(float(np.max(t)) * math.tan(p.half_angle) * 0.25, float(np.min(np.maximum(t, 0))) * math.tan(p.half_angle))
    return math.inf


def _whole(p, segments: int) -> tuple[Points, Faces]:
    """A primitive without loops: its whole surface (a plane's outline when it has one)."""
    step = 2 * math.pi / segments
    if p.kind == "sphere":
        return p.tessellate(int(min(7, max(1, math.ceil(math.log2(1.05 / step))))))
    if p.kind == "torus":
        return p.tessellate(max(8, math.ceil(segments * (p.major_radius + p.minor_radius) / p.minor_radius)), segments)
    if p.kind == "plane":
        if not p.bounded:
            return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
        return patch(p, [p.outline], segments)
    if p.kind == "cone":
        return p.tessellate(segments, max(1, math.ceil((p.t1 - p.t0) / (step * max(p.radius_at(p.t1), 1e-12)))))
    return p.tessellate(segments)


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
    ch = _chart(p, loops)
    pts3, index = [], {}
    rings = []
    for lp in loops:
        w = ch.forward(lp)
        ids = []
        for q, wq in zip(lp, w):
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
    lookup = {tuple(W[i].tolist()): i for i in range(len(W))}
    geom = shapely.MultiPolygon()
    for w, _ in rings:
        ring = shapely.Polygon(w)
        if not ring.is_valid:
            ring = shapely.make_valid(ring)
        geom = geom.symmetric_difference(ring)
    tris = []
    for g in getattr(geom, "geoms", [geom]):
        if g.geom_type != "Polygon" or g.is_empty:
            continue
        for t in shapely.constrained_delaunay_triangles(g).geoms:
            c = np.asarray(t.exterior.coords)[:3]
            ids = [lookup.get(tuple(x.tolist())) for x in c]
            if None in ids:
                raise ValueError(f"a {p.kind}'s loops cross each other")
            tris.append(ids)
    if not tris:
        raise ValueError(f"a {p.kind}'s loops bound no region")
    F = np.array(tris, np.int64)
    F = _ccw(W, F)
    boundary = set()
    for _, ids in rings:
        for a, b in zip(ids, ids[1:] + ids[:1]):
            boundary.add((min(a, b), max(a, b)))
    target = 2 * math.pi * _scale(p, loops) / segments
    if math.isfinite(target):
        got = _delaunay(p, geom, W, P, boundary, target, ch)
        if got is not None:
            W, P, F = got
        W, P, F = _refine(W, P, F, boundary, 2 * target if got is not None else target, ch.inverse)
    return P, F


def _surface_points(p, loops, target: float) -> Points:
    """Points on the primitive about ``target`` apart, over the part of it the loops span."""
    def rings(radii, heights, origin, axis):
        u, v = plane_basis(axis)
        out = []
        for rad, h in zip(radii, heights):
            k = max(3, math.ceil(2 * math.pi * rad / target))
            phi = 2 * np.pi * (np.arange(k) + 0.5 * (len(out) % 2)) / k
            out.append(origin + h * axis + rad * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
        return np.concatenate(out) if out else np.zeros((0, 3))

    if p.kind == "sphere":
        sub = int(min(7, max(1, math.ceil(math.log2(1.05 * p.radius / target)))))
        return p.tessellate(sub)[0]
    if p.kind == "cylinder":
        h = np.concatenate([(lp - p.axis_point) @ p.axis for lp in loops])
        hs = np.arange(h.min() + 0.5 * target, h.max(), target)
        return rings(np.full(len(hs), p.radius), hs, p.axis_point, p.axis)
    if p.kind == "cone":
        t = np.concatenate([(lp - p.apex) @ p.axis for lp in loops])
        ts = np.arange(0.5 * target, t.max(), target * math.cos(p.half_angle))
        return rings(ts * math.tan(p.half_angle), ts, p.apex, p.axis)
    if p.kind == "torus":
        k = max(3, math.ceil(2 * math.pi * p.minor_radius / target))
        psi = 2 * np.pi * np.arange(k) / k
        u, v = plane_basis(p.axis)
        out = []
        for q in psi:
            rad = p.major_radius + p.minor_radius * math.cos(q)
            n = max(3, math.ceil(2 * math.pi * rad / target))
            phi = 2 * np.pi * np.arange(n) / n
            out.append(p.center + p.minor_radius * math.sin(q) * p.axis
                       + rad * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
        return np.concatenate(out)
    return np.zeros((0, 3))


def _delaunay(p, geom, W, P, boundary: set, target: float, ch, tries: int = 4):
    """Delaunay of the loop vertices and surface points ``target`` apart inside them, in the
    chart, when every loop edge is one of its edges (points in the way are dropped); None
    when that fails."""
    import shapely
    from scipy.spatial import Delaunay, cKDTree

    S = _surface_points(p, [P], target)
    if not len(S) or geom.is_empty:
        return None
    a = np.array([e[0] for e in boundary])
    b = np.array([e[1] for e in boundary])
    t = np.linspace(0, 1, 9)[:, None, None]
    near = cKDTree((P[a][None] * (1 - t) + P[b][None] * t).reshape(-1, 3))
    S = S[near.query(S)[0] > 0.5 * target]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        Ws = ch.forward(S)                                  # a sphere's pole goes to infinity
    fine = np.isfinite(Ws).all(axis=1)
    S, Ws = S[fine], Ws[fine]
    inside = shapely.contains_xy(geom, Ws[:, 0], Ws[:, 1])
    S, Ws = S[inside], Ws[inside]
    keep = np.ones(len(S), bool)
    for _ in range(tries):
        allw = np.concatenate([W, Ws[keep]])
        try:
            tri = Delaunay(allw).simplices
        except Exception:
            return None
        e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
        have = set(map(tuple, e.tolist()))
        missing = [(i, j) for i, j in boundary if (i, j) not in have]
        if not missing:
            cen = allw[tri].mean(axis=1)
            tri = tri[shapely.contains_xy(geom, cen[:, 0], cen[:, 1])]
            return allw, np.concatenate([P, S[keep]]), _ccw(allw, tri.astype(np.int64))
        i, j = np.array(missing).T
        c, r = 0.5 * (W[i] + W[j]), 0.5 * np.linalg.norm(W[i] - W[j], axis=1)
        rows = np.flatnonzero(keep)
        d = np.linalg.norm(Ws[rows][:, None, :] - c[None], axis=2) if len(rows) else np.zeros((0, len(c)))
        drop = (d < 1.05 * r[None]).any(axis=1)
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


def _refine(W, P, F, boundary: set, target: float, lift):
    """Bisect every interior edge longer than ``target`` (3-D chord), red-green, until none is."""
    for _ in range(MAX_PASSES):
        e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        key = np.sort(e, axis=1)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        length = np.linalg.norm(P[uniq[:, 0]] - P[uniq[:, 1]], axis=1)
        fixed = np.array([(int(a), int(b)) in boundary for a, b in uniq], bool)
        split = (length > target) & ~fixed
        if not split.any():
            break
        mid = np.full(len(uniq), -1, np.int64)
        mid[split] = len(P) + np.arange(int(split.sum()))
        wm = 0.5 * (W[uniq[split, 0]] + W[uniq[split, 1]])
        W = np.concatenate([W, wm])
        P = np.concatenate([P, lift(wm)])
        m = mid[inv].reshape(3, -1).T                     # midpoint of edges (01, 12, 20) or -1
        F = _split(F, m)
    return W, P, F


def _split(F, m) -> Faces:
    """Red-green split of each triangle by its edge midpoints ``m`` (-1: edge not split)."""
    out = []
    s = (m >= 0).sum(1)
    out.append(F[s == 0])
    for r in range(3):                                    # rotate so the pattern is canonical
        Fr, mr = np.roll(F, -r, axis=1), np.roll(m, -r, axis=1)
        a, b, c = Fr[:, 0], Fr[:, 1], Fr[:, 2]
        m0, m1, m2 = mr[:, 0], mr[:, 1], mr[:, 2]
        one = (s == 1) & (m0 >= 0)
        out += [np.stack([a, m0, c], 1)[one], np.stack([m0, b, c], 1)[one]]
        two = (s == 2) & (m2 < 0)
        out += [np.stack([m0, b, m1], 1)[two], np.stack([a, m0, m1], 1)[two], np.stack([a, m1, c], 1)[two]]
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    m0, m1, m2 = m[:, 0], m[:, 1], m[:, 2]
    three = s == 3
    out += [np.stack(x, 1)[three] for x in ((a, m0, m2), (m0, b, m1), (m2, m1, c), (m0, m1, m2))]
    return np.concatenate(out).astype(np.int64)


__all__ = ["Chart", "patch"]

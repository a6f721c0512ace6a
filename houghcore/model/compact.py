"""Compact loops: the primitives' boundary loops simplified within the budget, the same on
both sides of every boundary, before they are written.

A loop written vertex for vertex costs a ``v`` line and a token per vertex of the input's
boundary, however finely the exporter cut it: a bore of 64 facets costs 64 ``v`` lines where a
decimation of the same part keeps 8. :func:`compact_loops` drops the loop vertices that lie
within the tolerance of the chord of their neighbours (the longest chords within it, walked
along each run of a loop between two *anchors*, :func:`longest_chords`), so a straight run
is written by its ends and an arc by as few chords as the tolerance allows.

*The same on both sides.* A boundary between two primitives is written in both their loops;
the two must keep the same vertices, or ``decode`` would open a crack between the patches. A
vertex is dropped or kept once for the whole file (a mask over the working vertices): an
*anchor* is kept always, and a run between anchors is the same run, reversed, in the other
loop that has it, so simplifying it in a canonical direction (from its smaller end) gives the
same vertices for both.

*Anchors.* A vertex stays where the boundary changes neighbour: where three or more of the
primitives, the faces no primitive takes (``rest``, a neighbour like a primitive: the hybrid's
decimated rest follows the loops, :func:`follow`) and the mesh's open border meet; where a
loop passes twice (a pinch); and every vertex the caller ``locked`` (one whose collapse would
flip a face of the rest). A
loop with fewer than two anchors (a hole's rim between a plane and its bore) gets canonical
ones, the same from either side: its smallest vertex index, the vertex farthest from it and
the one farthest from the line of those two.

*Sound.* A primitive whose simplified loops no longer make simple, disjoint polygons in its
chart nested as before (two holes' chords crossing, a sliver collapsing, a hole left outside
a bump its outer loop lost) keeps its loops whole: its vertices
are locked and every run is simplified again, so its neighbours keep them too.
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Bool, Points

#: Rounds of "lock the loops of a primitive whose simplified loops cross" before all are kept.
ROUNDS = 4


def longest_chords(points: Points, tolerance: float) -> Bool:
    """Which points of the open polyline ``points`` a greedy walk keeps at ``tolerance``: from
    each kept point the farthest next point whose chord passes within ``tolerance`` (3-D) of
    every point between (both ends always). On an arc it spaces the chords evenly, as few as
    the tolerance allows (Douglas-Peucker, splitting at the worst point, keeps more: plate_holes'
    hybrid at half the share was 19,615 B with it, 18,088 B with this walk)."""
    p = np.asarray(points, np.float64)
    n = len(p)
    keep = np.zeros(n, bool)
    if not n:
        return keep
    keep[[0, n - 1]] = True
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and _within(p[i], p[j + 1], p[i + 1 : j + 1], tolerance):
            j += 1
        keep[j] = True
        i = j
    return keep


def _within(a, b, between, tolerance: float) -> bool:
    seg = b - a
    rel = between - a
    ll = float(seg @ seg)
    t = np.clip(rel @ seg / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(rel))
    return bool(np.all(np.linalg.norm(rel - t[:, None] * seg, axis=1) <= tolerance))


def _anchors(loops, n: int, locked: Bool, border: Bool, rest: Bool) -> Bool:
    """Vertices where the boundary changes neighbour (see the module notes)."""
    owners = np.zeros(n, np.int64)  # primitives whose loops pass through each vertex
    anchor = np.asarray(locked, bool).copy()
    for pl in loops:
        ids = np.concatenate(pl) if pl else np.zeros(0, np.int64)
        u, c = np.unique(ids, return_counts=True)
        owners[u] += 1
        anchor[u[c > 1]] = True  # a pinch: twice in one primitive's loops
    anchor |= owners + (np.asarray(locked, bool) | rest).astype(np.int64) + np.asarray(border, np.int64) >= 3
    return anchor


def _canonical(lp, v) -> np.ndarray:
    """Three vertices of a loop without anchors that either side finds alike."""
    a = int(lp.min())
    d = np.linalg.norm(v[lp] - v[a], axis=1)
    b = int(lp[np.lexsort((lp, -d))[0]])
    seg = v[b] - v[a]
    rel = v[lp] - v[a]
    ll = float(seg @ seg)
    t = rel @ seg / ll if ll > 0 else np.zeros(len(lp))
    off = np.linalg.norm(rel - t[:, None] * seg, axis=1)
    c = int(lp[np.lexsort((lp, -off))[0]])
    return np.array([a, b, c], np.int64)


def _simplify(loops, v, anchor: Bool, tolerance) -> Bool:
    """The kept-vertex mask: the anchors and what :func:`longest_chords` keeps of every run."""
    keep = anchor.copy()
    for pl in loops:
        for lp in pl:
            if np.count_nonzero(anchor[lp]) < 2:
                keep[_canonical(lp, v)] = True
    fixed = keep.copy()
    for pl in loops:
        for lp in pl:
            at = np.flatnonzero(fixed[lp])
            if len(at) < 2:
                continue
            rolled = np.roll(lp, -int(at[0]))
            at = np.append(at - at[0], len(lp))
            for s, e in zip(at[:-1], at[1:]):
                run = rolled[np.arange(s, e + 1) % len(lp)]
                if len(run) < 3:
                    continue
                forward = run[0] < run[-1] or (run[0] == run[-1] and run[1] < run[-2])
                r = run if forward else run[::-1]
                t = float(np.min(tolerance[r])) if np.ndim(tolerance) else float(tolerance)
                if t > 0:
                    keep[r[longest_chords(v[r], t)]] = True
                else:
                    keep[r] = True
    return keep


def _nesting(rings) -> list:
    """Which rings hold which (a point of ring ``j`` inside ring ``i``), pair by pair."""
    import shapely

    polys = [shapely.Polygon(r) for r in rings]
    return [
        [i != j and polys[i].contains(shapely.Point(rings[j].coords[0])) for j in range(len(rings))]
        for i in range(len(rings))
    ]


def _sound(prim, loops, whole, v, charts: dict | None = None, key=None) -> bool:
    """Whether the compact ``loops`` (vertex indices) of a primitive are simple, disjoint
    polygons of three or more vertices in its chart, nested as its ``whole`` loops are.
    ``charts``: the charts made so far, by ``key`` (a primitive's chart is that of its whole
    loops, the same in every round of :func:`compact_loops`)."""
    import shapely

    from houghcore.model.charts import chart

    if any(len(lp) < 3 for lp in loops):
        return False
    try:
        charts = {} if charts is None else charts
        if key not in charts:
            charts[key] = chart(prim, [v[lp] for lp in whole])
        ch = charts[key]
        rings = [shapely.LinearRing(ch.forward(v[lp])) for lp in loops]
        if not all(r.is_valid and r.is_simple for r in rings):
            return False
        for i in range(len(rings)):
            for j in range(i + 1, len(rings)):
                if rings[i].intersects(rings[j]):
                    return False
        if len(rings) < 2:
            return True
        return _nesting(rings) == _nesting([shapely.LinearRing(ch.forward(v[lp])) for lp in whole])
    except (ValueError, shapely.errors.GEOSException):
        return False


def compact_loops(primitives, loops, vertices, locked, tolerance, *, border=None, rest=None) -> list:
    """The loops of ``primitives`` simplified within ``tolerance``, the same on both sides of
    every boundary (see the module notes).

    Parameters
    ----------
    primitives : sequence
    loops : list of list of (k,) int
        Each primitive's loops on the working vertices (:func:`houghcore.model.loops.primitive_loops`).
    vertices : (n, 3) float64
        The working vertices.
    locked : (n,) bool
        Vertices that must stay (a kept face uses them).
    tolerance : float or (n,) float
        Largest distance of a dropped vertex from its chord, mesh units: for every run, or at
        each working vertex (a run takes the smallest of its vertices'); 0 or less: the run as
        it is.
    border : (n,) bool, optional
        Vertices on the working mesh's open border.
    rest : (n,) bool, optional
        Vertices the faces no primitive takes use, when those faces will follow the compact
        loops (the hybrid's decimated rest, :func:`houghcore.model.hybrid.decimate_rest`): a
        neighbour like a primitive, not a lock.

    Returns
    -------
    list of list of (k',) int64
        Each loop with the dropped vertices left out, in order.
    """
    v = np.asarray(vertices, np.float64)
    at = np.broadcast_to(np.asarray(tolerance, np.float64), (len(v),))
    if not (at > 0).any() or not any(len(pl) for pl in loops):
        return [list(pl) for pl in loops]
    locked = np.asarray(locked, bool).copy()
    n = len(v)
    border = np.zeros(n, bool) if border is None else np.asarray(border, bool)
    rest = np.zeros(n, bool) if rest is None else np.asarray(rest, bool)
    charts: dict = {}
    for _ in range(ROUNDS):
        keep = _simplify(loops, v, _anchors(loops, n, locked, border, rest), at)
        out = [[lp[keep[lp]] for lp in pl] for pl in loops]
        bad = [
            i
            for i, (p, pl, whole) in enumerate(zip(primitives, out, loops))
            if pl and not _sound(p, pl, whole, v, charts, i)
        ]
        if not bad:
            return out
        for i in bad:
            for lp in loops[i]:
                locked[lp] = True
    return [list(pl) for pl in loops]


def compact_alone(loop, vertices, tolerance: float) -> np.ndarray:
    """One loop simplified as :func:`compact_loops` would if no other loop shared its
    vertices: its canonical anchors and the longest chords between them (the engine's estimate
    of what a candidate's loop costs in the hybrid)."""
    lp = np.asarray(loop, np.int64)
    if not tolerance > 0 or len(lp) < 4:
        return lp
    v = np.asarray(vertices, np.float64)
    keep = np.zeros(len(v), bool)
    keep[_canonical(lp, v)] = True
    return lp[_simplify([[lp]], v, keep, tolerance)[lp]]


def follow(faces, whole, compact, vertices) -> tuple[np.ndarray, Bool]:
    """The faces ``faces`` (the rest, working vertices) with their border following the
    ``compact`` loops: each vertex a loop drops is collapsed onto the nearer of the two it
    keeps around it, and the faces left with two equal corners go.

    Returns
    -------
    faces : (m', 3) int64
    flipped : (n,) bool
        The dropped vertices whose collapse turns a face over or onto another (they must stay).
    """
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    to = np.arange(len(v))
    for pl, cl in zip(whole, compact):
        for lp, cp in zip(pl, cl):
            lp = np.asarray(lp, np.int64)
            kept = np.isin(lp, cp)
            if kept.all() or not kept.any():
                continue
            pos = np.flatnonzero(kept)
            k = len(lp)
            i = np.arange(k)
            nxt = pos[np.searchsorted(pos, i) % len(pos)]  # the next kept position (cyclic)
            prv = pos[(np.searchsorted(pos, i, side="right") - 1) % len(pos)]
            gone = ~kept
            a, b = lp[prv[gone]], lp[nxt[gone]]
            d = lp[gone]
            near_a = np.linalg.norm(v[d] - v[a], axis=1) <= np.linalg.norm(v[d] - v[b], axis=1)
            to[d] = np.where(near_a, a, b)
    g = to[f]
    ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 2] != g[:, 0])
    moved = (g != f).any(axis=1) & ok
    flipped = np.zeros(len(v), bool)
    if moved.any():
        n0 = np.cross(v[f[moved, 1]] - v[f[moved, 0]], v[f[moved, 2]] - v[f[moved, 0]])
        n1 = np.cross(v[g[moved, 1]] - v[g[moved, 0]], v[g[moved, 2]] - v[g[moved, 0]])
        bad = np.einsum("ij,ij->i", n0, n1) <= 0
        key = np.sort(g[ok], axis=1)
        _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        dup = np.zeros(len(f), bool)  # two faces on the same three corners: one folded onto the other
        dup[np.flatnonzero(ok)[count[inv.reshape(-1)] > 1]] = True
        corners = f[np.union1d(np.flatnonzero(moved)[bad], np.flatnonzero(dup & moved))].reshape(-1)
        flipped[corners[to[corners] != corners]] = True  # the corners that moved
    return g[ok], flipped


def open_border(faces, n: int) -> Bool:
    """Vertices on an edge that one face of ``faces`` uses (the mesh's open border)."""
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    out = np.zeros(n, bool)
    if not len(f):
        return out
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    key = e[:, 0] * n + e[:, 1]
    u, c = np.unique(key, return_counts=True)
    once = u[c == 1]
    out[once // n] = True
    out[once % n] = True
    return out


__all__ = ["ROUNDS", "compact_alone", "compact_loops", "follow", "longest_chords", "open_border"]

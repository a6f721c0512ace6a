"""The region of a primitive under the user's error budget: trim, grow, rebuild, merge.

A detector proposes a primitive with the faces its own robust fit assigned. The engine then
lets the error budget ``E`` (an absolute distance: a fraction of the bounding-box diagonal
times the diagonal) decide the region:

1. **Trim**: a proposed face stays only when its corners, edge midpoints and inner points
   lie within ``E`` of the primitive's (unbounded) surface and the face is still in the mesh.
   Under the objective ``coverage`` (the rule ``vertices``, :func:`houghcore.parameters.rule_of`)
   its corners only, the surface's normal at each and at its centroid agreeing with the
   face's (:func:`_within`): a coarse export's facet is a chord of its surface, its corners
   on it, its middle up to the chord's sagitta inside. A sphere keeps no flat facet of as many
   triangles as a primitive needs that it crosses at more than :data:`MAX_ANGLE` everywhere
   and of which it was proposed most of the area (:func:`planar_seed`: a tube's flat annulus
   as thin as the budget, on the sphere through its rims).
2. **Grow**: every face connected across edges to the region (vertices welded by position, so
   triangle soups connect) joins it when its vertices and centroid lie within ``E`` and its
   normal agrees with the surface normal there (within :data:`MAX_ANGLE`, on the side the
   region faces, or the kind's own tighter bound, :meth:`houghcore.kinds._base.Kind.agreement`:
   a plane's is the spread of its faces' normals, so a plane takes no facet row of the fillet
   beside it; the proposed faces beyond that bound are dropped first and the primitive refitted
   on the others, and the bound is measured again as the region grows, :data:`REMEASURE`).
3. **Rebuild**: the primitive's extent follows its faces (a cylinder's heights, a plane's
   outline); its surface parameters stay those of the fit (a plane's are refitted when faces
   beyond its own bound were dropped, step 2).
4. **Merge**: two candidates of one kind that are the same surface seen twice (concentric
   shells of a sphere, one bore from two scales, a cylinder split at a seam) become one:
   the union of their faces is refitted, trimmed and grown again.

Each kind's geometry (unbounded distance, surface normal, rebuild, refit, similarity) is its
kind's, :mod:`houghcore.kinds`.

On a mesh cut finer (:class:`houghcore.detectors.facets.Coarse`: a midpoint subdivision), steps
1, 2, 4 and the region's check (:func:`sound`) can read the uncut triangles: each face tested
as its uncut triangle, each uncut triangle taken whole, the check's roughness measured on
them, a merge refitted on their corners; the region is then the uncut mesh's, its faces cut.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.kinds import kind_of
from houghcore.typed import Bool, Faces, Int, Points

#: Degrees between a face normal and the surface normal for a face to join a region.
MAX_ANGLE = 30.0

#: A kind's own bound on the normals (:meth:`houghcore.kinds._base.Kind.agreement`) is measured
#: again on the region each time it has grown by this factor since it was last measured.
REMEASURE = 1.25


# --------------------------------------------------------------------------- adjacency
@dataclass(frozen=True)
class Adjacency:
    """Faces sharing an edge (vertices welded by position), as CSR rows: the neighbours of
    face ``i`` are ``indices[indptr[i]:indptr[i + 1]]``."""

    indptr: Int
    indices: Int

    def neighbours(self, faces: Int) -> Int:
        starts, ends = self.indptr[faces], self.indptr[faces + 1]
        counts = ends - starts
        if not counts.sum():
            return np.zeros(0, np.int64)
        offs = np.repeat(starts - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
        return self.indices[np.arange(counts.sum()) + offs]


def welded_ids(vertices: Points, *, tolerance: float = 0.0) -> Int:
    """One id per position: vertices whose coordinates agree (after rounding to ``tolerance``
    when it is positive) share it."""
    v = np.asarray(vertices, np.float64)
    key = np.round(v / tolerance) if tolerance > 0 else v
    _, inv = np.unique(key, axis=0, return_inverse=True)
    return inv.reshape(-1).astype(np.int64)


def face_adjacency(vertices: Points, faces: Faces, *, tolerance: float = 0.0) -> Adjacency:
    """Edge adjacency of ``faces`` over vertices welded within ``tolerance``."""
    f = welded_ids(vertices, tolerance=tolerance)[np.asarray(faces, np.int64)]
    m = len(f)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e.sort(axis=1)
    owner = np.tile(np.arange(m), 3)
    keep = e[:, 0] != e[:, 1]
    e, owner = e[keep], owner[keep]
    key = e[:, 0] * (int(f.max(initial=0)) + 1) + e[:, 1]
    o = np.argsort(key, kind="stable")
    key, owner = key[o], owner[o]
    same = key[1:] == key[:-1]  # consecutive faces on one edge are neighbours
    a, b = owner[:-1][same], owner[1:][same]
    rows = np.concatenate([a, b])
    cols = np.concatenate([b, a])
    o = np.lexsort((cols, rows))
    rows, cols = rows[o], cols[o]
    indptr = np.zeros(m + 1, np.int64)
    np.add.at(indptr, rows + 1, 1)
    return Adjacency(np.cumsum(indptr), cols.astype(np.int64))


def _turns(frames, adjacency: Adjacency, max_angle: float):
    """``(rows, cols, turn, worst)``: each pair of faces across an edge, the angle (radians)
    between their normals (0 past twice ``max_angle``: a crease, another surface; a facet
    spans at most twice the bound), and each face's largest such turn."""
    rows = np.repeat(np.arange(len(adjacency.indptr) - 1), np.diff(adjacency.indptr))
    cols = adjacency.indices
    n = frames.normals
    cos = np.clip(np.einsum("ij,ij->i", n[rows], n[cols]), -1.0, 1.0)
    turn = np.where(frames.valid[rows] & frames.valid[cols], np.arccos(cos), 0.0)
    turn[turn > np.radians(2 * max_angle)] = 0.0
    worst = np.zeros(len(adjacency.indptr) - 1)
    np.maximum.at(worst, rows, turn)
    return rows, cols, turn, worst


def chord_depths(
    vertices: Points, faces: Faces, frames, adjacency: Adjacency, *, max_angle: float = MAX_ANGLE, turns=None
):
    """How far each face may leave a surface between its corners as a chord of it (the rule
    ``vertices``, :func:`_within`), (m,): its width across its longest edge times the tangent of
    half the largest turn of its normal against a neighbour's (a turn within twice
    ``max_angle``: a facet may turn by that much from its surface at its corners), or, if more,
    twice its sagitta across an edge on the curvature the turn over that edge measures, the
    face and its neighbour there no wider than the narrower of the two.

    A coarse ring's facet of width ``w`` turning ``t`` from the next cuts its cylinder ``w/2
    tan(t/4)`` deep; a triangle of a coarse sphere about a quarter of this; a long facet of a
    torus or a sphere turns along its length too and bows by the sagitta of its length there
    (a coarse pipe elbow's strips along its bend); a face whose neighbours do not turn (a
    fillet's facet along its axis) may leave its surface by no more than the budget.
    ``turns``: :func:`_turns` of the mesh at ``max_angle``, when the caller has them."""
    m = len(faces)
    rows, cols, turn, worst = _turns(frames, adjacency, max_angle) if turns is None else turns
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    tri = v[f]
    e = tri - np.roll(tri, -1, axis=1)
    longest = np.sqrt(np.einsum("kij,kij->ki", e, e).max(axis=1))
    depth = 2 * frames.areas / np.maximum(longest, 1e-300) * np.tan(0.5 * worst)
    bow = np.zeros(m)
    ids = welded_ids(v)[f]  # as the adjacency was made: the shared edge by its corners
    step = 1 << 20  # pairs at a time: a million faces have three million
    for lo in range(0, len(rows), step):
        r, c, t = rows[lo : lo + step], cols[lo : lo + step], turn[lo : lo + step]
        shared = (ids[r][:, :, None] == ids[c][:, None, :]).any(axis=2)  # (k, 3): r's corners on the edge
        opposite = np.argmin(shared, axis=1)
        a = np.where(opposite == 0, 1, 0)
        b = np.where(opposite == 2, 1, 2)
        edge = np.linalg.norm(v[f[r, a]] - v[f[r, b]], axis=1)
        h, h_c = (2 * frames.areas[x] / np.maximum(edge, 1e-300) for x in (r, c))  # heights over it
        # the turn over the centroids' distance across the edge, (h + h_c) / 3, is the curvature
        # there; the face's sagitta across the edge is h^2 / 8 times it: twice that, over the
        # smaller of the two heights (a floor's long triangle beside a fillet's strip turns with
        # the fillet, not itself)
        low = np.minimum(h, h_c)
        bow_rc = np.where(shared.sum(axis=1) == 2, 3 * low**2 * t / np.maximum(4 * (h + h_c), 1e-300), 0.0)
        np.maximum.at(bow, r, bow_rc)
    return np.maximum(depth, bow)


@dataclass(frozen=True)
class Chords:
    """How far each face may leave a surface as a chord of it under the rule ``vertices``
    (:func:`chord_bounds`): ``depth`` (m,), between its corners (:func:`chord_depths`); ``turn``
    (m,), the largest angle (radians) its normal may make with the surface's at a corner when
    that is more than the region's bound (0 elsewhere)."""

    depth: np.ndarray
    turn: np.ndarray


def chord_bounds(
    vertices: Points, faces: Faces, frames, adjacency: Adjacency, labels: Int, *, max_angle: float = MAX_ANGLE
):
    """The :class:`Chords` of a mesh whose facets are ``labels``
    (:func:`houghcore.detectors.facets.facet_labels`).

    A face may turn from its surface at its corners by ``max_angle``, or, alone in its facet
    (no coplanar neighbour), by as much as it turns against a neighbour, up to twice
    ``max_angle`` (a crease beyond: another surface). A chord's normal is the mean of the
    surface's at its corners, and turns from each by about half what it turns from the next
    chord; a coarse export's widest triangles, near a ball's poles, turn by up to its angular
    deflection from their neighbours, and a triangle that turns 60 degrees from every
    neighbour is no chord of a smooth surface. A facet of several triangles keeps
    ``max_angle``: a disk cut into triangles is a chord of the sphere through its rim too, but
    its triangles do not turn, and it is a plane."""
    turns = _turns(frames, adjacency, max_angle)
    label = np.asarray(labels, np.int64)
    lone = np.bincount(label)[label] == 1 if len(label) else np.zeros(0, bool)
    depth = chord_depths(vertices, faces, frames, adjacency, max_angle=max_angle, turns=turns)
    return Chords(depth, np.where(lone, turns[3], 0.0))


# --------------------------------------------------------------------------- the region
#: Barycentric points of a face where the region tests the distance: the corners, the edge
#: midpoints, the centroid and the midpoints of the centroid's spokes (a curved surface
#: can bow away from a face between its corners: the chord's sagitta).
_PATTERN = np.array(
    [
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [0.5, 0.5, 0],
        [0, 0.5, 0.5],
        [0.5, 0, 0.5],
        [1 / 3, 1 / 3, 1 / 3],
        [2 / 3, 1 / 6, 1 / 6],
        [1 / 6, 2 / 3, 1 / 6],
        [1 / 6, 1 / 6, 2 / 3],
    ]
)


#: Where the rule ``vertices`` takes the surface's normal at a face's corner: this share of the
#: way to its centroid (a cone's apex has no normal; the faces of its fan meet there).
_INSET = 1e-3


def _within(
    geom, prim, vertices, faces, frames, tol, candidates: Int, rule: str = "hausdorff", max_angle=MAX_ANGLE, chords=None
) -> Bool:
    """Which of ``candidates`` lie within ``tol`` of the surface, by the run's rule
    (:func:`houghcore.parameters.rule_of`): ``hausdorff`` (objective ``bytes``, the mesh as
    given), at every :data:`_PATTERN` point; ``vertices`` (``coverage``), as a chord: at their
    corners, the
    surface's normal at each within ``max_angle`` degrees of the face's, either way (the side
    is the region's test: a face of a ring of 4 facets about its circumscribed cylinder turns
    45 degrees from it at its corners, a facet of a ring of 12 only 15), and at its centroid
    no farther than at its corners or than the budget tilts it over its half length; with
    ``chords`` (:func:`chord_bounds`) its :data:`_PATTERN` points within the budget and its
    chord's depth (the ring of facets a coarse export cuts of a boss is a chord of the sphere
    through its two rims too, but straight along the boss, where its facets do not turn), and
    a face alone in its facet may turn at its corners as far as it turns from a neighbour."""
    if not len(candidates):
        return np.zeros(0, bool)
    tri = vertices[faces[candidates]]  # (k, 3, 3)
    pts = np.einsum("pc,kcx->kpx", _PATTERN, tri).reshape(-1, 3)
    far = geom.distance(prim, pts).reshape(len(candidates), -1).max(axis=1)
    if rule == "hausdorff":
        return far <= tol
    corners = tri.reshape(-1, 3)
    near = geom.distance(prim, corners).reshape(len(candidates), 3).max(axis=1) <= tol
    n = frames.normals[candidates]
    # the surface's normal just inside each corner (a cone's apex, a fan's corner, has none)
    inside = ((1 - _INSET) * tri + _INSET * tri.mean(axis=1, keepdims=True)).reshape(-1, 3)
    cos = np.abs(np.einsum("ij,ij->i", np.repeat(n, 3, axis=0), geom.normal(prim, inside)))
    cos = cos.reshape(len(candidates), 3).min(axis=1)
    # at its middle a chord turns from the surface no more than at its corners (a ring's facet
    # not at all), or than the budget tilts it over its half length: a floor triangle whose
    # corners lie on the rim of the fillet beside it turns from the fillet at its middle
    e = tri - np.roll(tri, -1, axis=1)
    half = 0.5 * np.sqrt(np.einsum("kij,kij->ki", e, e).max(axis=1))
    tilt = np.cos(np.arctan2(tol, np.maximum(half, 1e-300)))
    mid = np.abs(np.einsum("ij,ij->i", n, geom.normal(prim, frames.centroids[candidates])))
    bound = np.cos(
        np.radians(max_angle) if chords is None else np.maximum(np.radians(max_angle), chords.turn[candidates])
    )
    agree = (cos >= bound) & (mid >= np.minimum(cos, tilt) - 1e-12)
    if chords is not None:
        near &= far <= tol + chords.depth[candidates]
    return near & (agree | ~frames.valid[candidates])


def fits(prim, vertices: Points, faces: Faces, frames, tol: float, which: Int, chords=None) -> bool:
    """Whether every face of ``which`` lies within ``tol`` of ``prim``'s surface by the rule
    ``vertices`` (:func:`_within`, with ``chords``)."""
    geom = kind_of(prim)
    return bool(len(which)) and bool(
        _within(geom, prim, vertices, faces, frames, tol, which, "vertices", MAX_ANGLE, chords).all()
    )


def thin_faces(vertices: Points, faces: Faces, frames, which: Int, width: float) -> Bool:
    """Which of the faces ``which`` are slivers: narrower than ``width`` (twice the area over
    the longest edge)."""
    tri = vertices[faces[which]]
    e = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
    longest = np.sqrt(np.einsum("kij,kij->ki", e, e).max(axis=1)) if len(which) else np.zeros(0)
    return 2 * frames.areas[which] <= width * longest


def region(
    prim,
    vertices: Points,
    faces: Faces,
    frames,
    adjacency: Adjacency,
    active: Bool,
    tol: float,
    *,
    max_angle: float = MAX_ANGLE,
    rule: str = "hausdorff",
    chords=None,
    coarse=None,
    flats=None,
):
    """The primitive with its region decided by the budget (trim, grow, rebuild), or None when
    no face is left. ``active`` are the faces still in the mesh; ``tol`` the budget in mesh
    units; ``rule`` what within it means for a face (:func:`houghcore.parameters.rule_of`) and
    ``chords`` how far each face may leave the surface between its corners under the rule
    ``vertices`` (:func:`chord_depths`).

    When the kind bounds its normals itself (:meth:`houghcore.kinds._base.Kind.agreement`, a
    plane), the proposed faces beyond the bound their own spread sets are dropped and the
    primitive refitted on the others (:meth:`~houghcore.kinds._base.Kind.refit`) before it grows
    within the bound; and when its refit on the grown region drops faces (a plane proposed on
    a fillet's first facet row grows onto the face beside it, whose area then sets the bound),
    the region is decided once more from that refit.

    ``coarse`` (:class:`houghcore.detectors.facets.Coarse`), optional: the triangles of a mesh
    cut finer made whole again. Each face is then tested as its uncut triangle (its corners,
    points and centroid, the surface's normal there), and the region takes each piece (an
    uncut triangle's faces) whole or not at all (:func:`whole_pieces`): the region of the
    uncut mesh, its faces cut as the mesh is.

    ``flats`` (a label per face, :func:`flat_facets`), optional: the flat facets of several
    triangles, whose proposed faces the region keeps only where the facet's normal agrees with
    the surface's somewhere on it (:func:`planar_seed`)."""
    geom = kind_of(prim)
    fine = faces
    if flats is not None:
        flats = (flats, frames.areas)  # a flat facet's share by the mesh's own faces' areas
    if coarse is not None:
        from houghcore.vote.normals import FaceFrames

        o, cf = coarse.owner, coarse.frames
        faces = coarse.faces[o]
        frames = FaceFrames(cf.centroids[o], cf.normals[o], cf.areas[o], cf.valid[o])
    got = _grown(geom, prim, vertices, faces, frames, adjacency, active, tol, max_angle, rule, chords, flats)
    if got is None:
        return None
    prim, inside, bounded = got
    if bounded:
        which = np.flatnonzero(inside)
        refitted = geom.refit(prim, which, vertices, faces)
        if refitted is None:
            return None
        if len(refitted.faces) < len(which):
            got = _grown(
                geom, refitted, vertices, faces, frames, adjacency, active, tol, max_angle, rule, chords, flats
            )
            if got is None:
                return None
            prim, inside = got[0], got[1]
    if coarse is not None:
        inside = whole_pieces(inside, active, coarse.group)
        if not inside.any():
            return None
    return geom.rebuild(prim, np.flatnonzero(inside), vertices, fine)


def whole_pieces(inside: Bool, active: Bool, pieces: Int) -> Bool:
    """``inside`` without the faces of the pieces (``pieces``, a label per face) of which an
    ``active`` face is not inside."""
    label = np.asarray(pieces, np.int64)
    out = np.zeros(int(label.max(initial=-1)) + 1, bool)
    out[label[np.asarray(active, bool) & ~inside]] = True
    return inside & ~out[label]


def _grown(geom, prim, vertices, faces, frames, adjacency, active, tol, max_angle, rule, chords, flats=None):
    """:func:`region`'s trim and growth: ``(primitive, inside, bounded)`` (the primitive, refitted
    when the kind's bound dropped some of its faces; the faces of the region, (m,) bool; whether
    the kind bounds the normals itself), or None when no face is left."""
    seed = np.asarray(prim.faces, np.int64)
    seed = seed[active[seed]]
    seed = seed[_within(geom, prim, vertices, faces, frames, tol, seed, rule, max_angle, chords)]
    if flats is not None:
        seed = seed[planar_seed(geom, prim, frames, seed, flats[0], max_angle, flats[1])]
    if not len(seed):
        return None
    nrm = frames.normals
    facing = np.einsum("ij,ij->i", nrm[seed], geom.normal(prim, frames.centroids[seed]))
    side = np.sign(np.dot(facing, frames.areas[seed])) or 1.0
    # one side of the surface: the far wall of a tube or of a thin plate lies within the budget
    # too, facing the other way; only slivers thinner than the budget may (a boolean's slits)
    thin = thin_faces(vertices, faces, frames, seed, tol)
    keep = (side * facing > 0) | ~frames.valid[seed] | thin
    seed, facing, thin = seed[keep], facing[keep], thin[keep]
    # the kind's own bound on the normals (a plane's: the spread of its faces'), the seed's
    # faces beyond it dropped and the primitive refitted on the rest
    bound = geom.agreement(prim, seed, vertices, faces, frames, max_angle)
    if bound is not None:
        agree = (side * facing >= np.cos(np.radians(bound(seed)))) | ~frames.valid[seed] | (thin & (side * facing <= 0))
        if not agree.all():
            prim = geom.refit(prim, seed[agree], vertices, faces)
            if prim is None:
                return None
            seed = np.asarray(prim.faces, np.int64)
            seed = seed[_within(geom, prim, vertices, faces, frames, tol, seed, rule, max_angle, chords)]
            if not len(seed):
                return None
    cos_max = np.cos(np.radians(max_angle))
    inside = np.zeros(len(faces), bool)
    inside[seed] = True
    frontier = seed
    count = measured = len(seed)
    while len(frontier):
        nb = np.unique(adjacency.neighbours(frontier))
        nb = nb[active[nb] & ~inside[nb]]
        if not len(nb):
            break
        cos_nb = cos_max if bound is None else np.cos(np.radians(bound(nb)))
        agree = side * np.einsum("ij,ij->i", nrm[nb], geom.normal(prim, frames.centroids[nb])) >= cos_nb
        nb = nb[agree | ~frames.valid[nb]]
        nb = nb[_within(geom, prim, vertices, faces, frames, tol, nb, rule, max_angle, chords)]
        inside[nb] = True
        frontier = nb
        count += len(nb)
        if bound is not None and count >= REMEASURE * measured:
            # measured again on the region grown so far: a plane on a curved scan's cap spreads
            # as it grows (its rim turns most), an exact CAD face stays at rounding
            bound = geom.agreement(prim, np.flatnonzero(inside), vertices, faces, frames, max_angle)
            measured = count
    inside |= _holes(geom, prim, vertices, faces, frames, adjacency, active, inside, tol, side, rule, max_angle, chords)
    return prim, inside, bound is not None


def flat_facets(labels: Int, units: Int, least: int = 2) -> Int:
    """The flat facets of at least ``least`` triangles, a label per face (-1 for a face of a
    smaller facet): ``labels`` the mesh's facets (:func:`houghcore.detectors.facets.facet_labels`),
    ``units`` the triangle each face is a piece of (its own index, or on a mesh cut finer its
    uncut triangle, :attr:`houghcore.detectors.facets.Coarse.owner`): a triangle cut in four
    is a facet of one, as uncut. The engine's ``least`` is the faces a primitive needs
    (:data:`houghcore.detectors.engine.MIN_FACES`): a facet that many triangles is a plane
    of its own; a smaller one (an organic mesh's quad of two triangles coplanar by chance, 90
    of the cow's) is a sample of the surface it lies in, its normal as noisy as a face's."""
    label = np.asarray(labels, np.int64)
    if not len(label):
        return label.copy()
    pairs = np.unique(np.c_[label, np.asarray(units, np.int64)], axis=0)
    several = np.bincount(pairs[:, 0], minlength=int(label.max()) + 1) >= max(int(least), 2)
    return np.where(several[label], label, -1)


def planar_seed(
    geom, prim, frames, seed: Int, flats: Int, max_angle: float = MAX_ANGLE, areas=None, share: float = 0.5
) -> Bool:
    """Which of the proposed faces ``seed`` a curved surface keeps, (k,) bool: all but those of
    a flat facet of several triangles (``flats``, :func:`flat_facets`) more than ``share`` of
    whose area (``areas`` per face, default the frames') is proposed and none of whose proposed
    faces has its normal within ``max_angle`` degrees of the surface's at its centroid, either
    way. Such a facet is a plane: its faces do not turn, and a surface that crosses it at an
    angle holds it within the budget only because it is narrow where it crosses (a tube's flat
    annulus as thin as the budget lies on the sphere through its rims, 45 degrees from it).
    A region that takes a flat face's rim alone (a CAD part's slivers about a bore, its edge
    within the budget) leaves the face, its area and its kind, where it was; a finer cut
    changes neither share (a mesh cut finer reads its uncut triangles whole).
    A facet of a curved surface's tessellation, its corners on it, is a chord that the
    surface's normal crosses inside it (its plane cuts the surface in a circle whose centre is
    the foot of the surface's normal), or near it; a face alone in its facet (or in one too
    small to be a primitive) is a sample of its surface whatever its normal's noise, as the
    grow step reads it."""
    if not len(seed):
        return np.zeros(0, bool)
    label = np.asarray(flats, np.int64)[seed]
    several = label >= 0
    if not several.any():
        return np.ones(len(seed), bool)
    cos = np.abs(np.einsum("ij,ij->i", frames.normals[seed], geom.normal(prim, frames.centroids[seed])))
    agree = (cos >= np.cos(np.radians(max_angle))) | ~frames.valid[seed]
    k = int(label.max()) + 1
    somewhere = np.zeros(k, bool)
    somewhere[label[several & agree]] = True
    area = np.asarray(frames.areas if areas is None else areas, np.float64)
    every = np.asarray(flats, np.int64)
    on = every >= 0
    total = np.bincount(every[on], weights=area[on], minlength=k)[:k]
    taken = np.bincount(label[several], weights=area[seed[several]], minlength=k)
    most = taken > share * total
    return ~several | somewhere[np.maximum(label, 0)] | ~most[np.maximum(label, 0)]


#: Rings of faces around a region searched for the holes it encloses (:func:`_holes`).
HOLE_RINGS = 8


def _holes(
    geom,
    prim,
    vertices,
    faces,
    frames,
    adjacency: Adjacency,
    active: Bool,
    inside: Bool,
    tol,
    side,
    rule,
    max_angle,
    chords,
) -> Bool:
    """The faces of the holes the region ``inside`` encloses that lie within ``tol`` of its
    surface, (m,) bool: a few faces a scan's noise tilted past the normal test, or a slit of
    slivers. Each hole would cost a loop in the file, and its loop, drawn on the surface
    around faces that fold over it, may cross itself in the chart (which ``decode``
    refuses); filled, the region decodes over them within the budget.

    A hole is a connected set of active faces outside the region, at most
    :data:`HOLE_RINGS` rings from it, every one of its faces within the budget and off no
    edge of the mesh, bordered by the region alone, and facing the region's side (area-weighted)
    unless it is as small as the region may fold (:data:`houghcore.model.soundness.FOLD_SHARE`:
    a scan's flipped faces; the far wall of a thin plate is as large as the region)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from houghcore.model.soundness import FOLD_SHARE

    m = len(faces)
    reached = np.zeros(m, bool)
    blocked = np.zeros(m, bool)
    full = (adjacency.indptr[1:] - adjacency.indptr[:-1]) >= 3  # no edge on the mesh's boundary
    frontier = np.unique(adjacency.neighbours(np.flatnonzero(inside)))
    for _ in range(HOLE_RINGS):
        frontier = frontier[~inside[frontier] & ~reached[frontier]]
        if not len(frontier):
            break
        reached[frontier] = True
        good = active[frontier] & full[frontier]
        good[good] = _within(geom, prim, vertices, faces, frames, tol, frontier[good], rule, max_angle, chords)
        blocked[frontier[~good]] = True
        frontier = np.unique(adjacency.neighbours(frontier[good]))
    else:
        frontier = frontier[~inside[frontier] & ~reached[frontier]]
        reached[frontier] = blocked[frontier] = True  # beyond the rings searched: no hole
    which = np.flatnonzero(reached & ~blocked)
    if not len(which):
        return np.zeros(m, bool)
    ring = np.flatnonzero(reached)
    counts = adjacency.indptr[ring + 1] - adjacency.indptr[ring]
    nb = adjacency.neighbours(ring)
    rows = np.repeat(np.arange(len(ring)), counts)
    link = reached[nb]
    cols = np.searchsorted(ring, nb[link])
    graph = coo_matrix((np.ones(len(cols)), (rows[link], cols)), shape=(len(ring), len(ring)))
    _, label = connected_components(graph, directed=False)
    bad = np.zeros(label.max() + 1, bool)
    bad[label[blocked[ring]]] = True
    facing = np.einsum("ij,ij->i", frames.normals[ring], geom.normal(prim, frames.centroids[ring]))
    weight = np.bincount(label, weights=side * facing * frames.areas[ring], minlength=len(bad))
    area = np.bincount(label, weights=frames.areas[ring], minlength=len(bad))
    small = area <= FOLD_SHARE * float(frames.areas[inside].sum())  # a few flipped faces: the fold check's
    hole = np.zeros(m, bool)
    hole[ring] = ~bad[label] & ((weight[label] > 0) | small[label])
    return hole


#: Rounds of repair of a region that does not decode (its folded faces dropped, then its largest
#: connected part kept) before it is refused.
REPAIRS = 3


def _largest_part(which: Int, adjacency: Adjacency, areas) -> Int:
    """The connected part of the faces ``which`` (across edges) of the largest area."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    which = np.sort(np.asarray(which, np.int64))
    if len(which) < 2:
        return which
    counts = adjacency.indptr[which + 1] - adjacency.indptr[which]
    rows = np.repeat(np.arange(len(which)), counts)
    cols = np.searchsorted(which, adjacency.neighbours(which))
    ok = (cols < len(which)) & (which[np.minimum(cols, len(which) - 1)] == adjacency.neighbours(which))
    graph = coo_matrix((np.ones(int(ok.sum())), (rows[ok], cols[ok])), shape=(len(which), len(which)))
    n, label = connected_components(graph, directed=False)
    if n == 1:
        return which
    best = int(np.argmax(np.bincount(label, weights=areas[which], minlength=n)))
    return which[label == best]


def sound(prim, vertices: Points, faces: Faces, frames, adjacency: Adjacency, tol: float, loops_of, coarse=None):
    """The primitive with a region that decodes soundly (:func:`houghcore.model.soundness.check`
    on its loops ``loops_of(prim)``) and its :class:`houghcore.model.soundness.Verdict`,
    repaired when it does not: the faces folded over the surface dropped, then the connected
    part of the largest area kept; None when no repair makes it decode.

    With ``coarse`` (:class:`houghcore.detectors.facets.Coarse`), the check reads the uncut
    triangles of the region's pieces (:func:`region` takes them whole) and its loops through
    their corners (the cut's midpoints lie on their edges): their roughness against the surface
    is the uncut mesh's, where the midpoints a cut adds on the chords of a curved surface
    would count as noise."""
    from dataclasses import replace

    from houghcore.model.soundness import check

    geom = kind_of(prim)
    for _ in range(REPAIRS + 1):
        which = np.asarray(prim.faces, np.int64)
        if coarse is None:
            verdict = check(prim, loops_of(prim), vertices, faces, tolerance=tol)
        else:  # the loops by the corners of the uncut triangles: the cut's midpoints on their edges dropped
            mine = coarse.of(which)
            corner = coarse.corners(mine)
            loops = [lp[corner[lp]] for lp in loops_of(prim)]
            verdict = check(replace(prim, faces=mine), loops, vertices, coarse.faces, tolerance=tol)
            if verdict.aligned is not None:  # a face is as its coarse triangle
                verdict = replace(verdict, aligned=verdict.aligned[np.searchsorted(mine, coarse.owner[which])])
        if verdict.ok:
            return prim, verdict
        if verdict.aligned is not None:
            which = which[verdict.aligned]
        part = _largest_part(which, adjacency, frames.areas)
        if not len(part) or len(part) == len(prim.faces):
            return None
        prim = geom.rebuild(prim, part, vertices, faces)
    return None


def merged(a, b, vertices: Points, faces: Faces, coarse=None):
    """One refitted primitive on the faces of both, or None when the kind cannot refit; with
    ``coarse`` (:class:`houghcore.detectors.facets.Coarse`), refitted on the uncut triangles of
    those faces (the surface's samples, not the midpoints a cut adds on its chords), the
    faces its own."""
    from dataclasses import replace

    which = np.union1d(a.faces, b.faces)
    if coarse is None:
        return kind_of(a).refit(a, which, vertices, faces)
    got = kind_of(a).refit(a, coarse.of(which), vertices, coarse.faces)
    if got is None:
        return None
    mine = np.zeros(len(faces), bool)
    mine[which] = True
    return replace(got, faces=coarse.fine(got.faces, mine))


def similar(a, b, tol: float) -> bool:
    """Are ``a`` and ``b`` (one kind) the same surface within ``tol``?"""
    return a.kind == b.kind and kind_of(a).similar(a, b, tol)


__all__ = [
    "Adjacency",
    "chord_depths",
    "MAX_ANGLE",
    "REMEASURE",
    "face_adjacency",
    "fits",
    "flat_facets",
    "merged",
    "planar_seed",
    "region",
    "similar",
    "sound",
    "thin_faces",
    "welded_ids",
    "whole_pieces",
]

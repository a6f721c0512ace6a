"""The facets of a mesh: connected faces that lie in one plane (a coarse export's flat strip of a
cylinder, one, two or ten triangles), and the face frames of the facets (issue 18).

A coarse tessellation of a round surface is a ring of long flat facets whose corners lie on
the surface. Each facet's normal is an exact sample of the surface's normal, at the facet's
middle: the normal line through the facet's area-weighted centroid passes through a
cylinder's axis (and a cone's), while the normal line through one of its triangles'
centroids misses it by a sixth of the facet's width. :func:`facet_frames` gives every face
its facet's centroid and normal, so the normal-line transforms of the round kinds see each
facet as the one sample it is, whatever the number of triangles it is cut into. A face of a
fine mesh is a facet of its own (its neighbours turn): its frame is unchanged.

:class:`FacetLines` is the same for the sphere's votes, under both objectives: each facet's
normal line votes once, from its centroid, and the paper's radius rule counts it once. On a
mesh whose neighbouring faces all turn (the paper's meshes) that is the paper's vote, one line
per face; on the same surface cut finer without moving it (a midpoint subdivision, an
exporter's strips of two triangles) the lines and their counts are those of the uncut mesh,
where a literal reading would smear each facet's votes over the cubes its sub-triangles'
centroids reach and count it as many times as it has triangles.

:class:`Coarse` carries that past the votes: a facet that was cut (a vertex inside it or on a
straight stretch of its edge) is made its uncut polygon again, the fan of its corners, for the
sphere's fit and the regions; an uncut mesh has none and reads its own faces.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.typed import Bool, Int
from houghcore.vote.normals import FaceFrames

#: Degrees two neighbouring faces' normals may differ by and be one facet: the rounding of a CAD
#: export's coordinates (a coarse export's neighbouring facets turn by degrees; its facets'
#: triangles by a few millionths of one).
FACET_TURN = 0.01


def facet_labels(frames: FaceFrames, adjacency, *, max_turn: float = FACET_TURN) -> Int:
    """A facet label per face: faces connected across edges whose normals differ by at most
    ``max_turn`` degrees share it (zero-area faces are facets of their own)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(frames.areas)
    rows = np.repeat(np.arange(m), np.diff(adjacency.indptr))
    cols = adjacency.indices
    n = frames.normals
    keep = (
        frames.valid[rows]
        & frames.valid[cols]
        & (np.einsum("ij,ij->i", n[rows], n[cols]) >= np.cos(np.radians(max_turn)))
    )
    graph = coo_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(m, m))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def facet_frames(frames: FaceFrames, labels: Int, active: Bool | None = None) -> FaceFrames:
    """``frames`` with each face's centroid and normal its facet's (area-weighted; ``labels``
    of :func:`facet_labels`), the facets made of the ``active`` faces only (default all); areas
    and validity unchanged."""
    m = len(frames.areas)
    free = np.ones(m, bool) if active is None else np.asarray(active, bool)
    label = np.asarray(labels, np.int64)
    label = np.where(free, label, -1 - np.arange(m))  # a taken face is no facet of the free ones
    _, label = np.unique(label, return_inverse=True)
    k = int(label.max(initial=-1)) + 1
    w = np.where(frames.valid, frames.areas, 0.0)
    total = np.asarray(np.bincount(label, weights=w, minlength=k), np.float64)
    if not (total[label] > w).any():  # every facet a single face: nothing to change
        return frames
    sums = [
        np.bincount(label, weights=w * x[:, j], minlength=k)
        for x in (frames.centroids, frames.normals)
        for j in range(3)
    ]
    moments: np.ndarray = np.stack(sums, 1).astype(np.float64)
    centre = moments[:, :3] / np.where(total > 0, total, 1.0)[:, None]
    length = np.linalg.norm(moments[:, 3:], axis=1)
    normal = moments[:, 3:] / np.where(length > 0, length, 1.0)[:, None]
    many = frames.valid & (total[label] > w)  # faces of a facet of several
    centroids = np.where(many[:, None], centre[label], frames.centroids)
    normals = np.where(many[:, None], normal[label], frames.normals)
    return FaceFrames(centroids, normals, frames.areas, frames.valid)


@dataclass(frozen=True, eq=False)
class FacetLines:
    """The normal lines of a mesh's facets, one per facet, as the sphere's votes read them.

    Attributes
    ----------
    labels : (m,) int64
        Each face's facet (:func:`facet_labels`).
    frames : FaceFrames
        Each face at its facet's centroid and normal (:func:`facet_frames` of all the faces:
        a facet's line stays put while faces are taken, so votes can be taken away exactly),
        and with its facet's area (the weight of an area-weighted vote).
    single : bool
        Every facet is one face: the lines are the faces' own and every face votes.
    coarse : Coarse or None
        The triangles cut finer made whole again (:func:`coarse_triangles`), which the sphere's
        fit reads; None when there are none (or the vertices were not given).
    """

    labels: Int
    frames: FaceFrames
    single: bool
    coarse: Coarse | None = None

    def voters(self, active: Bool) -> Bool:
        """One face of each facet with an ``active`` valid face (its lowest-indexed such face):
        the faces whose lines vote and whose counts the radius rule takes."""
        alive = np.asarray(active, bool) & self.frames.valid
        if self.single:
            return alive
        idx = np.flatnonzero(alive)
        _, first = np.unique(self.labels[idx], return_index=True)
        out = np.zeros(len(alive), bool)
        out[idx[first]] = True
        return out

    def faces_of(self, faces: Int, active: Bool) -> Int:
        """The ``active`` faces of the facets of ``faces``, ascending."""
        faces = np.asarray(faces, np.int64)
        if self.single:
            return faces
        return np.flatnonzero(np.isin(self.labels, self.labels[faces]) & np.asarray(active, bool))


def facet_lines(frames: FaceFrames, adjacency, vertices=None, faces=None) -> FacetLines:
    """The :class:`FacetLines` of a mesh's faces (``adjacency`` their edge adjacency; with the
    mesh's ``vertices`` and ``faces``, its :attr:`FacetLines.coarse` triangles too)."""
    labels = facet_labels(frames, adjacency)
    if len(labels) == 0 or int(labels.max()) + 1 == len(labels):
        return FacetLines(labels, frames, True)
    area: np.ndarray = np.bincount(labels, weights=np.where(frames.valid, frames.areas, 0.0))[labels].astype(np.float64)
    lines = facet_frames(frames, labels)
    coarse = None if vertices is None or faces is None else coarse_triangles(vertices, faces, frames, labels)
    return FacetLines(labels, FaceFrames(lines.centroids, lines.normals, area, lines.valid), False, coarse)


# --------------------------------------------------------------------------- the uncut triangles
#: Radians a facet's boundary may bend at a vertex and the vertex be no corner of it (a midpoint
#: of a cut edge bends it by rounding only; a coarse circle's of a thousand chords by 6e-3).
CORNER_BEND = 1e-6


@dataclass(frozen=True, eq=False)
class Coarse:
    """The mesh with each facet that was cut finer made its uncut polygon again (a midpoint
    subdivision's triangle, an exporter's quad cut in eight), as the fan of its corners, every
    other face kept as it is (:func:`coarse_triangles`): what the sphere's fit, the regions
    and their checks read (issue 18), whose vertices are the surface's samples (not the
    midpoints a cut adds on the chords of a curved surface) and whose counts, rings and
    residuals are those of the uncut mesh.

    A *piece* is a cut facet (its faces and its fan's triangles) or a face kept: the uncut
    mesh's face, which a region takes whole or not at all.

    Attributes
    ----------
    faces : (k, 3) int64
        The coarse triangles, into the mesh's vertices (a fan's oriented as its facet).
    frames : FaceFrames
        Their centroids, normals, areas.
    owner : (m,) int64
        The coarse triangle each face of the mesh lies in (its centroid does).
    group : (m,) int64
        Each face's piece.
    pieces : (k,) int64
        Each coarse triangle's piece.
    weights : (m,) float64
        Each face's area (0 for a zero-area face).
    positions : (n,) int64
        Each vertex's position (welded id).
    """

    faces: np.ndarray
    frames: FaceFrames
    owner: Int
    group: Int = field(repr=False)
    pieces: Int = field(repr=False)
    weights: np.ndarray = field(repr=False)
    positions: Int = field(repr=False)

    def corners(self, coarse: Int) -> Bool:
        """Which of the mesh's vertices are corners of the coarse triangles ``coarse`` (by
        position), (n,) bool."""
        mark = np.zeros(int(self.positions.max(initial=-1)) + 1, bool)
        mark[self.positions[self.faces[np.asarray(coarse, np.int64)].reshape(-1)]] = True
        return mark[self.positions]

    def alive(self, active: Bool) -> Bool:
        """The coarse triangles of the pieces (a fanned facet, or a face kept) more than half of
        whose area is ``active`` (a facet is taken, or not, as a whole on the uncut mesh; on the
        cut one a region's edge may split it); a zero-area face's when it is."""
        on = np.asarray(active, bool)
        g = int(self.group.max(initial=-1)) + 1
        left = np.bincount(self.group, weights=np.where(on, self.weights, 0.0), minlength=g)
        total = np.bincount(self.group, weights=self.weights, minlength=g)
        anyone = np.bincount(self.group, weights=on.astype(np.float64), minlength=g) > 0
        return np.where(total > 0, left > 0.5 * total, anyone)[self.pieces]

    def of(self, faces: Int) -> Int:
        """The coarse triangles of the pieces of the mesh's ``faces``, ascending (a piece's
        every triangle, as the uncut face is whole)."""
        mark = np.zeros(int(self.pieces.max(initial=-1)) + 1, bool)
        mark[self.group[np.asarray(faces, np.int64)]] = True
        return np.flatnonzero(mark[self.pieces])

    def fine(self, coarse: Int, active: Bool) -> Int:
        """The ``active`` faces of the mesh in the pieces more than half of whose area the
        coarse triangles ``coarse`` make up, ascending."""
        g = int(self.pieces.max(initial=-1)) + 1
        coarse = np.asarray(coarse, np.int64)
        area = self.frames.areas
        got = np.bincount(self.pieces[coarse], weights=area[coarse], minlength=g)
        total = np.bincount(self.pieces, weights=area, minlength=g)
        anyone = np.bincount(self.pieces[coarse], minlength=g) > 0
        whole = np.where(total > 0, got > 0.5 * total, anyone)
        return np.flatnonzero(whole[self.group] & np.asarray(active, bool))


def facet_corners(vertices, faces, labels: Int, positions=None) -> tuple[Int, Int, Int, Bool]:
    """``(facet, vertex, of, pinned)``: ``(facet, vertex)`` pairs, one per corner of a facet, a
    vertex of its faces where its boundary bends (their angles there sum to neither a straight
    angle nor a full turn, within :data:`CORNER_BEND`); ``of``, the facet of each of its
    vertices, corner or not (one entry per facet and vertex); ``pinned`` (per facet), whether a
    vertex of it that is no corner of it is a corner of another facet. Vertices are welded by
    position (``positions``, each vertex's welded id, when made already)."""
    from houghcore.detectors.regions import welded_ids

    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    ids = (welded_ids(v) if positions is None else np.asarray(positions, np.int64))[f]
    tri = v[f]
    angles = np.empty((len(f), 3))
    for i in range(3):
        a, b = tri[:, (i + 1) % 3] - tri[:, i], tri[:, (i + 2) % 3] - tri[:, i]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        angles[:, i] = np.arctan2(cross, np.einsum("ij,ij->i", a, b))
    facet = np.repeat(np.asarray(labels, np.int64), 3)
    key = facet * (int(ids.max(initial=0)) + 1) + ids.reshape(-1)
    pairs, inverse = np.unique(key, return_inverse=True)
    total = np.bincount(inverse.reshape(-1), weights=angles.reshape(-1), minlength=len(pairs))
    corner = (np.abs(total - np.pi) > CORNER_BEND) & (np.abs(total - 2 * np.pi) > CORNER_BEND)
    first = np.zeros(len(pairs), np.int64)
    first[inverse.reshape(-1)[::-1]] = f.reshape(-1)[::-1]  # a vertex index of each welded position
    owner = facet[np.unique(inverse.reshape(-1), return_index=True)[1]]
    # a facet's vertex that is no corner of it but is one of another facet: its fan would leave
    # that facet's corner in the middle of its edge (a CAD face's edge, on which its neighbours'
    # tessellation put their corners; a cut's midpoints are no facet's corners)
    position = pairs % (int(ids.max(initial=0)) + 1)
    somewhere = np.zeros(int(ids.max(initial=0)) + 1, bool)
    somewhere[position[corner]] = True
    pinned = np.zeros(int(facet.max(initial=-1)) + 1, bool)
    pinned[owner[~corner & somewhere[position]]] = True
    return owner[corner], first[corner], owner, pinned


#: Corners a facet may have and be made its fan again (:func:`coarse_triangles`): a cut
#: triangle's three, a strip's quad's four; a plane's wide outline is no sphere's sample.
MAX_CORNERS = 12

#: The share of the faces of a mesh's facets of at most :data:`MAX_CORNERS` corners (a part's
#: wide flat faces aside, cut or not) its cut facets must hold for it to be a mesh cut finer
#: (:func:`coarse_triangles`; a midpoint subdivision's hold them all). A CAD export has a few
#: flat faces with a vertex inside or on a straight edge no other facet has a corner at (the
#: tray 9, octagonal_pocket 35); made fans, their spheres and the tray's regions changed (a
#: plate's spheres under the defaults 150 bytes fewer saved), with nothing cut to undo.
CUT_SHARE = 0.5


def coarse_triangles(vertices, faces, frames: FaceFrames, labels: Int) -> Coarse | None:
    """The :class:`Coarse` mesh of a mesh whose facets are ``labels``, or None when no facet is
    cut (a vertex of its faces lies inside it or on a straight stretch of its edge, and is no
    other facet's corner: a midpoint of a subdivision; a CAD face's edge holds its neighbours'
    corners, and fanned it would fit other spheres: the tray's flat faces spheres of 60 to
    100 mm, a bore of r 3.3 a sphere) and a convex polygon of at most :data:`MAX_CORNERS`
    corners. An uncut
    mesh (every vertex a corner of each of its facets: an exporter's strips of two triangles,
    a scan) has none, and the fit, the regions and their checks read its own faces.

    A cut facet becomes the fan of its corners from the one first in x, then y, then z (a
    choice that does not depend on how the facet is cut: a quad of two triangles and the same
    quad cut in eight give the same two); a face of it belongs to the fan's triangle its
    centroid lies in. Every other face is kept as it is."""
    from houghcore.vote.normals import face_frames

    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    label = np.asarray(labels, np.int64)
    k = int(label.max(initial=-1)) + 1
    w = np.where(frames.valid, frames.areas, 0.0)
    size = np.bincount(label, minlength=k)
    total = np.bincount(label, weights=w, minlength=k)
    from houghcore.detectors.regions import welded_ids

    positions = welded_ids(v)
    facet, corner, of, pinned = facet_corners(v, f, label, positions)
    count = np.bincount(facet, minlength=k)
    # a vertex inside it or on a straight stretch of its edge, each no other facet's corner
    cut = (np.bincount(of, minlength=k) > count) & ~pinned[:k] if len(pinned) else np.zeros(k, bool)
    maybe = cut & (size > 1) & (count >= 3) & (count <= MAX_CORNERS) & (total > 0)
    if not maybe.any():
        return None
    # each facet's plane: its area-weighted normal and centroid, an in-plane basis
    normal = np.asarray(
        np.stack([np.bincount(label, weights=w * frames.normals[:, j], minlength=k) for j in range(3)], 1), np.float64
    )
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
    centre = np.asarray(
        np.stack([np.bincount(label, weights=w * frames.centroids[:, j], minlength=k) for j in range(3)], 1), np.float64
    )
    centre /= np.maximum(total, 1e-300)[:, None]
    seed = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = np.cross(normal, seed)
    u /= np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
    t = np.cross(normal, u)
    sel = maybe[facet]
    facet, corner = facet[sel], corner[sel]
    d = v[corner] - centre[facet]
    angle = np.arctan2(np.einsum("ij,ij->i", d, t[facet]), np.einsum("ij,ij->i", d, u[facet]))
    o = np.lexsort((angle, facet))  # each facet's corners anticlockwise about its normal
    facet, corner = facet[o], corner[o]
    start = np.searchsorted(facet, facet, side="left")
    n_c = count[facet]
    p = v[corner]
    o = np.lexsort((p[:, 2], p[:, 1], p[:, 0], facet))
    apex = np.zeros(k, np.int64)
    apex[facet[o][::-1]] = (o - start[o])[::-1]  # each facet's corner first in x, y, z: its rank
    rank = (np.arange(len(facet)) - start - apex[facet]) % n_c
    o = np.lexsort((rank, facet))
    facet, corner, rank = facet[o], corner[o], rank[o]
    p = v[corner]
    nxt = start + (rank + 1) % n_c
    prv = start + (rank - 1) % n_c
    turn = np.einsum("ij,ij->i", np.cross(p - p[prv], p[nxt] - p), normal[facet])
    convex = np.ones(k, bool)
    convex[facet[turn <= 0]] = False
    fan = (rank >= 1) & (rank <= n_c - 2)  # the fan's triangle (apex, this, next) per corner
    tri = np.c_[corner[start[fan]], corner[fan], corner[nxt[fan]]]
    tf = facet[fan]
    ta = 0.5 * np.linalg.norm(np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]), axis=1)
    fan_area = np.bincount(tf, weights=ta, minlength=k)
    # no hole, no notch (a facet's faces may turn by FACET_TURN: its fan's area is its own to 1e-6)
    whole = maybe & convex & (np.abs(fan_area - total) <= 1e-6 * total)
    small = (count >= 3) & (count <= MAX_CORNERS)  # the facets that may be fanned, cut or not
    if size[whole].sum() < CUT_SHARE * size[small].sum():
        return None  # a mesh as made, a few of its facets cut (a CAD part's): its own faces
    keep = whole[tf]
    tri, tf = tri[keep], tf[keep]
    # a face of a fanned facet belongs to the fan triangle whose wedge about the apex holds its
    # centroid: the wedges' angles from the apex's next corner, increasing within [0, pi)
    first = np.full(k, -1, np.int64)
    first[tf[::-1]] = np.arange(len(tf))[::-1]
    last = np.zeros(k, np.int64)
    last[tf] = np.arange(len(tf))
    a0 = v[tri[first[tf], 0]]
    e = v[tri[first[tf], 1]] - a0
    e /= np.maximum(np.linalg.norm(e, axis=1), 1e-300)[:, None]
    g = np.cross(normal[tf], e)
    db = v[tri[:, 1]] - a0
    lo = np.arctan2(np.einsum("ij,ij->i", db, g), np.einsum("ij,ij->i", db, e))
    lo[first[tf] == np.arange(len(tf))] = -1.0  # the first wedge takes what rounding puts below 0
    fanned = whole[label]
    fine = np.flatnonzero(fanned)
    lf = label[fine]
    a0 = v[tri[first[lf], 0]]
    e = v[tri[first[lf], 1]] - a0
    e /= np.maximum(np.linalg.norm(e, axis=1), 1e-300)[:, None]
    g = np.cross(normal[lf], e)
    dc = frames.centroids[fine] - a0
    phi = np.arctan2(np.einsum("ij,ij->i", dc, g), np.einsum("ij,ij->i", dc, e))
    span = 8.0  # wedge angles lie in [-1, pi): one facet's keys apart from the next one's
    slot = np.searchsorted(tf * span + lo, lf * span + phi, side="right") - 1
    slot = np.clip(slot, first[lf], last[lf])
    rest = np.flatnonzero(~fanned)
    owner = np.empty(len(f), np.int64)
    owner[fine] = slot
    owner[rest] = len(tri) + np.arange(len(rest))
    coarse = np.concatenate([tri, f[rest]])
    group = np.where(fanned, label, k + np.arange(len(f)))
    pieces = np.concatenate([tf, k + rest])
    _, inverse = np.unique(np.concatenate([group, pieces]), return_inverse=True)
    inverse = inverse.reshape(-1)
    return Coarse(coarse, face_frames(v, coarse), owner, inverse[: len(f)], inverse[len(f) :], w, positions)


__all__ = [
    "CORNER_BEND",
    "CUT_SHARE",
    "Coarse",
    "FACET_TURN",
    "FacetLines",
    "MAX_CORNERS",
    "coarse_triangles",
    "facet_corners",
    "facet_frames",
    "facet_labels",
    "facet_lines",
]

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
"""

from __future__ import annotations

from dataclasses import dataclass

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
    """

    labels: Int
    frames: FaceFrames
    single: bool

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


def facet_lines(frames: FaceFrames, adjacency) -> FacetLines:
    """The :class:`FacetLines` of a mesh's faces (``adjacency`` their edge adjacency)."""
    labels = facet_labels(frames, adjacency)
    if len(labels) == 0 or int(labels.max()) + 1 == len(labels):
        return FacetLines(labels, frames, True)
    area: np.ndarray = np.bincount(labels, weights=np.where(frames.valid, frames.areas, 0.0))[labels].astype(np.float64)
    lines = facet_frames(frames, labels)
    return FacetLines(labels, FaceFrames(lines.centroids, lines.normals, area, lines.valid), False)


__all__ = ["FACET_TURN", "FacetLines", "facet_frames", "facet_labels", "facet_lines"]

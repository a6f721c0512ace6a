"""Face normals as the paper computes them, centroids, and the faces that may vote.

Notes
-----
The paper takes each vertex of a face in turn as the origin O, crosses the two edge vectors
from O to the other vertices, and averages the three results. For a flat triangle the three
products are equal in exact arithmetic; averaging them evens out rounding. The normal line of
a face goes through its centroid along that normal, both ways.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .typed import Bool, Faces, Float, Points

#: A face is zero-area when |a x b| <= DEGENERATE * (longest edge)^2, i.e. its largest
#: angle is within about 1e-10 rad of 180 degrees or an edge has zero length.
DEGENERATE = 1e-10


@dataclass(frozen=True)
class FaceFrames:
    """Per-face data the Hough transform works on.

    Parameters
    ----------
    centroids : (m, 3) float64
    normals : (m, 3) float64
        Unit normals; rows of zero-area faces are zero.
    areas : (m,) float64
    valid : (m,) bool
        False for zero-area faces, which never vote.
    """

    centroids: Points
    normals: Points
    areas: Float
    valid: Bool

    @property
    def n_degenerate(self) -> int:
        return int((~self.valid).sum())


def paper_normals(vertices: Points, faces: Faces) -> Points:
    """Unnormalised face normals: the mean of the cross products taken from each corner.

    Returns
    -------
    (m, 3) float64
        Length equals twice the face area (up to rounding).
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[np.asarray(faces)]
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    # vertex taken as origin O: a, then b, then c (same orientation each time)
    n = np.cross(b - a, c - a) + np.cross(c - b, a - b) + np.cross(a - c, b - c)
    return n / 3.0


def face_frames(vertices: Points, faces: Faces) -> FaceFrames:
    """Centroids, unit normals, areas and the voting mask of every face."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    tri = v[f]
    centroids = tri.mean(axis=1)
    n = paper_normals(v, f)
    norm = np.linalg.norm(n, axis=1)
    edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], axis=1)
    longest2 = np.max(np.einsum("mij,mij->mi", edges, edges), axis=1)
    valid = (norm > DEGENERATE * longest2) & np.isfinite(norm) & (longest2 > 0)
    unit = np.zeros_like(n)
    unit[valid] = n[valid] / norm[valid, None]
    for arr in (centroids, unit, norm):
        arr.setflags(write=False)
    areas = 0.5 * norm
    areas.setflags(write=False)
    valid.setflags(write=False)
    return FaceFrames(centroids=centroids, normals=unit, areas=areas, valid=valid)

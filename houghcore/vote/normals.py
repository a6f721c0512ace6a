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

from houghcore.typed import Bool, Faces, Float, Points

#: A face is zero-area when |a x b| <= DEGENERATE * (longest edge)^2, i.e. its largest
#: angle is within about 1e-10 rad of 180 degrees or an edge has zero length.
DEGENERATE = 1e-10


@dataclass(frozen=True)
class FaceFrames:
    """Per-face data the Hough transform works on.

    Parameters
    ----------
    centroids : (m, 3) float64
        Where each face's normal line passes.
    normals : (m, 3) float64
        Unit normals; rows of zero-area faces are zero.
    areas : (m,) float64
        Triangle areas (the votes' weights when area-weighted).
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


def _corners(vertices: Points, faces: Faces):
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    return v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]


def cross_rows(u, w):
    """Row-wise cross product on column views (faster than ``np.cross`` on (m, 3) rows)."""
    out = np.empty_like(u)
    out[:, 0] = u[:, 1] * w[:, 2] - u[:, 2] * w[:, 1]
    out[:, 1] = u[:, 2] * w[:, 0] - u[:, 0] * w[:, 2]
    out[:, 2] = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    return out


def _paper_normals(a, b, c):
    e0, e1, e2 = b - a, c - b, a - c
    # O = a: (b - a) x (c - a); O = b: (c - b) x (a - b); O = c: (a - c) x (b - c)
    n = cross_rows(e0, -e2)
    n += cross_rows(e1, -e0)
    n += cross_rows(e2, -e1)
    n /= 3.0
    return n, (e0, e1, e2)


def paper_normals(vertices: Points, faces: Faces) -> Points:
    """Unnormalised face normals: the mean of the cross products taken from each corner.

    Returns
    -------
    (m, 3) float64
        Length equals twice the face area (up to rounding).
    """
    return _paper_normals(*_corners(vertices, faces))[0]


def face_frames(vertices: Points, faces: Faces) -> FaceFrames:
    """Centroids, unit normals, areas and the voting mask of every face."""
    a, b, c = _corners(vertices, faces)
    centroids = (a + b + c) / 3.0
    n, edges = _paper_normals(a, b, c)
    norm = np.sqrt(np.einsum("ij,ij->i", n, n))
    longest2 = np.maximum.reduce([np.einsum("ij,ij->i", e, e) for e in edges])
    valid = (norm > DEGENERATE * longest2) & np.isfinite(norm) & (longest2 > 0)
    unit = np.zeros_like(n)
    np.divide(n, norm[:, None], out=unit, where=valid[:, None])
    areas = 0.5 * norm
    for arr in (centroids, unit, areas, valid):
        arr.setflags(write=False)
    return FaceFrames(centroids=centroids, normals=unit, areas=areas, valid=valid)

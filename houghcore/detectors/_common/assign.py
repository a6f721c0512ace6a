"""Face assignment shared by the detectors: the vertices a set of faces uses, faces
re-indexed into them, connected patches, the surface area each vertex stands for, the
weighted median of residuals (the robust tolerance), the orientation of a set of faces about
a surface and the faces on a surface (:func:`assign_faces`: vertices within a tolerance,
normals within an angle, tiny patches dropped), for every kind.

Notes
-----
Faces are ``(m, 3)`` int64 indices into ``n_vertices`` vertices; face subsets (``which``)
are index arrays into them. Two faces are connected when they share a vertex.
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Bool, Faces, Float, Int
from houghcore.vote.normals import FaceFrames

#: The median absolute deviation times this is the standard deviation of normal noise.
MAD_TO_SIGMA = 1.4826


def used_vertices(faces: Faces, which: Int, n_vertices: int) -> Int:
    """Indices of the vertices the faces ``which`` use, ascending."""
    mask = np.zeros(n_vertices, bool)
    mask[faces[which].reshape(-1)] = True
    return np.flatnonzero(mask)


def compact_faces(faces: Faces, n_vertices: int) -> tuple[Int, Faces]:
    """The vertices ``faces`` use (ascending) and the faces re-indexed into them."""
    mask = np.zeros(n_vertices, bool)
    mask[faces.reshape(-1)] = True
    used = np.flatnonzero(mask)
    remap = np.full(n_vertices, -1, np.int64)
    remap[used] = np.arange(len(used))
    return used, remap[faces]


def connected_patches(faces: Faces, n_vertices: int) -> Int:
    """Connected-component label of each face (faces sharing a vertex are connected)."""
    from houghcore.detectors._kernels import patch_labels

    return patch_labels(faces, n_vertices)  # numba union-find, labelled as scipy's connected_components


def capped_areas(areas: Float) -> Float:
    """Face areas as vote weights: each at most the median's. A CAD export writes a straight
    fillet or a long facet as a few strips; by their area alone they outvote the many small
    faces of the surfaces beside them (and their curvature is the least sure)."""
    return np.minimum(areas, np.median(areas)) if len(areas) else areas


def vertex_areas(faces: Faces, which: Int, areas: Float, n_vertices: int) -> tuple[Int, Float]:
    """The vertices of the faces ``which`` (ascending) and a third of their faces' areas each:
    fits then weigh the surface, not the vertex density (a dense cap beside a coarse wall)."""
    w = np.asarray(
        np.bincount(faces[which].reshape(-1), weights=np.repeat(areas[which] / 3.0, 3), minlength=n_vertices),
        np.float64,
    )  # weighted: float64 already
    used = used_vertices(faces, which, n_vertices)
    wu = w[used]
    return used, (wu if wu.sum() > 0 else np.ones(len(used)))


def weighted_median(x: Float, w: Float) -> float:
    """The weighted median (lower) of ``x``."""
    if len(x) == 0:
        return 0.0
    o = np.argsort(x, kind="stable")
    c = np.cumsum(w[o])
    return float(x[o][np.searchsorted(c, 0.5 * c[-1])])


def quantile(x: Float, q: float) -> float:
    """``np.quantile(x, q)`` (linear method) of a non-empty 1-D array without NaNs, bit for
    bit: the two order statistics by one partition and numpy's ``_lerp``, without its
    machinery (the refit loops call it every round)."""
    n = len(x)
    vi = (n - 1) * q
    lo = int(np.floor(vi))
    hi = min(lo + 1, n - 1)
    part = np.partition(x, (lo, hi)) if hi > lo else np.partition(x, lo)
    a, b = float(part[lo]), float(part[hi])
    g = vi - lo
    diff = b - a
    return b - diff * (1 - g) if g >= 0.5 else a + diff * g


def orientation(cosines: Float, areas: Float | None = None) -> int:
    """+1 when the faces point outwards, -1 inwards, 0 when mixed (then |cos| is used).

    The share is of the faces' ``areas`` when given, else of their count: many slivers
    facing the other way (the two walls of a crease thinner than the tolerance, left by a
    mesh boolean) must not make a surface "mixed" and let the wall facing away in."""
    if len(cosines) == 0:
        return 0
    if areas is not None and float(np.sum(areas)) > 0:
        out = float(np.sum(areas[cosines > 0]) / np.sum(areas))
    else:
        out = float(np.mean(cosines > 0))
    return 1 if out >= 0.8 else (-1 if out <= 0.2 else 0)


def assign_faces(
    vertex_residual: Float,
    faces: Faces,
    frames: FaceFrames,
    cosines: Float,
    *,
    tolerance: float,
    max_angle: float,
    sign: int,
    allowed: Bool,
    min_patch: float = 0.05,
) -> Int:
    """Faces on a surface: vertices within ``tolerance``, normal within ``max_angle``.

    ``vertex_residual`` are the vertices' signed distances to the surface, ``cosines`` the
    faces' normals against its outward normal (``sign`` +1 outwards, -1 inwards, 0 either);
    zero-area faces (not ``frames.valid``) need only the vertex test."""
    return assign_valid(
        vertex_residual,
        faces,
        frames.valid,
        cosines,
        tolerance=tolerance,
        max_angle=max_angle,
        sign=sign,
        allowed=allowed,
        min_patch=min_patch,
    )


def assign_valid(
    vertex_residual: Float,
    faces: Faces,
    valid: Bool,
    cosines: Float,
    *,
    tolerance: float,
    max_angle: float,
    sign: int,
    allowed: Bool,
    min_patch: float,
) -> Int:
    """:func:`assign_faces` given the faces' ``valid`` flags; a face whose patch (faces
    sharing vertices) is smaller than ``min_patch`` times the largest is dropped."""
    from houghcore.detectors import _sphere_kernels as K

    faces = np.asarray(faces)
    allowed = np.broadcast_to(np.asarray(allowed, bool), (len(faces),))
    on = K.on_sphere(
        vertex_residual,
        faces,
        valid,
        cosines,
        tolerance=tolerance,
        cmin=np.cos(np.radians(max_angle)),
        sign=sign,
        allowed=allowed,
    )
    idx = np.flatnonzero(on)
    if len(idx) == 0 or min_patch <= 0:
        return idx
    return idx[K.big_patches(faces, idx, len(vertex_residual), min_patch)]

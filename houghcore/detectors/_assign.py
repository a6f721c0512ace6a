"""Face assignment helpers shared by the detectors: the vertices a set of faces uses, faces
re-indexed into them, connected patches, the surface area each vertex stands for and the
weighted median of residuals (the robust tolerance).

Notes
-----
Faces are ``(m, 3)`` int64 indices into ``n_vertices`` vertices; face subsets (``which``)
are index arrays into them. Two faces are connected when they share a vertex.
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Faces, Float, Int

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

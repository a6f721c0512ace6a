"""Substitution: remove the faces primitives replace, drop unused vertices, keep the order."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .typed import Faces, Int, Points


@dataclass(frozen=True)
class Simplified:
    """The simplified model: the remaining mesh plus the primitives.

    Parameters
    ----------
    vertices : (n', 3) float64
        The vertices some kept face uses, in input order.
    faces : (m', 3) int64
        The kept faces, in input order, indexing ``vertices``.
    kept_faces : (m',) int64
        Input index of each kept face.
    kept_vertices : (n',) int64
        Input index of each kept vertex.
    primitives : tuple
    """

    vertices: Points
    faces: Faces
    kept_faces: Int
    kept_vertices: Int
    primitives: tuple = field(default_factory=tuple)


def substitute(vertices: Points, faces: Faces, primitives=()) -> Simplified:
    """Remove every face a primitive replaces; vertices no remaining face uses go too.

    Everything else keeps its relative order, so the output is a sub-sequence of the input.
    """
    v = np.asarray(vertices)
    f = np.asarray(faces, dtype=np.int64)
    remove = np.zeros(len(f), bool)
    for p in primitives:
        idx = np.asarray(p.faces, dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(f)):
            raise ValueError(f"a {p.kind} refers to face {int(idx.max())}, the mesh has {len(f)}")
        remove[idx] = True
    kept_faces = np.flatnonzero(~remove)
    kf = f[kept_faces]
    used = np.zeros(len(v), bool)
    used[kf.reshape(-1)] = True
    kept_vertices = np.flatnonzero(used)
    remap = np.full(len(v), -1, np.int64)
    remap[kept_vertices] = np.arange(len(kept_vertices))
    return Simplified(v[kept_vertices], remap[kf], kept_faces, kept_vertices, tuple(primitives))

"""Area-uniform sampling of triangles: their areas, unit normals and random points on them."""

from __future__ import annotations

import numpy as np

from houghcore.typed import Faces, Float, Int, Points


def face_areas(v: Points, f: Faces) -> Float:
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def unit_normals(v: Points, f: Faces) -> Points:
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def draw_samples(v: Points, f: Faces, areas: Float, n: int, rng) -> tuple[Points, Int]:
    """``n`` area-uniform points on faces ``f`` (their ``areas`` given) and the face of each."""
    cdf = np.cumsum(areas)
    if not cdf.size or not cdf[-1] > 0:
        raise ValueError("cannot sample a surface of zero area")
    idx = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(f) - 1)
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    a = v[f[idx, 0]]
    return a + u[:, :1] * (v[f[idx, 1]] - a) + u[:, 1:] * (v[f[idx, 2]] - a), idx


__all__ = ["draw_samples", "face_areas", "unit_normals"]

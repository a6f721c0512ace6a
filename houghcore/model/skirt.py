"""The offsets of a patch's loop vertices from its surface, faded out inside it.

A primitive's loop vertices are the input's (kept exactly, shared with the kept faces and the
neighbouring primitives) and lie off its surface by up to the budget; its inner points are the
decoder's own, on the surface. Joined directly, every loop edge would stand on a wall of its
vertices' offsets. Instead a point near the loops takes the offset of the nearest point of the
loops (interpolated along the loop edge between its vertices' offsets), faded out smoothly to
none over a skirt :data:`SKIRT` times the largest offset wide: the loops are met at a slope of
about one in four, and away from them the patch is its surface, which lies within the budget of
the faces it stands for. The offset is a function of the point alone, so the engine predicts
on the region's own vertices exactly what the decoder builds over its tessellation
(:mod:`houghcore.model.soundness`).
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Points

#: The skirt's width over the largest loop offset it fades out.
SKIRT = 4.0
#: Loop vertices closer to the surface than this share of the loops' span are on it (a fit to
#: exact samples, written in a file's digits, is closer).
ROUNDING = 1e-6
#: Most samples of the loops when their nearest point is looked up.
_MAX_SAMPLES = 20_000


def rim_offsets(rim: Points, ch) -> Points:
    """Each loop vertex's offset from the chart's surface (zero where it cannot be told)."""
    with np.errstate(all="ignore"):
        off = rim - ch.inverse(ch.forward(rim))
    off[~np.isfinite(off).all(axis=1)] = 0.0
    return off


def on_surface(rim: Points, offsets: Points) -> bool:
    """Are the loop vertices on their surface (to :data:`ROUNDING` of their span)?"""
    span = float(np.ptp(rim, axis=0).max()) if len(rim) else 0.0
    return not float(np.linalg.norm(offsets, axis=1).max(initial=0.0)) > ROUNDING * span


def skirt(points: Points, rim: Points, offsets: Points, edges) -> Points:
    """The offsets the points ``points`` (on the surface) take from the loops: the loop
    vertices ``rim`` with their ``offsets`` and the loop ``edges`` (pairs of rows of ``rim``).

    The nearest point of the loop edges' feet on the surface (sampled a sixteenth of the skirt
    apart) gives its offset, interpolated along its edge, weighted ``(1 - d / reach) ** 2`` at
    distance ``d`` (zero beyond ``reach``, :data:`SKIRT` times the largest offset)."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, np.float64)
    out = np.zeros_like(points)
    reach = SKIRT * float(np.linalg.norm(offsets, axis=1).max(initial=0.0))
    if not (reach > 0 and np.isfinite(reach)) or not len(points) or not len(edges):
        return out
    a, b = np.asarray(edges, np.int64).T
    ground = rim - offsets  # the loops' feet on the surface: distances are measured along it
    length = np.linalg.norm(ground[b] - ground[a], axis=1)
    spacing = max(reach / 16, float(length.sum()) / _MAX_SAMPLES)
    k = np.maximum(1, np.ceil(length / spacing)).astype(np.int64)
    row = np.repeat(np.arange(len(a)), k)
    t = ((np.arange(len(row)) - np.repeat(np.cumsum(k) - k, k)) / k[row])[:, None]
    where = ground[a[row]] + t * (ground[b[row]] - ground[a[row]])
    value = offsets[a[row]] + t * (offsets[b[row]] - offsets[a[row]])
    dist, near = cKDTree(where).query(points, distance_upper_bound=reach)
    near = np.minimum(near, len(where) - 1)  # beyond the reach: weight 0 below
    weight = np.clip(1.0 - dist / reach, 0.0, 1.0) ** 2
    return value[near] * weight[:, None]


__all__ = ["ROUNDING", "SKIRT", "on_surface", "rim_offsets", "skirt"]

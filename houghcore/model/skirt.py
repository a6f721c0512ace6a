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
    if _beyond(points, ground[a], ground[b], reach):  # every weight 0: no samples to look up
        last = (k[-1] - 1) / k[-1]  # the last sample's t, as below (the lookup's miss lands on it)
        value = offsets[a[-1]] + last * (offsets[b[-1]] - offsets[a[-1]])
        return np.broadcast_to(value * 0.0, points.shape).copy()  # its signed zeros, as below
    row = np.repeat(np.arange(len(a)), k)
    t = ((np.arange(len(row)) - np.repeat(np.cumsum(k) - k, k)) / k[row])[:, None]
    where = ground[a[row]] + t * (ground[b[row]] - ground[a[row]])
    value = offsets[a[row]] + t * (offsets[b[row]] - offsets[a[row]])
    dist, near = cKDTree(where).query(points, distance_upper_bound=reach)
    near = np.minimum(near, len(where) - 1)  # beyond the reach: weight 0 below
    weight = np.clip(1.0 - dist / reach, 0.0, 1.0) ** 2
    return value[near] * weight[:, None]


#: Most point-segment pairs :func:`_beyond` measures (about the cost of the skirt's lookup).
_MAX_PAIRS = 200_000


def _beyond(points: Points, a: Points, b: Points, reach: float) -> bool:
    """Is every point farther than ``reach`` from every segment ``a[i] b[i]``, surely (with a
    margin for rounding)? Then it is from every sample along them, which :func:`skirt` finds
    none of within its reach: on an exact part the loops' offsets are the file's digits and
    the skirt a hair's breadth wide, its inner points all past it. Only a point within
    ``reach`` of a segment's midpoint and half its length can be within ``reach`` of it;
    those pairs are measured. Told only for finite points and segments and at most
    :data:`_MAX_PAIRS` such pairs (False otherwise: the lookup decides)."""
    from scipy.spatial import cKDTree

    if not (np.isfinite(points).all() and np.isfinite(a).all() and np.isfinite(b).all()):
        return False
    scale = max(float(np.abs(points).max()), float(np.abs(a).max()), float(np.abs(b).max()))
    margin = reach + 1e-9 * (scale + reach)  # far above the rounding of a sample or a distance
    ab = b - a
    ab2 = np.einsum("ij,ij->i", ab, ab)
    near = cKDTree(points).query_ball_point(0.5 * (a + b), 0.5 * np.sqrt(ab2) + 2 * margin)
    count = np.fromiter(map(len, near), np.int64, len(near))
    if not count.any():
        return True
    if count.sum() > _MAX_PAIRS:
        return False
    seg = np.repeat(np.arange(len(a)), count)
    ap = points[np.concatenate(near).astype(np.int64)] - a[seg]
    with np.errstate(all="ignore"):
        t = np.clip(np.einsum("ij,ij->i", ap, ab[seg]) / ab2[seg], 0.0, 1.0)
    t[ab2[seg] == 0] = 0.0  # a point-like segment: its end
    gap = ap - t[:, None] * ab[seg]
    return not bool((np.einsum("ij,ij->i", gap, gap) <= margin * margin).any())


__all__ = ["ROUNDING", "SKIRT", "on_surface", "rim_offsets", "skirt"]

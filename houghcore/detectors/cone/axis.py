"""The cone axis Hough: face triples vote on the direction sphere for the normal of the plane
of their normals, an axis peak's circles of normals are read from a histogram of ``n . a``,
and a circle refines the axis to the normal of the plane of its normals.

A cone's normals make the constant angle ``90 deg - half_angle`` with its axis: they lie on
a small circle of the direction sphere, whose plane has the axis for normal. Three normals
on it span that plane, so a triple votes for ``(n_j - n_i) x (n_k - n_i)`` weighed by the
squared area of the triangle of normals (:func:`cone_axis_hough`); coplanar faces (a plane)
cast no vote, a cylinder's great circle votes for its axis (the cone step leaves it out by
its half-angle).
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._common.axis_hough import cube_orders
from houghcore.typed import Float, Points

__all__ = ["circle_heights", "cone_axis_hough", "refine_cone_axis"]


def cone_axis_hough(
    centroids: Points, normals: Points, weights: Float, grid, *, levels: int = 5, passes: int = 2, rng=0
) -> Float:
    """Votes of face triples for the normal of the plane of their normals (not smoothed).

    Parameters
    ----------
    centroids : (m, 3) float64
        Local units: triples are drawn within cubes of edge ``2**-l``, ``l = 1..levels``.
    normals : (m, 3) float64
    weights : (m,) float64
        Face areas.
    grid : houghcore.detectors.directions.DirectionGrid
    rng : seed

    Returns
    -------
    (N,) float64
        ``sum (w_i w_j w_k)^(1/3) |(n_j - n_i) x (n_k - n_i)|^2`` per nearest grid direction.
    """
    rng = np.random.default_rng(rng)
    m = len(normals)
    votes = np.zeros(len(grid))
    if m < 3:
        return votes
    for order, key in cube_orders(centroids, levels, passes, rng):
        i, j, k = order[:-2], order[1:-1], order[2:]
        same = key[i] == key[k]
        i, j, k = i[same], j[same], k[same]
        x = np.cross(normals[j] - normals[i], normals[k] - normals[i])
        s2 = np.einsum("ij,ij->i", x, x)
        ok = s2 > 1e-10
        w = np.cbrt(weights[i[ok]] * weights[j[ok]] * weights[k[ok]]) * s2[ok]
        votes += np.bincount(grid.nearest(x[ok]), weights=w, minlength=len(grid))
    return votes


def refine_cone_axis(
    normals: Points, weights: Float, axis: Float, height: float, *, band: float, iterations: int = 4
) -> tuple[Float, float]:
    """The axis and circle height ``c`` of the normals within ``band`` degrees of the circle
    ``n . axis = height``: the normal and offset of the plane of their normals."""
    a, h = np.asarray(axis, np.float64), float(height)
    for _ in range(iterations):
        ang = np.abs(np.arcsin(np.clip(normals @ a, -1, 1)) - np.arcsin(np.clip(h, -1, 1)))
        inl = ang < np.radians(band)
        if inl.sum() < 3:
            break
        w = weights[inl]
        mean = (normals[inl] * w[:, None]).sum(0) / w.sum()
        d = normals[inl] - mean
        _, vecs = np.linalg.eigh((d * w[:, None]).T @ d)
        new = vecs[:, 0] if vecs[:, 0] @ a >= 0 else -vecs[:, 0]
        a, h = new, float(mean @ new)
    return a, h


def circle_heights(k: Float, w: Float, lo: float, hi: float, bins: int = 180, num: int = 3) -> Float:
    """Peaks of the area-weighted histogram of ``n . a`` within ``lo <= |n . a| <= hi``: the
    heights of the circles of normals about axis ``a``, most votes first."""
    from scipy import ndimage

    sel = (np.abs(k) >= lo) & (np.abs(k) <= hi)
    if not sel.any():
        return np.zeros(0)
    votes, edges = np.histogram(k[sel], bins=bins, range=(-1, 1), weights=w[sel])
    s = ndimage.gaussian_filter1d(votes, 1.0, mode="constant")
    peaks = np.flatnonzero((s >= ndimage.maximum_filter1d(s, 5, mode="constant")) & (s > 0.1 * s.max()))
    peaks = peaks[np.argsort(-s[peaks], kind="stable")][:num]
    return 0.5 * (edges[peaks] + edges[peaks + 1])

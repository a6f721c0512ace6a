"""The least-squares plane through points (:func:`fit_plane_points`) and the convex outline of
points on a plane (:func:`plane_outline`): the plane step's refit and outline, and the plane
kind's (:mod:`houghcore.kinds.plane`), which import them when called; no record is built here."""

from __future__ import annotations

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.typed import Float, Points


def fit_plane_points(points: Points, *, weights: Float | None = None) -> tuple[Float, float, float]:
    """Least-squares plane through points: ``(unit normal, offset, rms)`` with ``n . x = d``.

    The normal is the smallest principal axis of the (weighted) centred points; its sign is
    arbitrary.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        raise ValueError(f"a plane fit needs at least 3 points, got {len(p)}")
    w = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if w.shape != (len(p),) or not np.all(w >= 0) or w.sum() <= 0:
        raise ValueError(f"weights must be {len(p)} non-negative numbers, not all zero")
    wc = w[:, None]
    mid = (p * wc).sum(axis=0) / wc.sum(axis=0)  # np.average's own sums, without its checks
    q = p - mid
    _, vecs = np.linalg.eigh((q * wc).T @ q)
    n = vecs[:, 0]
    res = q @ n
    return n, float(n @ mid), float(np.sqrt(np.multiply(res**2, w).sum() / w.sum()))


def plane_outline(points: Points, normal: Float, offset: float) -> Points:
    """Convex hull of ``points`` projected on the plane, counter-clockwise about ``normal``,
    without vertices on straight runs; empty when the points are collinear."""
    from scipy.spatial import ConvexHull, QhullError

    u, v = plane_basis(normal)
    q = np.stack([points @ u, points @ v], axis=1)
    try:
        hull = ConvexHull(q)
    except (QhullError, ValueError):
        return np.zeros((0, 3))
    xy = q[hull.vertices]
    # drop vertices on straight runs that rounding left in the hull (convex: all at once)
    e_in, e_out = xy - np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0) - xy
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    keep = turn > 1e-9 * np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
    xy = xy[keep] if keep.sum() >= 3 else xy
    return xy[:, :1] * u + xy[:, 1:] * v + offset * np.asarray(normal)


__all__ = ["fit_plane_points", "plane_outline"]

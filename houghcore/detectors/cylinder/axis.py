"""The cylinder axis Hough: face pairs vote for their normals' cross product on the direction
sphere, and an axis peak is refined against the faces around it.

A cylinder's normals lie on the great circle whose pole is its axis, so the great circles of
any two of its normals meet at the axis: the pair votes for ``n_i x n_j``. Pairs are drawn
inside cubes of several sizes (half the scene down to ``2**-levels``), so each face meets
partners at every scale; a pair's vote weighs ``sqrt(A_i A_j) |n_i x n_j|^2`` (the inverse
variance of its direction under normal noise), so coplanar faces cast no vote
(:func:`direction_hough`). An axis peak is refined to the smallest eigenvector of
``sum w n n^T`` over the faces whose normal is nearly perpendicular to it
(:func:`refine_axis`). Smoothing and peaks are :mod:`houghcore.detectors.directions`'.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors.directions import DirectionGrid, DirectionPeaks, fold
from houghcore.typed import Float, Points
from houghcore.vote.normals import cross_rows


@dataclass(frozen=True)
class AxisVotes:
    """The axis Hough of one round: smoothed pair votes on ``grid`` and the peaks tried."""

    grid: DirectionGrid
    votes: Float = field(repr=False)
    peaks: DirectionPeaks = field(repr=False)


def direction_hough(
    centroids: Points, normals: Points, weights: Float, grid: DirectionGrid, *, levels: int = 6, pairs: int = 2, rng=0
) -> Float:
    """Votes of face pairs for their normals' cross product on ``grid`` (not smoothed).

    Parameters
    ----------
    centroids : (m, 3) float64
        In local units (the scene's diagonal about 1): pairs are drawn within cubes of edge
        ``2**-l`` for ``l = 1..levels``, each cube grid shifted by a random offset.
    normals : (m, 3) float64
        Unit normals.
    weights : (m,) float64
        Face areas.
    rng : seed
        Pairing is random but seeded: the result is deterministic for a given seed.

    Returns
    -------
    (N,) float64
        ``sum sqrt(w_i w_j) |n_i x n_j|^2`` over the pairs whose cross product is nearest
        each grid direction.
    """
    if not 1 <= levels <= 20:
        raise ValueError(f"levels must be between 1 and 20, got {levels}")
    rng = np.random.default_rng(rng)
    m = len(normals)
    votes = np.zeros(len(grid))
    if m < 2:
        return votes
    for order, key in cube_orders(centroids, levels, pairs, rng):
        a, b = order[:-1], order[1:]
        same = key[a] == key[b]
        a, b = a[same], b[same]
        x = cross_rows(normals[a], normals[b])  # np.cross's products, without its overhead
        s2 = np.einsum("ij,ij->i", x, x)
        ok = s2 > 1e-12
        w = np.sqrt(weights[a[ok]] * weights[b[ok]]) * s2[ok]
        votes += np.bincount(grid.nearest(x[ok]), weights=w, minlength=len(grid))
    return votes


def cube_orders(centroids: Points, levels: int, passes: int, rng):
    """The faces in random order within cubes of edge ``1/2 .. 1/2**levels`` (of unit-diagonal
    coordinates), each level's cubes at a random offset: ``(order, cube key)`` per level and
    pass, so neighbours in ``order`` with the same key share a cube (pairs, triples)."""
    m = len(centroids)
    c = centroids - centroids.min(axis=0)
    for level in range(1, levels + 1):
        h = 2.0**-level
        cube = np.floor((c + rng.uniform(0, h, 3)) / h).astype(np.int64)
        key = (cube[:, 0] * (2**21) + cube[:, 1]) * (2**21) + cube[:, 2]
        for _ in range(passes):
            # np.lexsort((rank, key)) for a random rank, at half its cost: a stable sort by
            # the cube of the faces taken in rank order (the same order, exactly)
            by_rank = np.empty(m, np.int64)
            by_rank[rng.permutation(m)] = np.arange(m)
            yield by_rank[np.argsort(key[by_rank], kind="stable")], key


def refine_axis(normals: Points, weights: Float, axis: Float, *, band: float, iterations: int = 3) -> Float:
    """The direction least aligned with the normals within ``band`` degrees of perpendicular to
    ``axis``: the smallest eigenvector of ``sum w n n^T`` over them, iterated."""
    a = np.asarray(axis, np.float64)
    sin_band = np.sin(np.radians(band))
    for _ in range(iterations):
        inl = np.abs(normals @ a) < sin_band
        if inl.sum() < 3:
            break
        n = normals[inl]
        _, vecs = np.linalg.eigh((n * weights[inl, None]).T @ n)
        a = fold(vecs[:, 0])
    return a

"""The axis Hough of face pairs on the direction sphere, shared by the cylinder (its axis) and
the torus (the axis of its faces' parallel directions), and the random cubes its pairs, and
the cone's triples, are drawn in.

Directions that all lie on one great circle (a cylinder's normals, a torus's parallel
directions) have its pole for the cross product of any two: a pair votes for ``d_i x d_j``.
Pairs are drawn inside cubes of several sizes (half the scene down to ``2**-levels``,
:func:`cube_orders`), so each face meets partners at every scale; a pair's vote weighs
``sqrt(A_i A_j) |d_i x d_j|^2`` (the inverse variance of its direction under normal noise),
so coplanar faces cast no vote (:func:`direction_hough`). Smoothing and peaks are
:mod:`houghcore.detectors.directions`'.
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors.directions import DirectionGrid
from houghcore.typed import Float, Points
from houghcore.vote.normals import cross_rows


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

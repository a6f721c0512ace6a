"""The direction sphere shared by the plane and cylinder detectors: a hemisphere grid of
directions, nearest-direction lookup, folding, smoothing of votes and direction peaks.

A direction and its opposite are one direction: every vector is folded into the upper
hemisphere (:func:`fold`) before it is looked up. The grid (:func:`direction_grid`) is a
deterministic Fibonacci hemisphere; :meth:`DirectionGrid.nearest` finds the grid direction
nearest each vector through a Lambert equal-area lookup table; :func:`smooth_directions`
convolves votes with a Gaussian on the sphere; :func:`direction_peaks` takes local maxima
with angular non-maximum suppression. The plane step votes with face normals
(:mod:`houghcore.detectors.plane`), the cylinder step with cross products of normal pairs
(:mod:`houghcore.detectors._common.axis_hough`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from houghcore.typed import Float, Int, Points

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


@dataclass(frozen=True)
class DirectionGrid:
    """Unit directions covering the upper hemisphere (``z > 0``) evenly; ``-d`` is ``d``.

    Parameters
    ----------
    directions : (N, 3) float64
        Fibonacci points: ``z_i = 1 - (i + 0.5) / N`` (equal areas), azimuth ``i`` times the
        golden angle.
    spacing : float
        Typical angle between neighbouring directions, radians (``sqrt(2 pi / N)``).
    """

    directions: Points
    spacing: float

    def __len__(self) -> int:
        return len(self.directions)

    def nearest(self, vectors: Points) -> Int:
        """Index of the grid direction nearest each vector or its opposite (non-zero vectors).

        A lookup table over the Lambert equal-area disk of the folded direction, cells of
        about 0.3 degrees, filled once by a KD-tree: exact except within a table cell of a
        boundary between two grid directions.
        """
        v = fold(np.asarray(vectors, dtype=np.float64).reshape(-1, 3))
        v = v / np.linalg.norm(v, axis=1, keepdims=True)
        k = 2 * LAMBERT_TABLE
        xy = v[:, :2] * np.sqrt(2.0 / (1.0 + v[:, 2:3]))
        ij = np.clip(((xy + np.sqrt(2.0)) * (k / (2 * np.sqrt(2.0)))).astype(np.int64), 0, k - 1)
        return _lambert_table(len(self))[ij[:, 0], ij[:, 1]]


@lru_cache(maxsize=8)
def direction_grid(count: int = 4096) -> DirectionGrid:
    """The deterministic hemisphere grid of ``count`` directions (cached, read-only)."""
    if int(count) < 16:
        raise ValueError(f"a direction grid needs at least 16 directions, got {count}")
    n = int(count)
    i = np.arange(n)
    z = 1.0 - (i + 0.5) / n
    rho = np.sqrt(1.0 - z * z)
    phi = i * GOLDEN_ANGLE
    d = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    d.setflags(write=False)
    return DirectionGrid(d, float(np.sqrt(2 * np.pi / n)))


#: Half the side of the nearest-direction lookup table.
LAMBERT_TABLE = 256


@lru_cache(maxsize=8)
def _lambert_table(count: int) -> Int:
    """Nearest grid direction at the centre of each cell of the Lambert disk's table."""
    k = 2 * LAMBERT_TABLE
    c = (np.arange(k) + 0.5) * (2 * np.sqrt(2.0) / k) - np.sqrt(2.0)
    X, Y = np.meshgrid(c, c, indexing="ij")
    r2 = np.minimum(X * X + Y * Y, 2.0)
    s = np.sqrt(np.maximum(1.0 - r2 / 4.0, 0.0))
    p = np.stack([X * s, Y * s, 1.0 - r2 / 2.0], axis=-1).reshape(-1, 3)
    _, i = _tree(count).query(p)
    table = (i % count).astype(np.int64).reshape(k, k)
    table.setflags(write=False)
    return table


@lru_cache(maxsize=8)
def _tree(count: int):
    from scipy.spatial import cKDTree

    d = direction_grid(count).directions
    return cKDTree(np.concatenate([d, -d]))


@lru_cache(maxsize=16)
def _neighbourhood(count: int, radius: float, sigma: float | None):
    """Sparse (N, N) matrix over pairs within ``radius`` radians: Gaussian weights of width
    ``sigma``, or ones when ``sigma`` is None."""
    from scipy.sparse import csr_matrix

    d = direction_grid(count).directions
    pairs = _tree(count).query_ball_point(d, 2 * np.sin(radius / 2))
    rows = np.repeat(np.arange(count), [len(p) for p in pairs])
    cols = np.concatenate([np.asarray(p, np.int64) for p in pairs]) % count
    ang = np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", d[rows], d[cols])), 0, 1))
    w = np.ones(len(rows)) if sigma is None else np.exp(-0.5 * (ang / sigma) ** 2)
    m = csr_matrix((w, (rows, cols)), shape=(count, count))
    m.sum_duplicates()
    return m


def fold(vectors: Points) -> Points:
    """Vectors turned into the upper hemisphere (``v`` or ``-v``, whichever has ``z >= 0``)."""
    v = np.asarray(vectors, dtype=np.float64)
    s = np.where(v[..., 2:3] < 0, -1.0, 1.0)
    return v * s


def smooth_directions(votes: Float, grid: DirectionGrid, *, sigma: float) -> Float:
    """Votes convolved on the sphere with a Gaussian of ``sigma`` radians (3 sigma support)."""
    return np.asarray(_neighbourhood(len(grid), 3.0 * sigma, sigma) @ np.asarray(votes, np.float64))


@dataclass(frozen=True)
class DirectionPeaks:
    """Peaks on the direction sphere, most votes first (ties: lower grid index first)."""

    indices: Int
    directions: Points
    votes: Float

    def __len__(self) -> int:
        return len(self.indices)


def direction_peaks(
    votes: Float,
    grid: DirectionGrid,
    *,
    min_separation: float = 6.0,
    num_peaks: int | None = None,
    threshold: float | None = None,
) -> DirectionPeaks:
    """Local maxima of ``votes`` on the sphere, at least ``min_separation`` degrees apart.

    Parameters
    ----------
    votes : (N,) float64
        One value per grid direction.
    grid : DirectionGrid
    min_separation : float
        Degrees. A direction is a candidate when no direction within this angle has more votes;
        accepted peaks suppress the candidates within it.
    num_peaks : int, optional
    threshold : float, optional
        Peaks have more votes than this (and more than zero); default zero.

    Notes
    -----
    Ranking and suppression are :func:`houghcore.vote.peaks.rank_and_suppress`'s, with the
    sphere's own neighbourhood and angular suppression.
    """
    from houghcore.vote.peaks import rank_and_suppress

    v = np.asarray(votes, dtype=np.float64)
    if v.shape != (len(grid),):
        raise ValueError(f"votes of shape {v.shape} do not match a grid of {len(grid)} directions")
    if not min_separation > 0:
        raise ValueError(f"min_separation must be positive degrees, got {min_separation}")
    sep = np.radians(min_separation)
    nb = _neighbourhood(len(grid), sep, None)
    local_max = np.full(len(v), -np.inf)
    rows = np.repeat(np.arange(len(v)), np.diff(nb.indptr))
    np.maximum.at(local_max, rows, v[nb.indices])
    d = grid.directions
    cos_sep = np.cos(sep)
    # votes above the threshold: the least float64 >= it is the one after it
    thr = 0.0 if threshold is None else np.nextafter(float(threshold), np.inf)
    idx, _ = rank_and_suppress(
        v,
        min_distance=None,
        num_peaks=num_peaks,
        threshold=thr,
        local_max=local_max,
        near=lambda kept, i: np.max(np.abs(d[kept] @ d[i])) > cos_sep,
    )
    return DirectionPeaks(idx, d[idx], v[idx])

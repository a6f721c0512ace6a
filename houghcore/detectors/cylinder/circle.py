"""The circle Hough across a cylinder axis: a 2-D accumulator of the faces' normal lines,
its peaks, the robust 2-D centre of the lines through a peak and the histogram of radii.

Projected on the plane across the axis, a cylinder's normal lines pass through the circle
centre, so each line votes along its length (:func:`circle_hough`); the accumulator's local
maxima (:func:`circle_peaks`) are refined to the reweighted least-squares point of the lines
near them (:func:`robust_centre_2d`), and the distances to it of those lines' faces vote in a
1-D histogram whose peaks are the radii, several for coaxial walls (:func:`radius_histogram`).

Notes
-----
2-D points are ``(x . u, x . v)`` for a world (or local) point ``x`` and an orthonormal pair
``u, v`` across the axis; accumulator cell ``(i, j)`` covers ``origin + cell * [i, i + 1) x
[j, j + 1)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors.sphere import MAD_TO_SIGMA
from houghcore.typed import Float, Int


@dataclass(frozen=True)
class CircleVotes:
    """The circle Hough across one axis, in world units.

    Cell ``(i, j)`` has its centre at ``origin + cell * (i + 0.5, j + 0.5)`` in the
    coordinates ``(x . u, x . v)`` of a world point ``x``; ``centers`` are the peaks tried
    (cell centres, in the same coordinates).
    """

    axis: Float
    u: Float
    v: Float
    origin: Float
    cell: float
    votes: Float = field(repr=False)
    centers: Float = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass(frozen=True)
class RadiusHistogram:
    """Distances to one circle centre of the faces whose lines pass through it (world units)."""

    centers: Float
    votes: Float



def circle_hough(points: Float, directions: Float, weights: Float, *, origin: Float, cell: float,
                 shape: tuple[int, int]) -> Float:
    """2-D accumulator of lines ``p_i + t d_i``: each line adds ``w_i`` to every cell it passes
    (sampled every 0.8 cell), both ways from ``p_i``. ``points``, ``directions``: (k, 2)."""
    from houghcore.detectors._kernels import circle_votes

    reach = cell * float(np.hypot(*shape))
    t = np.arange(-reach, reach + 0.4 * cell, 0.8 * cell)
    votes = circle_votes(points, directions, weights, t, origin, cell, shape)   # numba, numpy's order
    return votes.reshape(shape)


def circle_peaks(votes: Float, *, num_peaks: int, min_distance: int = 3, min_ratio: float = 0.1) -> Int:
    """``(k, 2)`` cell indices of the smoothed accumulator's local maxima, most votes first;
    at least ``min_ratio`` of the highest."""
    from scipy import ndimage

    from houghcore.vote.peaks import rank_and_suppress

    s = ndimage.gaussian_filter(votes, 1.0, mode="constant")
    flat, _ = rank_and_suppress(s, min_distance=min_distance, num_peaks=num_peaks, threshold=min_ratio * s.max())
    return np.stack(np.unravel_index(flat, s.shape), axis=1).astype(np.int64).reshape(-1, 2)


def line_distances_2d(points: Float, directions: Float, c: Float) -> Float:
    """Distance of ``c`` to each 2-D line ``p_i + t d_i`` (unit ``d_i``)."""
    return np.abs((points[:, 0] - c[0]) * directions[:, 1] - (points[:, 1] - c[1]) * directions[:, 0])


def robust_centre_2d(points: Float, directions: Float, start: Float, *, scale: float,
                     iterations: int = 8) -> Float:
    """Reweighted least-squares point of 2-D lines (unit ``directions``), from ``start``.

    Each round solves ``sum w_i n_i n_i^T x = sum w_i n_i n_i^T p_i`` (``n_i`` normal to line
    ``i``) about the current point; lines farther than ``max(2.5 sigma, scale)`` get no weight
    (sigma from the median distance), as :func:`houghcore.detectors.sphere.robust_line_center` in 3-D.
    """
    c = np.asarray(start, np.float64)
    n = np.stack([-directions[:, 1], directions[:, 0]], axis=1)
    for _ in range(iterations):
        dist = line_distances_2d(points, directions, c)
        w = (dist <= max(2.5 * MAD_TO_SIGMA * float(np.median(dist)), scale)).astype(np.float64)
        A = (n * w[:, None]).T @ n
        if w.sum() < 2 or np.linalg.eigvalsh(A)[0] <= 1e-9 * np.trace(A):
            break                                     # (nearly) parallel lines: no point
        x = np.linalg.solve(A, (n * (w * np.einsum("ij,ij->i", n, points - c))[:, None]).sum(axis=0))
        c = c + x
        if np.linalg.norm(x) < 1e-9 * scale:
            break
    return c


def radius_histogram(distances: Float, weights: Float, *, bin_size: float) -> tuple[Float, Float, Int]:
    """Histogram of distances: ``(bin centres, votes, peak bins most votes first)``."""
    from scipy import ndimage

    k = np.floor(distances / bin_size).astype(np.int64)
    votes = (np.asarray(np.bincount(k, weights=weights, minlength=int(k.max()) + 2), np.float64)  # weighted: float64
             if len(k) else np.zeros(1))
    s = ndimage.gaussian_filter1d(votes, 1.0, mode="constant")
    mx = ndimage.maximum_filter1d(s, 5, mode="constant")
    peaks = np.flatnonzero((s >= mx) & (s > 0))
    return (np.arange(len(votes), dtype=np.float64) + 0.5) * bin_size, votes, peaks[np.lexsort((peaks, -s[peaks]))]

"""The 2-D Hough across an axis, shared by the cylinder, the cone and the torus: the
accumulator of lines (:func:`circle_hough`: each line votes along its length, so where many
meet is a peak), its peaks (:func:`circle_peaks`), the distances of a point to lines
(:func:`line_distances_2d`, :class:`LineIndex` for many queries), the robust point of the
lines through a peak (:func:`robust_centre_2d`) and the 1-D histogram of distances whose
peaks are radii (:func:`radius_histogram`).

Projected on the plane across a surface of revolution's axis, its normal lines pass through
one point (the circle centre of a cylinder, the circle of centres of a torus, the apex line
of a cone), which is why one accumulator serves all three.

Notes
-----
2-D points are ``(x . u, x . v)`` for a world (or local) point ``x`` and an orthonormal pair
``u, v`` across the axis; accumulator cell ``(i, j)`` covers ``origin + cell * [i, i + 1) x
[j, j + 1)``.
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._common.assign import MAD_TO_SIGMA
from houghcore.typed import Float, Int


def circle_hough(
    points: Float, directions: Float, weights: Float, *, origin: Float, cell: float, shape: tuple[int, int]
) -> Float:
    """2-D accumulator of lines ``p_i + t d_i``: each line adds ``w_i`` to every cell it passes
    (sampled every 0.8 cell), both ways from ``p_i``. ``points``, ``directions``: (k, 2)."""
    from houghcore.detectors._common._hough2d_kernels import circle_votes

    reach = cell * float(np.hypot(*shape))
    t = np.arange(-reach, reach + 0.4 * cell, 0.8 * cell)
    votes = circle_votes(points, directions, weights, t, origin, cell, shape)  # numba, numpy's order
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


class LineIndex:
    """The 2-D lines ``p_i + t d_i`` (unit ``d_i``) indexed for "which pass within ``radius``
    of ``c``": :meth:`near` is ``np.flatnonzero(line_distances_2d(points, directions, c) <=
    radius)``, exactly (the same distances, computed on a superset found first), at a cost
    of the lines near ``c`` rather than of all of them.

    Each line is ``n . (x - o) = rho`` with ``n = (d_1, -d_0)`` turned into ``[0, pi]`` (``o``
    the lines' mean point); lines are sorted by the bin of ``n``'s angle (``bins`` of width
    ``w``), then by ``rho``. A line of bin ``b`` within ``radius`` of ``c`` has ``|rho -
    n_b . (c - o)| <= radius + |c - o| w / 2`` (``n_b`` at the bin's middle angle; ``n`` turns
    by at most ``w / 2`` from it and ``n . q`` moves by at most ``|q|`` per radian), a range
    of the sorted ``rho`` found by one search per bin.
    """

    def __init__(self, points: Float, directions: Float, bins: int = 256) -> None:
        self.points = np.ascontiguousarray(points, np.float64)
        self.directions = np.ascontiguousarray(directions, np.float64)
        k = len(self.points)
        self.origin = self.points.mean(axis=0) if k else np.zeros(2)
        nx, ny = self.directions[:, 1].copy(), -self.directions[:, 0]
        theta = np.arctan2(ny, nx)
        flip = theta < 0
        theta = np.where(flip, theta + np.pi, theta)
        sign = np.where(flip, -1.0, 1.0)
        q = self.points - self.origin
        rho = sign * (nx * q[:, 0] + ny * q[:, 1])
        self.width = np.pi / bins
        b = np.minimum(np.floor(theta / self.width).astype(np.int64), bins - 1)
        self.order = np.lexsort((rho, b))
        span = float(np.abs(rho).max()) if k else 0.0
        self.stride = 2.0 * span + 4.0 + 1.0  # keys of two bins never overlap
        self.key = b[self.order] * self.stride + rho[self.order]
        mid = (np.arange(bins) + 0.5) * self.width
        self.mid = np.stack([np.cos(mid), np.sin(mid)], 1)
        self.base = np.arange(bins) * self.stride
        self.span = span

    def near(self, c: Float, radius: float) -> Int:
        """Ascending indices of the lines within ``radius`` of ``c`` (as ``line_distances_2d``)."""
        if not len(self.points):
            return np.zeros(0, np.int64)
        q = np.asarray(c, np.float64)[:2] - self.origin
        slack = radius + float(np.hypot(*q)) * 0.5 * self.width
        slack = slack * (1 + 1e-9) + 1e-12 * (1.0 + self.span + float(np.hypot(*q)))
        if slack >= 0.5 * self.stride - 1.0:  # a huge radius: every line
            cand = np.arange(len(self.points))
        else:  # numba: the ranges, sorted, then measured
            from houghcore.detectors._common._hough2d_kernels import near_lines

            return near_lines(
                self.key,
                self.order,
                self.base,
                self.mid,
                q,
                slack,
                self.points,
                self.directions,
                np.asarray(c, np.float64)[:2],
                float(radius),
            )
        return cand[line_distances_2d(self.points[cand], self.directions[cand], c) <= radius]


def robust_centre_2d(points: Float, directions: Float, start: Float, *, scale: float, iterations: int = 8) -> Float:
    """Reweighted least-squares point of 2-D lines (unit ``directions``), from ``start``.

    Each round solves ``sum w_i n_i n_i^T x = sum w_i n_i n_i^T p_i`` (``n_i`` normal to line
    ``i``) about the current point; lines farther than ``max(2.5 sigma, scale)`` get no weight
    (sigma from the median distance), as :func:`houghcore.detectors.radius.robust_line_center` in 3-D.
    Compiled (:func:`houghcore.detectors._common._hough2d_kernels.robust_centre`): it runs at every circle peak.
    """
    from houghcore.detectors._common._hough2d_kernels import robust_centre

    return robust_centre(points, directions, start, scale, iterations, 2.5 * MAD_TO_SIGMA)  # numba, one call


def radius_histogram(distances: Float, weights: Float, *, bin_size: float) -> tuple[Float, Float, Int]:
    """Histogram of distances: ``(bin centres, votes, peak bins most votes first)``."""
    from scipy import ndimage

    k = np.floor(distances / bin_size).astype(np.int64)
    votes = (
        np.asarray(np.bincount(k, weights=weights, minlength=int(k.max()) + 2), np.float64)  # weighted: float64
        if len(k)
        else np.zeros(1)
    )
    s = ndimage.gaussian_filter1d(votes, 1.0, mode="constant")
    mx = ndimage.maximum_filter1d(s, 5, mode="constant")
    peaks = np.flatnonzero((s >= mx) & (s > 0))
    return (np.arange(len(votes), dtype=np.float64) + 0.5) * bin_size, votes, peaks[np.lexsort((peaks, -s[peaks]))]

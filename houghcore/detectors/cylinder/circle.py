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

from houghcore.detectors._assign import MAD_TO_SIGMA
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


def circle_hough(
    points: Float, directions: Float, weights: Float, *, origin: Float, cell: float, shape: tuple[int, int]
) -> Float:
    """2-D accumulator of lines ``p_i + t d_i``: each line adds ``w_i`` to every cell it passes
    (sampled every 0.8 cell), both ways from ``p_i``. ``points``, ``directions``: (k, 2)."""
    from houghcore.detectors.cylinder._kernels import circle_votes

    reach = cell * float(np.hypot(*shape))
    t = np.arange(-reach, reach + 0.4 * cell, 0.8 * cell)
    votes = circle_votes(points, directions, weights, t, origin, cell, shape)  # numba, numpy's order
    return votes.reshape(shape)


def coincident_weights(
    points: Float, directions: Float, patches, cell: float, *, angle: float = 0.5, min_patches: int = 4
) -> Float:
    """Per 2-D line, one over the number of connected ``patches`` (a label per line) with a
    line that coincides with it (direction within about ``angle`` degrees either way, offset
    within about a quarter ``cell``: the same or a neighbouring bin of each) when there are
    ``min_patches`` or more, else 1. The walls of pockets in rows are coplanar, so their
    normal lines lie on common lines, and where two such bundles cross they outvote every
    fillet's centre; a part's regular tessellation puts the lines of two or three opposite
    walls on one line by chance, and lines of one patch (a cylinder's column of faces, one
    wall) keep their whole vote."""
    theta = np.mod(np.arctan2(directions[:, 1], directions[:, 0]), np.pi)
    normal = np.stack([-np.sin(theta), np.cos(theta)], 1)
    offset = np.einsum("ij,ij->i", points, normal)
    n_angles = int(round(180.0 / angle))
    a = np.minimum((theta / np.pi * n_angles).astype(np.int64), n_angles - 1)
    b = np.floor(offset / (0.25 * cell)).astype(np.int64)
    span = int(np.abs(b).max()) + 2  # offsets of the bins, negated ones included, lie in [-span, span]

    def key(aa, bb):
        return aa * (2 * span + 1) + (bb + span)

    patch = np.asarray(patches, np.int64)
    own = np.unique(np.stack([a, b, patch], 1), axis=0)  # (bin, patch) once each
    rows = []
    for da in (-1, 0, 1):
        ta = own[:, 0] + da
        wrap = (ta < 0) | (ta >= n_angles)  # theta + pi is the same line, its offset negated
        tb = np.where(wrap, -own[:, 1] - 1, own[:, 1])
        for db in (-1, 0, 1):
            rows.append(np.stack([key(np.mod(ta, n_angles), tb + db), own[:, 2]], 1))
    near = np.unique(np.concatenate(rows), axis=0)  # (bin, a patch with a line in or next to it)
    bins, count = np.unique(near[:, 0], return_counts=True)
    spread = count[np.searchsorted(bins, key(a, b))]
    return np.where(spread >= min_patches, 1.0 / spread, 1.0)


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
            from houghcore.detectors.cylinder._kernels import near_lines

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
    Compiled (:func:`houghcore.detectors.cylinder._kernels.robust_centre`): it runs at every circle peak.
    """
    from houghcore.detectors.cylinder._kernels import robust_centre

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

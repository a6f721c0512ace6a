"""The circle Hough across a cylinder axis, as the cylinder keeps it: the accumulator with the
grid that gives its bins coordinates (:class:`CircleVotes`), the histogram of radii about one
centre (:class:`RadiusHistogram`) and the down-weighting of lines that coincide across
patches (:func:`coincident_weights`).

Projected on the plane across the axis, a cylinder's normal lines pass through the circle
centre; the accumulator, its peaks, the robust centre of the lines through a peak and the
histogram of radii (several for coaxial walls) are the shared 2-D Hough of
:mod:`houghcore.detectors._common.hough2d`.

Notes
-----
2-D points are ``(x . u, x . v)`` for a world (or local) point ``x`` and an orthonormal pair
``u, v`` across the axis; accumulator cell ``(i, j)`` covers ``origin + cell * [i, i + 1) x
[j, j + 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.typed import Float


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

"""The cylinder axis Hough: face pairs vote for their normals' cross product on the direction
sphere, and an axis peak is refined against the faces around it.

A cylinder's normals lie on the great circle whose pole is its axis, so the great circles of
any two of its normals meet at the axis: the pair votes for ``n_i x n_j``
(:func:`houghcore.detectors._common.axis_hough.direction_hough`, which the torus casts on its
faces' parallel directions too). An axis peak is refined to the smallest eigenvector of
``sum w n n^T`` over the faces whose normal is nearly perpendicular to it
(:func:`refine_axis`). Smoothing and peaks are :mod:`houghcore.detectors.directions`'.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors.directions import DirectionGrid, DirectionPeaks, fold
from houghcore.typed import Float, Points


@dataclass(frozen=True)
class AxisVotes:
    """The axis Hough of one round: smoothed pair votes on ``grid`` and the peaks tried."""

    grid: DirectionGrid
    votes: Float = field(repr=False)
    peaks: DirectionPeaks = field(repr=False)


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

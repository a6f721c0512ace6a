"""How far a set of faces turns about an axis: the cylinder, cone and torus gates all ask
that their faces cover at least ``min_arc`` degrees of it (:func:`angular_span`).

Notes
-----
Angles are measured in the plane across the axis, in the basis
:func:`houghcore.model.frames.plane_basis` gives it.
"""

from __future__ import annotations

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.typed import Float, Int
from houghcore.vote.normals import FaceFrames


def angular_span(frames: FaceFrames, faces: Int, axis_point: Float, axis: Float) -> float:
    """Degrees of turn about the axis the faces' centroids cover (360 minus the largest gap)."""
    u, v = plane_basis(axis)
    p = frames.centroids[faces] - axis_point
    phi = np.sort(np.arctan2(p @ v, p @ u))
    if len(phi) < 2:
        return 0.0
    gaps = np.diff(np.concatenate([phi, phi[:1] + 2 * np.pi]))
    return float(np.degrees(2 * np.pi - gaps.max()))

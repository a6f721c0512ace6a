"""How far a set of faces turns about an axis: the cylinder, cone and torus gates all ask
that their faces cover at least ``min_arc`` degrees of it (:func:`angular_span`); and how much
of the surface they claim about it their area covers (:func:`covered_share`, the cone's gate).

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


#: Sectors about the axis in which :func:`covered_share` measures the band each patch claims.
SECTORS = 36


def covered_share(
    frames: FaceFrames, faces: Int, vertices, local_faces, axis_point: Float, axis: Float, along, band
) -> float:
    """The share of the surface the faces claim that their area covers. The claim is measured
    per connected patch of the faces and per sector of :data:`SECTORS` about the axis (a
    sector's faces by their centroids): the band between the lowest and the highest of its
    faces' corners along the surface (``along(points)``, a coordinate along its generators),
    of area ``band(lo, hi)`` per radian; a sector within the patch's turn that holds none of
    its faces claims the patch's whole band. A ring narrow in places (a nut's chamfer, cut
    by its hexagon) then claims only its own width in each sector, and two rings far apart on
    one surface each their own band, not the gap between them; faces scattered about the
    axis claim the turn between them. The cylinder's gate still claims the whole frustum of
    its faces: measured per patch, scraps of a noisy capsule's caps passed."""
    from houghcore.detectors._common.assign import connected_patches

    faces = np.asarray(faces, np.int64)
    if not len(faces):
        return 0.0
    u, v = plane_basis(axis)
    p = frames.centroids[faces] - axis_point
    sector = np.minimum(((np.arctan2(p @ v, p @ u) + np.pi) / (2 * np.pi) * SECTORS).astype(np.int64), SECTORS - 1)
    patch = connected_patches(local_faces[faces], len(vertices))
    corners = along(vertices[local_faces[faces]].reshape(-1, 3)).reshape(-1, 3)
    low, high = corners.min(axis=1), corners.max(axis=1)
    claimed = 0.0
    for k in np.unique(patch):
        mine = patch == k
        lo = np.full(SECTORS, np.inf)
        hi = np.full(SECTORS, -np.inf)
        np.minimum.at(lo, sector[mine], low[mine])
        np.maximum.at(hi, sector[mine], high[mine])
        held = np.flatnonzero(np.isfinite(lo))
        # the patch's turn: every sector but those of the widest run of empty ones
        gaps = np.diff(np.concatenate([held, held[:1] + SECTORS]))
        widest = int(np.argmax(gaps))
        turn = (held[(widest + 1) % len(held)] + np.arange(SECTORS - gaps[widest] + 1)) % SECTORS
        empty = turn[~np.isfinite(lo[turn])]
        lo[empty], hi[empty] = low[mine].min(), high[mine].max()
        claimed += float(np.sum(band(lo[turn], hi[turn])))
    claimed *= 2 * np.pi / SECTORS
    return float(frames.areas[faces].sum()) / claimed if claimed > 0 else np.inf

"""The least-squares plane through points (:func:`fit_plane_points`), the convex outline of
points on a plane (:func:`plane_outline`) and which faces agree with a plane
(:class:`Agreement`, :func:`fit_agreeing`; see :mod:`houghcore.detectors.plane`, step 6): the
plane step's refit and outline, and the plane kind's (:mod:`houghcore.kinds.plane`), which
imports them when called; no record is built here."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.assign import MAD_TO_SIGMA, vertex_areas, weighted_median
from houghcore.model.frames import plane_basis
from houghcore.typed import Faces, Float, Int, Points
from houghcore.vote.normals import FaceFrames


def fit_plane_points(points: Points, *, weights: Float | None = None) -> tuple[Float, float, float]:
    """Least-squares plane through points: ``(unit normal, offset, rms)`` with ``n . x = d``.

    The normal is the smallest principal axis of the (weighted) centred points; its sign is
    arbitrary.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        raise ValueError(f"a plane fit needs at least 3 points, got {len(p)}")
    w = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if w.shape != (len(p),) or not np.all(w >= 0) or w.sum() <= 0:
        raise ValueError(f"weights must be {len(p)} non-negative numbers, not all zero")
    wc = w[:, None]
    mid = (p * wc).sum(axis=0) / wc.sum(axis=0)  # np.average's own sums, without its checks
    q = p - mid
    _, vecs = np.linalg.eigh((q * wc).T @ q)
    n = vecs[:, 0]
    res = q @ n
    return n, float(n @ mid), float(np.sqrt(np.multiply(res**2, w).sum() / w.sum()))


def plane_outline(points: Points, normal: Float, offset: float) -> Points:
    """Convex hull of ``points`` projected on the plane, counter-clockwise about ``normal``,
    without vertices on straight runs; empty when the points are collinear."""
    from scipy.spatial import ConvexHull, QhullError

    u, v = plane_basis(normal)
    q = np.stack([points @ u, points @ v], axis=1)
    try:
        hull = ConvexHull(q)
    except (QhullError, ValueError):
        return np.zeros((0, 3))
    xy = q[hull.vertices]
    # drop vertices on straight runs that rounding left in the hull (convex: all at once)
    e_in, e_out = xy - np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0) - xy
    turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    keep = turn > 1e-9 * np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
    xy = xy[keep] if keep.sum() >= 3 else xy
    return xy[:, :1] * u + xy[:, 1:] * v + offset * np.asarray(normal)


#: A face agrees with a plane when its normal is within this many times the spread of the
#: plane's faces' normals (their area-weighted median angle to its normal): for the tilts of
#: isotropic noise (Rayleigh distributed) that is 4.7 standard deviations, beyond which about
#: one face in 60000 falls (:class:`Agreement`).
SPREAD_FACTOR = 4.0

#: Degrees, the least angle :class:`Agreement` allows: an exact CAD plane's spread is rounding
#: (1e-5 degrees on float32 coordinates); this is well below the facet rows of any fillet an
#: export writes (its angular deflection, rarely under 5 degrees) and above the rounding of a
#: re-exported or welded mesh.
MIN_AGREEMENT = 1.0

#: Robust standard deviations of the plane's vertex residuals that bound a face's noise tilt
#: (:class:`Agreement`); the detector's ``tolerance_sigmas``.
NOISE_SIGMAS = 3.0


@dataclass(frozen=True)
class Agreement:
    """How far a face's normal may turn from a plane's for the face to be on it.

    Measured on the plane's own faces (its core: most of their area on the true face,
    :func:`plane_agreement`). Called with face indices, it gives their bounds in degrees: the
    largest of

    - :data:`SPREAD_FACTOR` times ``spread``, the area-weighted median angle between the core's
      normals and the plane's (either side). A fillet's first facet row among the core is a
      minority of its area and moves the median little; an exact CAD face has spread 0, a
      scan's plane degrees;
    - the tilt noise gives the face: a face of width ``w`` (twice its area over its longest
      edge) whose vertices lie within :data:`NOISE_SIGMAS` ``sigma`` of the plane turns by up
      to ``atan(2 * 3 sigma / w)``, ``sigma`` the robust standard deviation of the core's vertex
      distances to the plane (area-weighted; 0 on a CAD face): a small or thin face of a scan
      tilts more than the core's median, a fillet's row on a CAD part does not;
    - :data:`MIN_AGREEMENT`;

    and at most ``max_angle`` (the region's bound for every kind).
    """

    vertices: Points = field(repr=False)
    faces: Faces = field(repr=False)
    frames: FaceFrames = field(repr=False)
    spread: float  # degrees
    sigma: float  # mesh units
    max_angle: float  # degrees

    def __call__(self, which: Int) -> Float:
        which = np.asarray(which, np.int64)
        floor = max(SPREAD_FACTOR * self.spread, MIN_AGREEMENT)
        if self.sigma > 0 and len(which):
            tri = self.vertices[self.faces[which]]
            e = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
            longest = np.sqrt(np.einsum("kij,kij->ki", e, e).max(axis=1))
            width = 2 * self.frames.areas[which] / np.maximum(longest, 1e-300)
            noise = np.degrees(np.arctan2(2.0 * NOISE_SIGMAS * self.sigma, width))
            return np.minimum(np.maximum(noise, floor), self.max_angle)
        return np.full(len(which), min(floor, self.max_angle))


def plane_agreement(
    vertices: Points, faces: Faces, frames: FaceFrames, which: Int, normal: Float, offset: float, *, max_angle: float
) -> Agreement:
    """The :class:`Agreement` of the plane ``normal . x = offset`` measured on its faces
    ``which`` (no bound of its own, ``max_angle`` everywhere, when none has positive area)."""
    which = np.asarray(which, np.int64)
    ok = which[frames.valid[which]]
    if not len(ok):
        return Agreement(vertices, faces, frames, np.inf, 0.0, float(max_angle))
    w = frames.areas[ok]
    spread = weighted_median(np.degrees(np.arccos(np.clip(np.abs(frames.normals[ok] @ normal), 0.0, 1.0))), w)
    used, vw = vertex_areas(faces, ok, frames.areas, len(vertices))
    sigma = MAD_TO_SIGMA * weighted_median(np.abs(vertices[used] @ normal - offset), vw)
    return Agreement(vertices, faces, frames, float(spread), float(sigma), float(max_angle))


def fit_agreeing(
    vertices: Points,
    faces: Faces,
    which: Int,
    normal: Float,
    *,
    frames: FaceFrames | None = None,
    max_angle: float = 90.0,
    rounds: int = 5,
) -> tuple[Float, float, Int] | None:
    """The plane of the faces ``which`` fitted on those whose normals agree with it:
    ``(unit normal, offset, agreeing faces)``, the normal on the side of ``normal``; None when
    fewer than 3 vertices are left to fit.

    From an area-weighted fit on all of them (:func:`fit_plane_points` on
    :func:`~houghcore.detectors._common.assign.vertex_areas`: a fillet's rows are many vertices
    but little area), the faces within their :class:`Agreement` with the plane (measured on all
    of ``which``) are kept and the plane fitted on them again, until they no longer change (at
    most ``rounds`` fits): the union of a CAD face and its fillet's first row comes out as the
    face's plane, exactly. ``frames`` are the faces' frames (the whole mesh's); computed
    for ``which`` when not given. ``max_angle`` caps the :class:`Agreement` (by default no
    cap: a scan's plane keeps every face its spread allows).
    """
    from houghcore.vote.normals import face_frames

    which = np.asarray(which, np.int64)
    if frames is None:  # the frames of ``which`` alone, numbered 0..k-1
        f = faces[which]
        sub, local = face_frames(vertices, f), np.arange(len(which))
    else:
        sub, local, f = frames, which, faces
    kept = local
    n = d = None
    for it in range(rounds):
        used, vw = vertex_areas(f, kept, sub.areas, len(vertices))
        if len(used) < 3:
            break
        n, d, _ = fit_plane_points(vertices[used], weights=vw)
        if n @ normal < 0:
            n, d = -n, -d
        if it == rounds - 1:
            break
        bound = plane_agreement(vertices, f, sub, local, n, d, max_angle=max_angle)(local)
        agree = (np.abs(sub.normals[local] @ n) >= np.cos(np.radians(bound))) | ~sub.valid[local]
        if np.array_equal(local[agree], kept):
            break
        kept = local[agree]
    if n is None or d is None:
        return None
    return n, float(d), (which[kept] if frames is None else kept)


__all__ = [
    "MIN_AGREEMENT",
    "NOISE_SIGMAS",
    "SPREAD_FACTOR",
    "Agreement",
    "fit_agreeing",
    "fit_plane_points",
    "plane_agreement",
    "plane_outline",
]

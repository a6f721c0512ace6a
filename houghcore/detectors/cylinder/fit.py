"""The cylinder surface against the mesh: signed distances, cosines of the normals with the
radial direction, the robust geometric refit through points and the assignment of faces.

The refit (:func:`fit_cylinder_points`) is robust Gauss-Newton (soft-L1 IRLS) of
``|(p - x0) x a| - r``, each point weighted by the area it stands for; the assignment
(:func:`assign_cylinder_faces`) takes the faces whose vertices are within a tolerance of the
surface and whose normal is within an angle of the radial direction, in connected patches
(as for spheres, :func:`houghcore.detectors._common.assign.assign_faces`).
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._common.assign import assign_faces
from houghcore.typed import Bool, Faces, Float, Int, Points
from houghcore.vote.normals import FaceFrames


def basis_across(a: Float) -> tuple[Float, Float]:
    """A cheap orthonormal pair across the unit vector ``a`` (inner loops)."""
    e = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.6 else np.array([0.0, 1.0, 0.0])
    u = e - (e @ a) * a
    u /= np.sqrt(u @ u)
    return u, np.array([a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]])


def cylinder_residuals(points: Points, axis_point: Float, axis: Float, radius: float) -> Float:
    """Signed distance of points to the infinite cylinder surface (positive outside)."""
    p = points - axis_point
    radial = p - (p @ axis)[:, None] * axis
    return np.linalg.norm(radial, axis=1) - radius


def fit_cylinder_points(
    points: Points,
    *,
    init: tuple[Float, Float, float],
    weights: Float | None = None,
    f_scale: float | None = None,
    max_points: int = 200_000,
    iterations: int = 50,
) -> tuple[Float, Float, float, float]:
    """Geometric least-squares cylinder through points: ``(axis_point, axis, radius, rms)``.

    Gauss-Newton on the distances ``|(p - x0) x a| - r`` from ``init = (x0, a, r)``,
    iteratively reweighted with the soft-L1 loss of scale ``f_scale`` (default 1 % of r) and
    multiplied by ``weights`` (e.g. the surface area each vertex stands for). Each
    step moves ``x0`` across the axis (2), tilts ``a`` (2) and changes ``r`` (1); ``x0`` is
    kept at the foot of the points' mean. Coordinates are centred and scaled first, so the fit
    is the same in any unit and far from the origin.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 5:
        raise ValueError(f"a cylinder fit needs at least 5 points, got {len(p)}")
    pw = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if pw.shape != (len(p),) or not np.all(pw >= 0) or pw.sum() <= 0:
        raise ValueError(f"weights must be {len(p)} non-negative numbers, not all zero")
    if len(p) > max_points:
        stride = int(np.ceil(len(p) / max_points))
        p, pw = p[::stride], pw[::stride]
    mid = p.mean(axis=0)
    q = p - mid
    unit = float(np.sqrt((q * q).sum(axis=1).mean())) or 1.0
    q /= unit
    x0 = (np.asarray(init[0], np.float64) - mid) / unit
    a = np.asarray(init[1], np.float64) / np.linalg.norm(init[1])
    r = float(init[2]) / unit
    fs = 1e-2 * r if f_scale is None else max(f_scale / unit, 1e-9 * r)
    from houghcore.detectors.cylinder._kernels import cylinder_gauss_newton

    # numba: the rounds, the final foot of x0 and the weighted rms in one call
    # (ignore: _kernels.cylinder_gauss_newton is annotated with 3 of the 4 values it returns; drop with that fix)
    x0, a, r, rms = cylinder_gauss_newton(q, pw, x0, a, r, fs, iterations)
    rms *= unit
    return x0 * unit + mid, a, r * unit, rms


# --------------------------------------------------------------------------- faces
def cylinder_cosines(frames: FaceFrames, axis_point: Float, axis: Float, which: Int | None = None) -> Float:
    """Cosine between each face normal (of ``which``, default all) and the direction from the
    axis to its centroid."""
    c = frames.centroids if which is None else frames.centroids[which]
    n = frames.normals if which is None else frames.normals[which]
    p = c - axis_point
    radial = p - (p @ axis)[:, None] * axis
    length = np.linalg.norm(radial, axis=1)
    length[length == 0] = 1.0
    return np.einsum("ij,ij->i", n, radial) / length


def assign_cylinder_faces(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    *,
    axis_point: Float,
    axis: Float,
    radius: float,
    tolerance: float,
    max_angle: float,
    sign: int = 0,
    allowed: Bool | None = None,
    min_patch: float = 0.05,
) -> Int:
    """Faces on the cylinder: all vertices within ``tolerance`` of the surface and the normal
    within ``max_angle`` degrees of the radial direction (outwards for ``sign = 1``, inwards
    for -1, either for 0); patches smaller than ``min_patch`` of the largest are dropped."""
    res = cylinder_residuals(vertices, axis_point, axis, radius)
    ok = np.ones(len(faces), bool) if allowed is None else allowed
    return assign_faces(
        res,
        faces,
        frames,
        cylinder_cosines(frames, axis_point, axis),
        tolerance=tolerance,
        max_angle=max_angle,
        sign=sign,
        allowed=ok,
        min_patch=min_patch,
    )

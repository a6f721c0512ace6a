"""The cone surface against the mesh: signed distances to the generators, the cosines of the
face normals with the cone's, and the robust geometric refit through points.
"""
from __future__ import annotations

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.typed import Float, Points
from houghcore.vote.normals import FaceFrames

__all__ = ["cone_cosines", "cone_residuals", "fit_cone_points"]


def cone_residuals(points: Points, apex: Float, axis: Float, half_angle: float) -> Float:
    """Signed distance to the double cone's generator lines (positive outside)."""
    p = points - apex
    t = p @ axis
    rho = np.linalg.norm(p - t[:, None] * axis, axis=1)
    return rho * np.cos(half_angle) - np.abs(t) * np.sin(half_angle)


def fit_cone_points(points: Points, *, init: tuple[Float, Float, float], weights: Float | None = None,
                    f_scale: float | None = None, max_points: int = 20_000) -> tuple[Float, Float, float, float]:
    """Geometric least-squares cone through points: ``(apex, axis, half_angle, rms)``.

    Robust (soft-L1 of scale ``f_scale``, default 1 % of the points' spread) least squares of
    :func:`cone_residuals` from ``init = (apex, axis, half_angle)`` over the apex (3), the
    axis tilt (2) and the half-angle (1), in centred and scaled coordinates; ``weights``
    multiply the residuals' squares (the area each point stands for).
    """
    from scipy.optimize import least_squares

    p = np.asarray(points, np.float64)
    if len(p) < 6:
        raise ValueError(f"a cone fit needs at least 6 points, got {len(p)}")
    pw = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if len(p) > max_points:
        stride = int(np.ceil(len(p) / max_points))
        p, pw = p[::stride], pw[::stride]
    mid = p.mean(axis=0)
    unit = float(np.sqrt(((p - mid) ** 2).sum(axis=1).mean())) or 1.0
    q = (p - mid) / unit
    sw = np.sqrt(pw / pw.mean())
    a0 = np.asarray(init[1], np.float64) / np.linalg.norm(init[1])
    u, v = plane_basis(a0)

    def unpack(x):
        a = a0 + x[3] * u + x[4] * v
        return x[:3], a / np.linalg.norm(a), x[5]

    def fun(x):
        apex, a, alpha = unpack(x)
        return sw * cone_residuals(q, apex, a, alpha)

    def jac(x):
        apex, a, alpha = unpack(x)
        norm = np.linalg.norm(a0 + x[3] * u + x[4] * v)
        d = q - apex
        t = d @ a
        radial = d - t[:, None] * a
        rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-300)
        rh = radial / rho[:, None]
        c, s, sg = np.cos(alpha), np.sin(alpha), np.sign(t)
        J = np.empty((len(q), 6))
        J[:, :3] = -(c * rh - (sg * s)[:, None] * a)
        for col, e in ((3, u), (4, v)):
            de = (e - (e @ a) * a) / norm
            J[:, col] = c * (-t * (rh @ de)) - sg * s * (d @ de)
        J[:, 5] = -rho * s - np.abs(t) * c
        return J * sw[:, None]

    x0 = np.concatenate([(np.asarray(init[0], np.float64) - mid) / unit, [0.0, 0.0, float(init[2])]])
    fs = 1e-2 if f_scale is None else max(f_scale / unit, 1e-9)
    res = least_squares(fun, x0, jac=jac, loss="soft_l1", f_scale=fs, x_scale="jac", max_nfev=50)
    apex, a, alpha = unpack(res.x)
    if alpha < 0:
        alpha = -alpha
    t = (q - apex) @ a
    if np.average(t, weights=pw) < 0:                  # the axis points into the nappe of the points
        a = -a
    rms = float(np.sqrt(np.average(cone_residuals(q, apex, a, alpha) ** 2, weights=pw))) * unit
    return apex * unit + mid, a, float(alpha), rms


def cone_cosines(frames: FaceFrames, apex: Float, axis: Float, alpha: float) -> Float:
    """Cosine between each face normal and the outward cone normal at its centroid."""
    p = frames.centroids - apex
    t = p @ axis
    radial = p - t[:, None] * axis
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
    return np.einsum("ij,ij->i", frames.normals, np.cos(alpha) * radial - np.sin(alpha) * axis)

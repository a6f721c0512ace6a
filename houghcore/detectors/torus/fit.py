"""The torus surface against the mesh: signed distances, the cosines of the face normals with
the torus's, and the robust geometric refit through points.
"""
from __future__ import annotations

import numpy as np

from houghcore.detectors.directions import fold
from houghcore.model.frames import plane_basis
from houghcore.typed import Float, Points
from houghcore.vote.normals import FaceFrames

__all__ = ["fit_torus_points", "torus_cosines", "torus_residuals"]


def torus_residuals(points: Points, center: Float, axis: Float, major: float, minor: float) -> Float:
    """Signed distance to the torus (positive outside the tube)."""
    p = points - center
    t = p @ axis
    rho = np.linalg.norm(p - t[:, None] * axis, axis=1)
    return np.hypot(rho - major, t) - minor


def fit_torus_points(points: Points, *, init: tuple, weights: Float | None = None, f_scale: float | None = None,
                     max_points: int = 20_000) -> tuple[Float, Float, float, float, float]:
    """Geometric least-squares torus through points: ``(center, axis, R, r, rms)``.

    Robust (soft-L1 of scale ``f_scale``, default 1 % of the points' spread) least squares of
    :func:`torus_residuals` from ``init = (center, axis, R, r)`` over the centre (3), the axis
    tilt (2) and both radii, in centred and scaled coordinates; ``weights`` multiply the
    residuals' squares.
    """
    from scipy.optimize import least_squares

    p = np.asarray(points, np.float64)
    if len(p) < 7:
        raise ValueError(f"a torus fit needs at least 7 points, got {len(p)}")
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
        return x[:3], a / np.linalg.norm(a), x[5], x[6]

    def fun(x):
        return sw * torus_residuals(q, *unpack(x))

    def jac(x):
        c, a, big, _ = unpack(x)
        norm = np.linalg.norm(a0 + x[3] * u + x[4] * v)
        d = q - c
        t = d @ a
        radial = d - t[:, None] * a
        rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-300)
        rh = radial / rho[:, None]
        dist = np.maximum(np.hypot(rho - big, t), 1e-300)
        g0, g1 = (rho - big) / dist, t / dist
        J = np.empty((len(q), 7))
        J[:, :3] = -(g0[:, None] * rh + g1[:, None] * a)
        for col, e in ((3, u), (4, v)):
            de = (e - (e @ a) * a) / norm
            J[:, col] = g0 * (-t * (rh @ de)) + g1 * (d @ de)
        J[:, 5] = -g0
        J[:, 6] = -1.0
        return J * sw[:, None]

    x0 = np.concatenate([(np.asarray(init[0], np.float64) - mid) / unit, [0.0, 0.0, init[2] / unit, init[3] / unit]])
    fs = 1e-2 if f_scale is None else max(f_scale / unit, 1e-9)
    res = least_squares(fun, x0, jac=jac, loss="soft_l1", f_scale=fs, x_scale="jac", max_nfev=50)
    c, a, big, small = unpack(res.x)
    small = abs(small)
    rms = float(np.sqrt(np.average(torus_residuals(q, c, a, big, small) ** 2, weights=pw))) * unit
    return c * unit + mid, fold(a), float(big * unit), float(small * unit), rms


def torus_cosines(frames: FaceFrames, c: Float, a: Float, big: float) -> Float:
    p = frames.centroids - c
    t = p @ a
    radial = p - t[:, None] * a
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
    off = frames.centroids - (c + big * radial)
    off /= np.maximum(np.linalg.norm(off, axis=1, keepdims=True), 1e-300)
    return np.einsum("ij,ij->i", frames.normals, off)

"""The cone surface against the mesh: signed distances to the generators and the robust
geometric refit through points (the cosines of the face normals with the cone's are the cone
kind's, :func:`houghcore.kinds.cone.cosines`).
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._axial_fit import axial_fit
from houghcore.typed import Float, Points

__all__ = ["cone_residuals", "fit_cone_points"]


def cone_residuals(points: Points, apex: Float, axis: Float, half_angle: float) -> Float:
    """Signed distance to the double cone's generator lines (positive outside)."""
    p = points - apex
    t = p @ axis
    rho = np.linalg.norm(p - t[:, None] * axis, axis=1)
    return rho * np.cos(half_angle) - np.abs(t) * np.sin(half_angle)


def fit_cone_points(
    points: Points,
    *,
    init: tuple[Float, Float, float],
    weights: Float | None = None,
    f_scale: float | None = None,
    max_points: int = 20_000,
) -> tuple[Float, Float, float, float]:
    """Geometric least-squares cone through points: ``(apex, axis, half_angle, rms)``.

    Robust (soft-L1 of scale ``f_scale``, default 1 % of the points' spread) least squares of
    :func:`cone_residuals` from ``init = (apex, axis, half_angle)`` over the apex (3), the
    axis tilt (2) and the half-angle (1), in centred and scaled coordinates; ``weights``
    multiply the residuals' squares (the area each point stands for).
    """
    fit = axial_fit(points, weights, init[1], minimum=6, max_points=max_points, what="cone")
    q, sw = fit.q, fit.root_weights

    def unpack(x):
        a, _ = fit.axis(x)
        return x[:3], a, x[5]

    def fun(x):
        apex, a, alpha = unpack(x)
        return sw * cone_residuals(q, apex, a, alpha)

    def jac(x):
        apex, a, alpha = unpack(x)
        d, t, rho, rh = fit.axial(apex, a)
        c, s, sg = np.cos(alpha), np.sin(alpha), np.sign(t)
        J = np.empty((len(q), 6))
        J[:, :3] = -(c * rh - (sg * s)[:, None] * a)
        for col, de in fit.tilts(a, fit.axis(x)[1]):
            J[:, col] = c * (-t * (rh @ de)) - sg * s * (d @ de)
        J[:, 5] = -rho * s - np.abs(t) * c
        return J * sw[:, None]

    apex, a, alpha = unpack(fit.solve(fun, jac, fit.start(init[0], float(init[2])), f_scale))
    if alpha < 0:
        alpha = -alpha
    if np.average((q - apex) @ a, weights=fit.weights) < 0:  # the axis points into the nappe of the points
        a = -a
    return apex * fit.unit + fit.mid, a, float(alpha), fit.rms(cone_residuals(q, apex, a, alpha))

"""The torus surface against the mesh: signed distances and the robust geometric refit through
points (the cosines of the face normals with the torus's are the torus kind's,
:func:`houghcore.kinds.torus.cosines`).
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._axial_fit import axial_fit
from houghcore.detectors.directions import fold
from houghcore.typed import Float, Points

__all__ = ["fit_torus_points", "torus_residuals"]


def torus_residuals(points: Points, center: Float, axis: Float, major: float, minor: float) -> Float:
    """Signed distance to the torus (positive outside the tube)."""
    p = points - center
    t = p @ axis
    rho = np.linalg.norm(p - t[:, None] * axis, axis=1)
    return np.hypot(rho - major, t) - minor


def fit_torus_points(
    points: Points, *, init: tuple, weights: Float | None = None, f_scale: float | None = None, max_points: int = 20_000
) -> tuple[Float, Float, float, float, float]:
    """Geometric least-squares torus through points: ``(center, axis, R, r, rms)``.

    Robust (soft-L1 of scale ``f_scale``, default 1 % of the points' spread) least squares of
    :func:`torus_residuals` from ``init = (center, axis, R, r)`` over the centre (3), the axis
    tilt (2) and both radii, in centred and scaled coordinates; ``weights`` multiply the
    residuals' squares.
    """
    fit = axial_fit(points, weights, init[1], minimum=7, max_points=max_points, what="torus")
    q, sw = fit.q, fit.root_weights

    def unpack(x):
        a, _ = fit.axis(x)
        return x[:3], a, x[5], x[6]

    def fun(x):
        return sw * torus_residuals(q, *unpack(x))

    def jac(x):
        c, a, big, _ = unpack(x)
        d, t, rho, rh = fit.axial(c, a)
        dist = np.maximum(np.hypot(rho - big, t), 1e-300)
        g0, g1 = (rho - big) / dist, t / dist
        J = np.empty((len(q), 7))
        J[:, :3] = -(g0[:, None] * rh + g1[:, None] * a)
        for col, de in fit.tilts(a, fit.axis(x)[1]):
            J[:, col] = g0 * (-t * (rh @ de)) + g1 * (d @ de)
        J[:, 5] = -g0
        J[:, 6] = -1.0
        return J * sw[:, None]

    c, a, big, small = unpack(fit.solve(fun, jac, fit.start(init[0], init[2] / fit.unit, init[3] / fit.unit), f_scale))
    small = abs(small)
    rms = fit.rms(torus_residuals(q, c, a, big, small))
    return c * fit.unit + fit.mid, fold(a), float(big * fit.unit), float(small * fit.unit), rms

"""What the robust refits of the axial surfaces (cones, tori) share: the points thinned, centred
and scaled, the axis as a tilt of its first guess, the axial coordinates of the points, and
one soft-L1 least-squares solve (:func:`soft_l1_lm`).

A fit's parameters are ``x = (point (3), tilt (2), shape ...)``: a point of the axis (the
apex, the centre) in the fit's coordinates, the axis ``a0 + x[3] u + x[4] v`` normalised
(``u, v`` across the first guess ``a0``), then the surface's own parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.detectors._common.assign import MAD_TO_SIGMA, weighted_median
from houghcore.model.frames import plane_basis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class AxialFit:
    """The points of one fit in its coordinates (``(p - mid) / unit``), their weights."""

    q: Points
    weights: Float
    root_weights: Float  # sqrt of the weights over their mean: what multiplies the residuals
    mid: Float
    unit: float
    a0: Float
    u: Float
    v: Float

    def axis(self, x) -> tuple[Float, float]:
        """The unit axis of the parameters ``x`` and the norm it was divided by."""
        a = self.a0 + x[3] * self.u + x[4] * self.v
        norm = float(np.linalg.norm(a))
        return a / norm, norm

    def axial(self, point: Float, a: Float) -> tuple[Points, Float, Float, Points]:
        """Each point from ``point``: the offset, its height along ``a``, its distance from the
        axis (at least 1e-300) and the unit radial direction."""
        d = self.q - point
        t = d @ a
        radial = d - t[:, None] * a
        rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-300)
        return d, t, rho, radial / rho[:, None]

    def tilts(self, a: Float, norm: float):
        """``(column, d a / d x[column])`` of the two tilt parameters."""
        return [(col, (e - (e @ a) * a) / norm) for col, e in ((3, self.u), (4, self.v))]

    def start(self, point, *shape: float) -> Float:
        """The parameters of a first guess: ``point`` in fit coordinates, no tilt, ``shape``."""
        return np.concatenate([(np.asarray(point, np.float64) - self.mid) / self.unit, [0.0, 0.0, *shape]])

    def solve(self, fun, jac, x0: Float, f_scale: float | None) -> Float:
        """Soft-L1 least squares (``f_scale`` in mesh units; default 1 % of the spread): see
        :func:`soft_l1_lm`."""
        fs = 1e-2 if f_scale is None else max(f_scale / self.unit, 1e-9)
        return soft_l1_lm(fun, jac, x0, fs)

    def rms(self, residuals: Float) -> float:
        """Weighted RMS of residuals in fit coordinates, in mesh units."""
        return float(np.sqrt(np.average(residuals**2, weights=self.weights))) * self.unit


#: Most evaluations of the residuals one solve makes (as scipy's ``max_nfev``).
MAX_NFEV = 50


def soft_l1_lm(fun, jac, x0: Float, f_scale: float, *, max_nfev: int = MAX_NFEV, tol: float = 1e-8) -> Float:
    """Minimise ``sum(rho((fun(x) / f_scale) ** 2))``, ``rho(z) = 2 (sqrt(1 + z) - 1)`` (the
    soft-L1 loss of :func:`scipy.optimize.least_squares`), by Levenberg-Marquardt on the
    iteratively reweighted normal equations: weights ``rho'(z) = 1 / sqrt(1 + z)``, damping
    scaled by the diagonal (scipy's ``x_scale="jac"``), a step kept only when it lowers the
    cost. Stops when the cost falls by less than ``tol`` of itself, the step is below ``tol``
    of ``x``, or after ``max_nfev`` evaluations of ``fun``.

    A handful of parameters and a few thousand residuals: the 7 x 7 normal equations cost
    nothing, where scipy's trust region factors the whole Jacobian at every step (three to
    five times the time of the fits of cones and tori, measured on machined parts)."""
    x = np.asarray(x0, np.float64).copy()
    fs2 = f_scale * f_scale

    def cost(f):
        return float(np.sum(np.sqrt(1.0 + f * f / fs2) - 1.0))

    f = fun(x)
    c = cost(f)
    nfev, lam = 1, 1e-3
    while nfev < max_nfev and np.isfinite(c):
        J = jac(x)
        w = 1.0 / np.sqrt(1.0 + f * f / fs2)
        Jw = J * w[:, None]
        A = J.T @ Jw
        g = Jw.T @ f
        d = np.maximum(np.diag(A), 1e-12 * max(float(np.diag(A).max()), 1e-300))
        improved = False
        while nfev < max_nfev:
            try:
                dx = np.linalg.solve(A + lam * np.diag(d), -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                if lam > 1e12:
                    return x
                continue
            xn = x + dx
            fn = fun(xn)
            nfev += 1
            cn = cost(fn)
            if np.isfinite(cn) and cn < c:
                small = np.linalg.norm(dx) <= tol * (tol + np.linalg.norm(x))
                flat = c - cn <= tol * c
                x, f, c = xn, fn, cn
                lam = max(lam / 3.0, 1e-12)
                improved = True
                if small or flat:
                    return x
                break
            lam *= 4.0
            if lam > 1e12:
                return x
        if not improved:
            break
    return x


def axial_fit(
    points: Points, weights: Float | None, axis: Float, *, minimum: int, max_points: int, what: str
) -> AxialFit:
    """The fit's points: at least ``minimum`` (else ValueError), at most ``max_points`` (an even
    stride), centred on their mean and scaled to unit RMS spread; ``axis`` the first guess."""
    p = np.asarray(points, np.float64)
    if len(p) < minimum:
        raise ValueError(f"a {what} fit needs at least {minimum} points, got {len(p)}")
    pw = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if len(p) > max_points:
        stride = int(np.ceil(len(p) / max_points))
        p, pw = p[::stride], pw[::stride]
    mid = p.mean(axis=0)
    unit = float(np.sqrt(((p - mid) ** 2).sum(axis=1).mean())) or 1.0
    a0 = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    u, v = plane_basis(a0)
    return AxialFit((p - mid) / unit, pw, np.sqrt(pw / pw.mean()), mid, unit, a0, u, v)


def cosines_near(res: Float, faces, alive, assigned: Int, bound: float, cosines, frames, *surface) -> Float:
    """``cosines(frames, *surface, which)`` (a surface's cosines with the face normals, as
    :func:`houghcore.kinds.torus.cosines`) of the faces that
    :func:`reassign` may look at, zero elsewhere: the ``alive`` faces whose three vertices
    are within ``bound`` of the surface (``res``; pass ``max_tolerance * size``, the largest
    tolerance an assignment takes, so no other face can be assigned), and the ``assigned``
    ones, whose normals choose the side. The assignment is the one every cosine would give."""
    look = alive & (np.abs(res) <= bound)[faces].all(axis=1)
    look[assigned] = True
    cos = np.zeros(len(faces))
    cos[look] = cosines(frames, *surface, look)
    return cos


def reassign(
    res: Float, used: Int, vw: Float, size: float, cos: Float, assigned: Int, faces, frames, alive, opt
) -> tuple[Int, float] | None:
    """One assignment round of an axial surface: ``(faces, tolerance)``, or None when it is no
    such surface.

    The tolerance is ``tolerance_sigmas`` robust sigmas of the ``used`` vertices' residuals
    ``res`` (area weights ``vw``), at least ``min_tolerance`` and at most ``max_tolerance``
    times ``size`` (the surface's radius); the faces are those within it whose normal is within
    ``max_normal`` of the surface's (``cos``), on the side most of the ``assigned`` faces face,
    at least ``min_faces`` of them.
    """
    from houghcore.detectors._common.assign import assign_faces

    sigma = MAD_TO_SIGMA * weighted_median(np.abs(res[used]), vw)
    tol = max(opt.tolerance_sigmas * sigma, opt.min_tolerance * size)
    if tol > opt.max_tolerance * size:
        return None
    sign = 1 if np.mean(cos[assigned] > 0) >= 0.5 else -1
    new = assign_faces(
        res,
        faces,
        frames,
        cos,
        tolerance=tol,
        max_angle=opt.max_normal,
        sign=sign,
        allowed=alive,
        min_patch=opt.min_patch,
    )
    return (new, tol) if len(new) >= opt.min_faces else None

"""Compiled kernels of the cylinder step, each replacing a numpy loop that was all interpreter overhead.

- :func:`cylinder_gauss_newton`: the soft-L1 Gauss-Newton rounds of
  :func:`houghcore.detectors.cylinder.fit.fit_cylinder_points` in one call. The 5 x 5 normal
  equations are summed point by point instead of by BLAS, so results agree with the numpy
  rounds to rounding (about 1e-15 relative), not bit for bit.
- :func:`cylinder_terms`: the vertices' signed distances to a cylinder and the faces' radial
  cosines (:func:`houghcore.detectors.cylinder.fit.cylinder_residuals`,
  :func:`~houghcore.detectors.cylinder.fit.cylinder_cosines`) in one pass, equal to rounding.
- The circle Hough's own kernels (the accumulator, the lines near a point, their robust
  centre) are :mod:`houghcore.detectors._common._hough2d_kernels`, shared with the cone and torus.

Notes
-----
Inputs are small (a band of faces, a seed's vertices): the kernels run on the calling thread.
``fastmath=False`` keeps LLVM from fusing or reordering the floating-point operations."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from houghcore._kernel_args import readonly
from houghcore.typed import Float


@njit(cache=True, fastmath=False)
def _solve5(A, b):
    """Gaussian elimination with partial pivoting; ``ok`` False on an exactly zero pivot."""
    n = 5
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if M[p, k] == 0.0 or not np.isfinite(M[p, k]):
            return x, False
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = M[i, k] / M[k, k]
            for j in range(k, n):
                M[i, j] -= f * M[k, j]
            x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= M[k, j] * x[j]
        x[k] = s / M[k, k]
    return x, True


@njit(cache=True, fastmath=False)
def _cylinder_gn_kernel(q, pw, x0, a, r, fs, iterations):
    x0 = x0.copy()
    a = a.copy()
    n = q.shape[0]
    J = np.empty(5)
    for _ in range(iterations):
        xa = x0[0] * a[0] + x0[1] * a[1] + x0[2] * a[2]
        x0 = x0 - xa * a
        if abs(a[0]) < 0.6:  # houghcore.detectors.cylinder.fit._basis
            e0, e1, e2 = 1.0, 0.0, 0.0
        else:
            e0, e1, e2 = 0.0, 1.0, 0.0
        ea = e0 * a[0] + e1 * a[1] + e2 * a[2]
        u0, u1, u2 = e0 - ea * a[0], e1 - ea * a[1], e2 - ea * a[2]
        un = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / un, u1 / un, u2 / un
        v0 = a[1] * u2 - a[2] * u1
        v1 = a[2] * u0 - a[0] * u2
        v2 = a[0] * u1 - a[1] * u0
        A = np.zeros((5, 5))
        b = np.zeros(5)
        for i in range(n):
            d0, d1, d2 = q[i, 0] - x0[0], q[i, 1] - x0[1], q[i, 2] - x0[2]
            h = d0 * a[0] + d1 * a[1] + d2 * a[2]
            r0, r1, r2 = d0 - h * a[0], d1 - h * a[1], d2 - h * a[2]
            rho = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            if rho == 0.0:
                rho = 1e-300
            res = rho - r
            ru = (r0 * u0 + r1 * u1 + r2 * u2) / rho
            rv = (r0 * v0 + r1 * v1 + r2 * v2) / rho
            t = res / fs
            w = pw[i] / math.sqrt(1.0 + t * t)
            J[0], J[1], J[2], J[3], J[4] = ru, rv, h * ru, h * rv, 1.0
            for j in range(5):
                wj = J[j] * w
                b[j] += wj * res
                for k in range(j, 5):
                    A[j, k] += wj * J[k]
        for j in range(5):
            for k in range(j):
                A[j, k] = A[k, j]
        step, ok = _solve5(A, b)
        if not ok:
            step = np.linalg.lstsq(A, b, rcond=5 * 2.220446049250313e-16)[0]
        x0 = x0 + step[0] * np.array([u0, u1, u2]) + step[1] * np.array([v0, v1, v2])
        a = a + step[2] * np.array([u0, u1, u2]) + step[3] * np.array([v0, v1, v2])
        a = a / math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        r += step[4]
        if np.abs(step).max() < 1e-9 * max(abs(r), 1.0):
            break
    xa = x0[0] * a[0] + x0[1] * a[1] + x0[2] * a[2]
    x0 = x0 - xa * a
    r = abs(r)
    num = 0.0
    den = 0.0
    for i in range(n):
        d0, d1, d2 = q[i, 0] - x0[0], q[i, 1] - x0[1], q[i, 2] - x0[2]
        h = d0 * a[0] + d1 * a[1] + d2 * a[2]
        r0, r1, r2 = d0 - h * a[0], d1 - h * a[1], d2 - h * a[2]
        res = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2) - r
        num += pw[i] * res * res
        den += pw[i]
    return x0, a, r, math.sqrt(num / den)


def cylinder_gauss_newton(
    q: Float, weights: Float, x0: Float, axis: Float, r: float, f_scale: float, iterations: int
) -> tuple[Float, Float, float, float]:
    """The Gauss-Newton rounds of :func:`~houghcore.detectors.cylinder.fit.fit_cylinder_points` on
    centred, scaled points ``q``: ``(x0 at the foot of the origin, axis, |r|, weighted rms)``."""
    c = np.ascontiguousarray
    return _cylinder_gn_kernel(
        c(q, np.float64),
        c(weights, np.float64),
        c(x0, np.float64),
        c(axis, np.float64),
        float(r),
        float(f_scale),
        int(iterations),
    )


@njit(cache=True, fastmath=False)
def _cylinder_terms_kernel(v, c, n, x0, a, r, res, cos):
    for i in range(v.shape[0]):
        p0, p1, p2 = v[i, 0] - x0[0], v[i, 1] - x0[1], v[i, 2] - x0[2]
        h = p0 * a[0] + p1 * a[1] + p2 * a[2]
        q0, q1, q2 = p0 - h * a[0], p1 - h * a[1], p2 - h * a[2]
        res[i] = math.sqrt((q0 * q0 + q1 * q1) + q2 * q2) - r
    for i in range(c.shape[0]):
        p0, p1, p2 = c[i, 0] - x0[0], c[i, 1] - x0[1], c[i, 2] - x0[2]
        h = p0 * a[0] + p1 * a[1] + p2 * a[2]
        q0, q1, q2 = p0 - h * a[0], p1 - h * a[1], p2 - h * a[2]
        length = math.sqrt((q0 * q0 + q1 * q1) + q2 * q2)
        if length == 0.0:
            length = 1.0
        cos[i] = ((n[i, 0] * q0 + n[i, 2] * q2) + n[i, 1] * q1) / length
    return res, cos


def cylinder_terms(
    vertices: Float, centroids: Float, normals: Float, axis_point: Float, axis: Float, radius: float
) -> tuple[Float, Float]:
    """``(cylinder_residuals(vertices, ...), cylinder_cosines(frames, ...))`` in one call."""
    c = readonly
    return _cylinder_terms_kernel(
        c(vertices, np.float64),
        c(centroids, np.float64),
        c(normals, np.float64),
        c(axis_point, np.float64),
        c(axis, np.float64),
        float(radius),
        np.empty(len(vertices)),
        np.empty(len(centroids)),
    )

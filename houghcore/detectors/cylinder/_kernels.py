"""Compiled kernels of the cylinder step, each replacing a numpy loop that was all interpreter overhead.

- :func:`circle_votes`: the circle Hough accumulator
  (:func:`houghcore.detectors.cylinder.circle.circle_hough`); the same operations in the same
  order as the numpy version, so the votes are equal bit for bit.
- :func:`cylinder_gauss_newton`: the soft-L1 Gauss-Newton rounds of
  :func:`houghcore.detectors.cylinder.fit.fit_cylinder_points` in one call. The 5 x 5 normal
  equations are summed point by point instead of by BLAS, so results agree with the numpy
  rounds to rounding (about 1e-15 relative), not bit for bit.
- :func:`cylinder_terms`: the vertices' signed distances to a cylinder and the faces' radial
  cosines (:func:`houghcore.detectors.cylinder.fit.cylinder_residuals`,
  :func:`~houghcore.detectors.cylinder.fit.cylinder_cosines`) in one pass, equal to rounding.
- :func:`near_lines`: the lines of a :class:`houghcore.detectors.cylinder.circle.LineIndex` near
  a point: its candidate ranges gathered and sorted, then ``line_distances_2d``'s test (the
  same operations, so the same lines).
- :func:`robust_centre`: the reweighted least-squares point of 2-D lines
  (:func:`houghcore.detectors.cylinder.circle.robust_centre_2d`, called at every circle peak);
  the 2 x 2 normal equations are summed line by line and solved in closed form, so the point
  agrees with the numpy rounds to rounding, not bit for bit.

Notes
-----
Inputs are small (a band of faces, a seed's vertices): the kernels run on the calling thread.
``fastmath=False`` keeps LLVM from fusing or reordering the floating-point operations."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from houghcore.typed import Float, Int


@njit(cache=True, fastmath=False)
def _circle_votes_kernel(p, d, w, t, origin, cell, n0, n1, chunk):
    votes = np.zeros(n0 * n1)
    part = np.zeros(n0 * n1)
    for s in range(0, p.shape[0], chunk):  # numpy: one bincount per chunk, added in order
        part[:] = 0.0
        for i in range(s, min(s + chunk, p.shape[0])):
            # samples outside the box (by more than a cell along the line) cast nothing: skip
            # them; the ones kept are tested exactly as before, in the same order
            t_lo, t_hi = t[0], t[t.shape[0] - 1]
            for j, n_j in ((0, n0), (1, n1)):
                if d[i, j] != 0.0:
                    ta = (origin[j] - p[i, j]) / d[i, j]
                    tb = (origin[j] + n_j * cell - p[i, j]) / d[i, j]
                    t_lo, t_hi = max(t_lo, min(ta, tb)), min(t_hi, max(ta, tb))
            step = t[1] - t[0] if t.shape[0] > 1 else 1.0
            k_lo = max(int(math.floor((t_lo - cell - t[0]) / step)), 0)
            k_hi = min(int(math.ceil((t_hi + cell - t[0]) / step)) + 1, t.shape[0])
            for k in range(k_lo, k_hi):
                x0 = math.floor(((p[i, 0] + t[k] * d[i, 0]) - origin[0]) / cell)
                x1 = math.floor(((p[i, 1] + t[k] * d[i, 1]) - origin[1]) / cell)
                if 0 <= x0 < n0 and 0 <= x1 < n1:
                    part[int(x0) * n1 + int(x1)] += w[i]
        votes += part
    return votes


def circle_votes(
    points: Float,
    directions: Float,
    weights: Float,
    t: Float,
    origin: Float,
    cell: float,
    shape: tuple[int, int],
    chunk: int = 1024,
) -> Float:
    """Flat accumulator of :func:`~houghcore.detectors.cylinder.circle.circle_hough`: each line ``p + t d``
    adds its weight to the cell of every sample ``t``, in chunks of ``chunk`` lines."""
    c = np.ascontiguousarray
    return _circle_votes_kernel(
        c(points, np.float64),
        c(directions, np.float64),
        c(weights, np.float64),
        c(t, np.float64),
        c(origin, np.float64),
        float(cell),
        int(shape[0]),
        int(shape[1]),
        int(chunk),
    )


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
    c = np.ascontiguousarray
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


@njit(cache=True, fastmath=False)
def _robust_centre_kernel(p, d, start, scale, iterations, k_sigma):
    k = p.shape[0]
    c0, c1 = start[0], start[1]
    out = np.empty(2)
    if k == 0:
        out[0], out[1] = c0, c1
        return out
    dist = np.empty(k)
    for _ in range(iterations):
        for i in range(k):
            dist[i] = abs((p[i, 0] - c0) * d[i, 1] - (p[i, 1] - c1) * d[i, 0])
        thr = max(k_sigma * np.median(dist), scale)
        a00 = 0.0
        a01 = 0.0
        a11 = 0.0
        b0 = 0.0
        b1 = 0.0
        ws = 0
        for i in range(k):
            if dist[i] <= thr:
                n0, n1 = -d[i, 1], d[i, 0]
                a00 += n0 * n0
                a01 += n0 * n1
                a11 += n1 * n1
                s = n0 * (p[i, 0] - c0) + n1 * (p[i, 1] - c1)
                b0 += n0 * s
                b1 += n1 * s
                ws += 1
        tr = a00 + a11
        lam = 0.5 * tr - math.sqrt(0.25 * (a00 - a11) ** 2 + a01 * a01)
        if ws < 2 or lam <= 1e-9 * tr:
            break  # (nearly) parallel lines: no point
        det = a00 * a11 - a01 * a01
        x0 = (a11 * b0 - a01 * b1) / det
        x1 = (a00 * b1 - a01 * b0) / det
        c0 += x0
        c1 += x1
        if math.sqrt(x0 * x0 + x1 * x1) < 1e-9 * scale:
            break
    out[0], out[1] = c0, c1
    return out


def robust_centre(
    points: Float, directions: Float, start: Float, scale: float, iterations: int, k_sigma: float
) -> Float:
    """The reweighted least-squares point of :func:`houghcore.detectors.cylinder.circle.robust_centre_2d`
    (lines farther than ``max(k_sigma * median distance, scale)`` get no weight)."""
    return _robust_centre_kernel(
        np.ascontiguousarray(points, np.float64),
        np.ascontiguousarray(directions, np.float64),
        np.ascontiguousarray(np.reshape(start, 2), np.float64),
        float(scale),
        int(iterations),
        float(k_sigma),
    )


@njit(cache=True, fastmath=False)
def _near_lines_kernel(key, order, base, mid, q0, q1, slack, p, d, c0, c1, radius):
    bins = base.shape[0]
    lo = np.empty(bins, np.int64)
    hi = np.empty(bins, np.int64)
    total = 0
    for b in range(bins):
        val = mid[b, 0] * q0 + mid[b, 1] * q1
        lo[b] = np.searchsorted(key, base[b] + (val - slack), side="left")
        hi[b] = np.searchsorted(key, base[b] + (val + slack), side="right")
        if hi[b] > lo[b]:
            total += hi[b] - lo[b]
    cand = np.empty(total, np.int64)
    k = 0
    for b in range(bins):
        for j in range(lo[b], hi[b]):
            cand[k] = order[j]
            k += 1
    cand.sort()
    out = np.empty(total, np.int64)
    n = 0
    for j in range(total):
        i = cand[j]
        if abs((p[i, 0] - c0) * d[i, 1] - (p[i, 1] - c1) * d[i, 0]) <= radius:
            out[n] = i
            n += 1
    return out[:n].copy()


def near_lines(key, order, base, mid, q, slack, points, directions, c, radius) -> Int:
    """Ascending indices of the lines within ``radius`` of ``c`` among the candidate ranges of
    :class:`houghcore.detectors.cylinder.circle.LineIndex` (its sorted ``key``, ``order``, bin ``base``
    and middle normals ``mid``; ``q = c - origin``, ``slack`` its bound)."""
    return _near_lines_kernel(
        key,
        order,
        base,
        mid,
        float(q[0]),
        float(q[1]),
        float(slack),
        points,
        directions,
        float(c[0]),
        float(c[1]),
        float(radius),
    )

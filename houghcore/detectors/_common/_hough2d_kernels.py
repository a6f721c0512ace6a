"""Compiled kernels of the 2-D Hough across an axis (:mod:`houghcore.detectors._common.hough2d`),
each replacing a numpy loop that was all interpreter overhead.

- :func:`circle_votes`: the line accumulator
  (:func:`houghcore.detectors._common.hough2d.circle_hough`); the same operations in the same
  order as the numpy version, so the votes are equal bit for bit.
- :func:`near_lines`: the lines of a :class:`houghcore.detectors._common.hough2d.LineIndex` near
  a point: its candidate ranges gathered and sorted, then ``line_distances_2d``'s test (the
  same operations, so the same lines).
- :func:`robust_centre`: the reweighted least-squares point of 2-D lines
  (:func:`houghcore.detectors._common.hough2d.robust_centre_2d`, called at every circle peak);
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
    """Flat accumulator of :func:`~houghcore.detectors._common.hough2d.circle_hough`: each line ``p + t d``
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
    """The reweighted least-squares point of :func:`houghcore.detectors._common.hough2d.robust_centre_2d`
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
    :class:`houghcore.detectors._common.hough2d.LineIndex` (its sorted ``key``, ``order``, bin ``base``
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

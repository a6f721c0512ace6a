"""One-pass numba kernels over faces for the sphere step (:mod:`houghcore.detectors.sphere`).

Each kernel computes exactly what the numpy expression named in its docstring computes, with
the same operations in the same order, so the sphere step gives the same numbers bit for bit
(``tests/detectors/test_sphere_kernels.py`` checks them against numpy, to the ulp). What they save
is numpy's temporaries: a 1 M-face pass costs a few milliseconds instead of tens.

Notes
-----
numpy sums ``np.linalg.norm(x, axis=-1)`` of 3 components as ``(x0^2 + x1^2) + x2^2`` and
``np.einsum("ij,ij->i", a, b)`` as ``(a0 b0 + a2 b2) + a1 b1`` (numpy 2.x); the kernels use
those groupings. ``fastmath=False`` keeps LLVM from fusing or reordering them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from houghcore._kernel_args import NO_INDEX as _NONE
from houghcore._kernel_args import readonly as _readonly
from houghcore._threads import threads_for
from houghcore.detectors._kernels import find_root, union_faces
from houghcore.typed import Bool, Faces, Float, Int, Points


@njit(parallel=True, cache=True, fastmath=False)
def _line_distances_kernel(p, d, q, mask, out):
    for i in prange(p.shape[0]):
        if not mask[i]:
            out[i] = np.inf
            continue
        a0, a1, a2 = q[0] - p[i, 0], q[1] - p[i, 1], q[2] - p[i, 2]
        b0, b1, b2 = d[i, 0], d[i, 1], d[i, 2]
        c0 = a1 * b2 - a2 * b1
        c1 = a2 * b0 - a0 * b2
        c2 = a0 * b1 - a1 * b0
        out[i] = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) / np.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    return out


@njit(parallel=True, cache=True, fastmath=False)
def _distances_kernel(p, index, q, out):
    for k in prange(out.shape[0]):
        i = index[k] if index.shape[0] else np.int64(k)
        a0, a1, a2 = p[i, 0] - q[0], p[i, 1] - q[1], p[i, 2] - q[2]
        out[k] = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    return out


@njit(parallel=True, cache=True, fastmath=False)
def _radial_cosines_kernel(c, n, index, q, out):
    for k in prange(out.shape[0]):
        i = index[k] if index.shape[0] else np.int64(k)
        r0, r1, r2 = c[i, 0] - q[0], c[i, 1] - q[1], c[i, 2] - q[2]
        norm = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if norm == 0.0:
            norm = 1.0
        out[k] = (n[i, 0] * r0 + n[i, 2] * r2 + n[i, 1] * r1) / norm
    return out


@njit(cache=True, fastmath=False)
def _on_sphere_kernel(res, faces, valid, cos, tol, cmin, sign, allowed):
    out = np.zeros(faces.shape[0], np.bool_)
    for i in range(faces.shape[0]):
        if not allowed[i]:
            continue
        if not (abs(res[faces[i, 0]]) <= tol and abs(res[faces[i, 1]]) <= tol and abs(res[faces[i, 2]]) <= tol):
            continue
        if valid[i]:
            c = sign * cos[i] if sign != 0 else abs(cos[i])
            if not c >= cmin:
                continue
        out[i] = True
    return out


@njit(cache=True)
def _big_patches_kernel(faces, idx, n_vertices, min_patch):
    """Which faces ``idx`` lie in a patch (faces sharing vertices) of at least
    ``max(min_patch * largest, 1)`` faces."""
    parent = union_faces(faces, idx, n_vertices)
    size = np.zeros(n_vertices, np.int64)
    label = np.empty(len(idx), np.int64)
    for k in range(len(idx)):
        label[k] = find_root(parent, faces[idx[k], 0])
        size[label[k]] += 1
    keep = np.empty(len(idx), np.bool_)
    limit = max(min_patch * size.max(), 1.0)
    for k in range(len(idx)):
        keep[k] = size[label[k]] >= limit
    return keep


@njit(parallel=True, cache=True, fastmath=False)
def _neighbour_ratios_kernel(n, rows, j, dist, radius, out):
    for i in prange(j.shape[0]):
        r = rows[i] if rows.shape[0] else np.int64(i)
        for k in range(1, j.shape[1]):
            m = j[i, k]
            a0, a1, a2 = n[r, 0] - n[m, 0], n[r, 1] - n[m, 1], n[r, 2] - n[m, 2]
            out[i, k - 1] = radius * np.sqrt(a0 * a0 + a1 * a1 + a2 * a2) / max(dist[i, k], 1e-300)
    return out


@njit(cache=True, fastmath=False)
def _line_system_kernel(p, d, c, w):
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for n in range(p.shape[0]):  # in order: numpy's einsum sums n sequentially
        wn = w[n]
        x0, x1, x2 = p[n, 0] - c[0], p[n, 1] - c[1], p[n, 2] - c[2]
        for i in range(3):
            acc = 0.0
            for j in range(3):
                proj = (1.0 if i == j else 0.0) - d[n, i] * d[n, j]
                A[i, j] += wn * proj
                acc += (wn * proj) * (x0 if j == 0 else (x1 if j == 1 else x2))
            b[i] += acc
    return A, b


@njit(parallel=True, cache=True, fastmath=False)
def _gauss_newton_kernel(q, c, r, fs, J, JW, res):
    for i in prange(q.shape[0]):
        a0, a1, a2 = q[i, 0] - c[0], q[i, 1] - c[1], q[i, 2] - c[2]
        dist = np.sqrt(a0 * a0 + a2 * a2 + a1 * a1)
        if dist == 0.0:
            dist = 1e-300
        res[i] = dist - r
        t = res[i] / fs
        w = 1.0 / np.sqrt(1.0 + t * t)
        J[i, 0], J[i, 1], J[i, 2], J[i, 3] = -a0 / dist, -a1 / dist, -a2 / dist, -1.0
        for k in range(4):
            JW[i, k] = J[i, k] * w


@njit(cache=True, fastmath=False)
def _sphere_fit_kernel(q, c0, r0, fs, iterations):
    """Every soft-L1 Gauss-Newton round of :func:`houghcore.detectors._common.sphere_fit.fit_sphere_points` in one
    call: the 4 x 4 normal equations summed point by point, solved by least squares."""
    c = c0.copy()
    r = r0
    for _ in range(iterations):
        A = np.zeros((4, 4))
        b = np.zeros(4)
        g = np.empty(4)
        for i in range(q.shape[0]):
            a0, a1, a2 = q[i, 0] - c[0], q[i, 1] - c[1], q[i, 2] - c[2]
            dist = np.sqrt(a0 * a0 + a2 * a2 + a1 * a1)
            if dist == 0.0:
                dist = 1e-300
            res = dist - r
            t = res / fs
            w = 1.0 / np.sqrt(1.0 + t * t)
            g[0], g[1], g[2], g[3] = -a0 / dist, -a1 / dist, -a2 / dist, -1.0
            for k in range(4):
                gw = g[k] * w
                b[k] -= gw * res
                for m in range(4):
                    A[k, m] += gw * g[m]
        step = np.linalg.lstsq(A, b)[0]
        c[0] += step[0]
        c[1] += step[1]
        c[2] += step[2]
        r += step[3]
        if np.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2 + step[3] ** 2) < 1e-10 * max(r, 1.0):
            break
    return c, r


@njit(cache=True)
def _vertex_mask_kernel(faces, index, n_vertices):
    mask = np.zeros(n_vertices, np.bool_)
    for k in range(index.shape[0] if index.shape[0] else faces.shape[0]):
        f = index[k] if index.shape[0] else k
        mask[faces[f, 0]] = mask[faces[f, 1]] = mask[faces[f, 2]] = True
    return mask


# -- wrappers ------------------------------------------------------------------------------
def _index(index) -> np.ndarray:
    return _NONE if index is None else _readonly(index, np.int64)


def line_distances(points: Points, directions: Points, q, mask: Bool | None = None) -> Float:
    """``line_point_distance(points, directions, q)`` where ``mask``, inf elsewhere.

    Rows with a zero direction give nan or inf (the caller validates them).
    """
    m = _readonly(np.ones(len(points), np.bool_) if mask is None else mask, np.bool_)
    with threads_for(len(points)):
        return _line_distances_kernel(
            _readonly(points), _readonly(directions), _readonly(np.reshape(q, 3)), m, np.empty(len(points))
        )


def distances(points: Points, q, index: Int | None = None) -> Float:
    """``np.linalg.norm(points[index] - q, axis=1)`` (all points when ``index`` is None)."""
    n = len(points) if index is None else len(index)
    with threads_for(n):
        return _distances_kernel(_readonly(points), _index(index), _readonly(np.reshape(q, 3)), np.empty(n))


def radial_cosines(centroids: Points, normals: Points, q, index: Int | None = None) -> Float:
    """:func:`houghcore.detectors.sphere.radial_cosines` of the faces ``index`` (all when None)."""
    n = len(centroids) if index is None else len(index)
    with threads_for(n):
        return _radial_cosines_kernel(
            _readonly(centroids), _readonly(normals), _index(index), _readonly(np.reshape(q, 3)), np.empty(n)
        )


@njit(cache=True, fastmath=False)
def _ring_cosines_kernel(local, n_vertices, c, n, area, index, q, raw, signed, unsigned):
    acc = np.zeros((n_vertices, 2, 3))  # [:, 0] as oriented, [:, 1] turned away from q
    for k in range(local.shape[0]):
        i = index[k]
        w = area[i]
        wu = w if raw[k] >= 0.0 else -w
        for a in range(3):
            v = local[k, a]
            for x in range(3):
                acc[v, 0, x] += w * n[i, x]
                acc[v, 1, x] += wu * n[i, x]
    for k in range(local.shape[0]):  # the 1-ring sums of each face, against its radial direction
        i = index[k]
        r0, r1, r2 = c[i, 0] - q[0], c[i, 1] - q[1], c[i, 2] - q[2]
        nr = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        for h in range(2):
            s0 = acc[local[k, 0], h, 0] + acc[local[k, 1], h, 0] + acc[local[k, 2], h, 0]
            s1 = acc[local[k, 0], h, 1] + acc[local[k, 1], h, 1] + acc[local[k, 2], h, 1]
            s2 = acc[local[k, 0], h, 2] + acc[local[k, 1], h, 2] + acc[local[k, 2], h, 2]
            ns = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
            if ns == 0.0 or nr == 0.0:
                m = raw[k] if h == 0 else abs(raw[k])
            else:
                m = (s0 * r0 + s1 * r1 + s2 * r2) / (ns * nr)
            if h == 0:
                signed[k] = m
            else:
                unsigned[k] = m
    return signed, unsigned


def ring_cosines(
    local: Faces, n_vertices: int, centroids: Points, normals: Points, areas: Float, index: Int, q, raw: Float
) -> tuple[Float, Float]:
    """Radial cosines of the faces ``index`` with their normals averaged over the 1-ring.

    Each face's area-weighted normal is added to its three vertices (``local``: the faces
    re-indexed into ``n_vertices`` vertices); a face's averaged normal is the sum over its
    vertices, i.e. over every face sharing one (weighted by how many they share). Returns
    ``(signed, unsigned)``: the cosine with the face's radial direction of the average of the
    normals as the file orients them, and of the normals first turned away from ``q`` (by
    the sign of their ``raw`` radial cosine: for meshes whose faces are not consistently
    oriented). Where a sum vanishes, ``raw`` (``|raw|``).
    """
    n = len(index)
    return _ring_cosines_kernel(
        _readonly(local, np.int64),
        int(n_vertices),
        _readonly(centroids),
        _readonly(normals),
        _readonly(areas),
        _readonly(index, np.int64),
        _readonly(np.reshape(q, 3)),
        _readonly(raw),
        np.empty(n),
        np.empty(n),
    )


def on_sphere(
    vertex_residual: Float,
    faces: Faces,
    valid: Bool,
    cosines: Float,
    *,
    tolerance: float,
    cmin: float,
    sign: int,
    allowed: Bool,
) -> Bool:
    """``all(|res[faces]| <= tol, axis=1) & allowed & (aligned | ~valid)`` as in
    :func:`houghcore.detectors._common.assign.assign_faces`."""
    return _on_sphere_kernel(
        _readonly(vertex_residual),
        _readonly(faces, np.int64),
        _readonly(valid, np.bool_),
        _readonly(cosines),
        float(tolerance),
        float(cmin),
        int(sign),
        _readonly(allowed, np.bool_),
    )


def big_patches(faces: Faces, idx: Int, n_vertices: int, min_patch: float) -> Bool:
    """Of the faces ``idx``, those in a connected patch (faces sharing a vertex) with at
    least ``max(min_patch * largest patch, 1)`` faces."""
    return _big_patches_kernel(_readonly(faces, np.int64), _readonly(idx, np.int64), int(n_vertices), float(min_patch))


def neighbour_ratios(normals: Points, j: Int, dist: Float, radius: float, rows: Int | None = None) -> Float:
    """``radius * norm(n[rows][:, None] - n[j[:, 1:]], axis=2) / maximum(dist[:, 1:], 1e-300)``
    (``rows`` None: all rows, in order)."""
    with threads_for(j.size):
        return _neighbour_ratios_kernel(
            _readonly(normals),
            _index(rows),
            _readonly(j, np.int64),
            _readonly(dist),
            float(radius),
            np.empty((j.shape[0], j.shape[1] - 1)),
        )


def line_system(points: Points, directions: Points, c, weights: Float) -> tuple[np.ndarray, Float]:
    """``A = einsum("n,nij->ij", w, P)`` and ``b = einsum("n,nij,nj->i", w, P, points - c)``
    with ``P = I - d d^T`` per line, summed in numpy's order (n sequential; for each n the
    three j terms first)."""
    return _line_system_kernel(
        _readonly(points), _readonly(directions), _readonly(np.reshape(c, 3)), _readonly(weights)
    )


def gauss_newton_terms(q: Points, c, r: float, fs: float) -> tuple[np.ndarray, np.ndarray, Float]:
    """``J, J * w[:, None], res`` of one soft-L1 Gauss-Newton round of
    :func:`houghcore.detectors._common.sphere_fit.fit_sphere_points` (distances summed as numpy's einsum does)."""
    n = len(q)
    J, JW, res = np.empty((n, 4)), np.empty((n, 4)), np.empty(n)
    with threads_for(n):
        _gauss_newton_kernel(_readonly(q), _readonly(np.reshape(c, 3)), float(r), float(fs), J, JW, res)
    return J, JW, res


def sphere_fit(q: Points, c, r: float, fs: float, iterations: int) -> tuple[np.ndarray, float]:
    """Centre and radius after the Gauss-Newton rounds of
    :func:`houghcore.detectors._common.sphere_fit.fit_sphere_points` (scaled coordinates ``q``, start ``c, r``)."""
    c, r = _sphere_fit_kernel(
        _readonly(q), np.array(np.reshape(c, 3), np.float64), float(r), float(fs), int(iterations)
    )
    return c, float(r)


def used_vertices(faces: Faces, n_vertices: int, index: Int | None = None) -> Int:
    """Ascending indices of the vertices that ``faces[index]`` use (all faces when None)."""
    return np.flatnonzero(_vertex_mask_kernel(_readonly(faces, np.int64), _index(index), int(n_vertices)))

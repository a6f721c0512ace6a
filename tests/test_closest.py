"""The nearest-triangle search of houghcore.closest, bit for bit: its point-to-triangle arithmetic
against a numpy brute force of the same operations in the same order; its result against a plain
Python transcription of the depth-first, box-pruned search it had before it was made faster
(which triangles it visits decides the last bit: a triangle's rounded distance can fall below
its box's, so the search is the minimum over what it visits, not always over all); and
``within_distance`` and ``beyond`` against ``nearest_faces``."""

from __future__ import annotations

import numpy as np
import pytest

from houghcore.closest import beyond, build_triangles, nearest_faces, within_distance


def _seg_sq(x, y, x0, y0, ex, ey, inv):
    s = np.minimum(np.maximum(((x - x0) * ex + (y - y0) * ey) * inv, 0.0), 1.0)
    return (x - x0 - s * ex) ** 2 + (y - y0 - s * ey) ** 2


def _brute_sq(params, points):
    """(n, m) squared distance of every point to every row of ``params``: closest._triangle_sq's
    operations, in its order, on whole arrays."""
    t = params[None, :, :]
    px, py, pz = (points[:, k, None] for k in range(3))
    dx, dy, dz = px - t[..., 0], py - t[..., 1], pz - t[..., 2]
    x = dx * t[..., 3] + dy * t[..., 4] + dz * t[..., 5]
    y = dx * t[..., 6] + dy * t[..., 7] + dz * t[..., 8]
    z = dx * t[..., 9] + dy * t[..., 10] + dz * t[..., 11]
    bx, cx, cy = t[..., 12], t[..., 13], t[..., 14]
    inside = (cy > 0) & (y >= 0) & ((cx - bx) * y - cy * (x - bx) >= 0) & (cy * x - cx * y >= 0)
    zero = np.zeros_like(x)
    e = np.minimum(
        np.minimum(_seg_sq(x, y, zero, zero, bx, zero, t[..., 15]), _seg_sq(x, y, bx, zero, cx - bx, cy, t[..., 16])),
        _seg_sq(x, y, cx, cy, -cx, -cy, t[..., 17]),
    )
    return np.where(inside, z * z, z * z + e)


def _spec(sq, nodes, x, y, z):
    """The search as it was (issue 16's starting point), one point ``x, y, z``, in Python
    floats: the squared distance and the row, ``sq`` the point's :func:`_brute_sq` row; the
    box of a node is measured again when it is popped."""
    lo, hi, left, bmin, bmax = nodes

    def box(n):
        dx = max(bmin[n, 0] - x, 0.0, x - bmax[n, 0])
        dy = max(bmin[n, 1] - y, 0.0, y - bmax[n, 1])
        dz = max(bmin[n, 2] - z, 0.0, z - bmax[n, 2])
        return dx * dx + dy * dy + dz * dz

    stack, best, arg = [0], np.inf, -1
    while stack:
        node = stack.pop()
        if box(node) >= best:
            continue
        if left[node] < 0:
            for r in range(lo[node], hi[node]):
                d = sq[r]
                if d < best:
                    best, arg = d, r
            continue
        a, b = int(left[node]), int(left[node]) + 1
        da, db = box(a), box(b)
        if da > db:
            a, b, da, db = b, a, db, da
        if db < best:
            stack.append(b)
        if da < best:
            stack.append(a)
    return best, arg


def _soup(rng, m):
    """Random triangles with slivers, segments, points and repeated triangles among them."""
    t = rng.normal(size=(m, 3, 3))
    k = m // 8
    t[:k, 2] = t[:k, 0] + rng.uniform(0, 1, (k, 1)) * (t[:k, 1] - t[:k, 0])  # collinear
    t[k : 2 * k, 1] = t[k : 2 * k, 0]  # a segment
    t[2 * k : 3 * k, 1:] = t[2 * k : 3 * k, :1]  # a point
    t[3 * k : 4 * k, 2] = t[3 * k : 4 * k, 1] + 1e-9 * rng.normal(size=(k, 3))  # slivers
    t[4 * k : 5 * k] = t[5 * k : 6 * k]  # twins
    return t.reshape(-1, 3), np.arange(3 * m).reshape(-1, 3)


def _grid(n):
    """An axis-aligned staircase of squares (two triangles each): ties everywhere."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    v = np.column_stack([i.ravel(), j.ravel(), ((i + j) // 3).ravel()]).astype(float) * 0.25
    q = (i[:-1, :-1] * (n + 1) + j[:-1, :-1]).ravel()
    f = np.concatenate([np.column_stack([q, q + n + 1, q + 1]), np.column_stack([q + 1, q + n + 1, q + n + 2])])
    return v, f


def _points(rng, v, f, n):
    """On faces, on edges, at vertices, just off them, and far away."""
    t = v[f]
    pick = rng.integers(0, len(f), n)
    w = rng.dirichlet(np.ones(3), n)
    on_face = np.einsum("ij,ijk->ik", w, t[pick])
    s = rng.uniform(0, 1, (n, 1))
    on_edge = t[pick, 0] + s * (t[pick, 1] - t[pick, 0])
    at_vertex = v[rng.integers(0, len(v), n)]
    near = on_face + rng.normal(scale=1e-6, size=(n, 3))
    far = rng.normal(scale=10.0, size=(n, 3))
    return np.concatenate([on_face, on_edge, at_vertex, near, far])


@pytest.mark.parametrize("case", ["soup", "grid"])
def test_the_search_is_the_old_one_to_the_bit(case):
    rng = np.random.default_rng(7)
    v, f = _soup(rng, 400) if case == "soup" else _grid(24)
    tri = build_triangles(v, f)
    p = _points(rng, v, f, 300)
    d, face = nearest_faces(tri, p)
    every = _brute_sq(tri.params, p)
    spec = [_spec(sq, tri.nodes, *q) for sq, q in zip(every.tolist(), p.tolist())]
    assert np.array_equal(d, np.sqrt([s for s, _ in spec]))
    assert np.array_equal(face, tri.faces[[r for _, r in spec]])  # ties broken as before
    least = np.sqrt(every.min(axis=1))
    assert np.array_equal(np.sqrt(every[np.arange(len(p)), np.argsort(tri.faces)[face]]), d)
    assert (d >= least).all() and (d <= least * (1 + 1e-12)).all()
    near = np.arange(len(p)) < 4 * len(p) // 5  # on and near the triangles: the very least
    assert np.array_equal(d[near], least[near])
    for bound in [0.0, *np.quantile(d, [0.5, 0.9, 0.99]), d.max(), np.nextafter(d.max(), 0)]:
        assert within_distance(tri, p, bound) == (d.max() <= bound)
        assert within_distance(tri, p[:50], bound) == (d[:50].max() <= bound)
        past, far = beyond(tri, p, bound)
        assert np.array_equal(past, np.flatnonzero(d > bound)) and np.array_equal(far, d[past])

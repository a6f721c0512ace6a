"""Traversal kernels of the sparse accumulator (:mod:`houghcore.vote.sparse`), in fine-grid units.

Notes
-----
The lines are those of :func:`houghcore.vote.dense._prepare` for the FINE grid: anchors,
directions and reciprocals in fine cube units. Every kernel here uses the accumulator's own
clipping and crossing code on them, so

* a coarse cube (``b x b x b`` fine cubes, planes at multiples of ``b``) is crossed at exactly
  the crossing times of the fine planes it shares: a line is in the coarse cube's list if and
  only if it visits one of the fine cubes inside (the coarse count is an exact upper bound of
  every fine count inside, and the union of the fine lines);
* a block traced on its own box gives the very cubes the dense :func:`houghcore.vote.dense.vote`
  gives inside that box (crossings are canonical, the clipping only picks the first and last).

Each coarse cube is written by one slab task, lines in input order, as in ``vote``: lists are
in ascending line order and float sums add in input order, for any thread count.

Then the peaks' side: :func:`pool_candidates` marks the local maxima of traced blocks with
their halo (the rule of :func:`houghcore.vote.peaks.find_peaks`: equal to the maximum of the
``(2 min_distance + 1)^3`` cube, -inf outside the grid); the greedy non-maximum
suppression is :func:`houghcore.vote.peaks.suppress`, the one of ``find_peaks``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from houghcore.vote._traversal import HUGE, clip_row, dda_step, trace_line


@njit(cache=True, fastmath=False)
def _coarse_after(p, d, inv, axis, lo, hi, b, t_ev, rank):
    """Like :func:`houghcore.vote._traversal.cell_after`, for coarse cubes ``[lo, hi)`` of ``b`` fine
    cubes:
    the coarse cube after the last coarse-plane crossing before the event ``(t_ev, rank)``."""
    sgn, off = (1, 0.0) if d > 0.0 else (-1, 1.0)  # coarse cube C is entered through (C + off) b
    first, last = (lo, hi - 1) if d > 0.0 else (hi - 1, lo)
    c = int(min(max(np.floor((p + d * t_ev) / b), lo), hi - 1))
    while c != first:
        t = ((c + off) * b - p) * inv
        if t < t_ev or (t == t_ev and axis < rank):
            break
        c -= sgn
    while c != last:
        t = ((c + sgn + off) * b - p) * inv
        if not (t < t_ev or (t == t_ev and axis < rank)):
            break
        c += sgn
    return c


@njit(cache=True, fastmath=False)
def _coarse_start(p, d, inv, a, lo, hi, b, t_in, a_in, t_out, a_out, stride):
    """Coarse DDA state on one axis, as ``accumulator.axis_start`` (planes ``b`` apart)."""
    if d == 0.0:
        return (int(np.floor(p)) // b) * stride, -HUGE, 1.0, 0.0, HUGE, 0.0, 0, HUGE
    c = _coarse_after(p, d, inv, a, lo, hi, b, t_in, a_in + 1)
    plane, sign, jump = (float((c + 1) * b), float(b), stride) if d > 0.0 else (float(c * b), -float(b), -stride)
    stop = t_out if a >= a_out else np.nextafter(t_out, np.inf)
    return c * stride, p, inv, plane, (plane - p) * inv, sign, jump, stop


@njit(cache=True, fastmath=False)
def _coarse_slab(q, u, inv, w, count, b, nx, ny, nz, X0, X1, cy, cz, mode, votes, counts, slot, cursor, lists):
    """Coarse cubes ``[X0, X1) x all x all`` of every line, lines in input order.

    mode 0: ``votes[C] += w``, ``counts[C] += 1``; mode 1: append the line to ``lists`` at
    ``cursor[slot[C]]`` for the coarse cubes with a slot."""
    x0, x1 = X0 * b, min(X1 * b, nx)
    max_steps = (X1 - X0) + cy + cz + 3
    for i in range(q.shape[0]):
        if count[i] == 0:
            continue
        ok, t_in, a_in, t_out, a_out = clip_row(q, u, inv, i, x0, x1, 0, ny, 0, nz)
        if not ok:
            continue
        X = _coarse_start(q[i, 0], u[i, 0], inv[i, 0], 0, X0, X1, b, t_in, a_in, t_out, a_out, cy * cz)
        Y = _coarse_start(q[i, 1], u[i, 1], inv[i, 1], 1, 0, cy, b, t_in, a_in, t_out, a_out, cz)
        Z = _coarse_start(q[i, 2], u[i, 2], inv[i, 2], 2, 0, cz, b, t_in, a_in, t_out, a_out, 1)
        idx, X, Y, Z = X[0] + Y[0] + Z[0], X[1:], Y[1:], Z[1:]
        for _ in range(max_steps):
            if mode == 0:
                votes[idx] += w[i]
                counts[idx] += 1
            else:
                s = slot[idx]
                if s >= 0:
                    lists[cursor[s]] = i
                    cursor[s] += 1
            more, idx, X, Y, Z = dda_step(idx, X, Y, Z)
            if not more:
                break


@njit(parallel=True, cache=True, fastmath=False)
def coarse_pass(q, u, inv, w, count, b, nx, ny, nz, bounds, cy, cz, mode, votes, counts, slot, cursor, lists):
    """:func:`_coarse_slab` for each slab ``[bounds[s], bounds[s+1])`` of coarse x, in parallel."""
    for s in prange(len(bounds) - 1):
        _coarse_slab(
            q,
            u,
            inv,
            w,
            count,
            b,
            nx,
            ny,
            nz,
            bounds[s],
            bounds[s + 1],
            cy,
            cz,
            mode,
            votes,
            counts,
            slot,
            cursor,
            lists,
        )


@njit(cache=True, fastmath=False)
def _trace_box(q, u, inv, w, lines, lo, hi, out):
    """Fine votes of ``lines`` in the box ``[lo, hi)`` into ``out`` (C order, box-shaped)."""
    sy, sz = hi[1] - lo[1], hi[2] - lo[2]
    base = lo[0] * sy * sz + lo[1] * sz + lo[2]
    max_steps = (hi[0] - lo[0]) + sy + sz + 3
    for i in lines:
        trace_line(q, u, inv, i, w[i], lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], sy * sz, sz, base, max_steps, out)


@njit(parallel=True, cache=True, fastmath=False)
def trace_blocks(q, u, inv, w, lists, begins, ends, los, his, out, offsets):
    """Block ``k`` (box ``[los[k], his[k])``) from its lines ``lists[begins[k]:ends[k]]``
    into ``out[offsets[k]:offsets[k + 1]]``; blocks in parallel, each block's lines in
    input order."""
    for k in prange(los.shape[0]):
        _trace_box(q, u, inv, w, lists[begins[k] : ends[k]], los[k], his[k], out[offsets[k] : offsets[k + 1]])


@njit(cache=True, fastmath=False)
def _max_along_last(a, halo):
    """In place: each cell of the 3-D ``a`` (any layout) the maximum over ``halo`` cells either
    side along the last axis, cells outside ignored."""
    n0, n1, n = a.shape
    line = np.empty(n)
    for i in range(n0):
        for j in range(n1):
            for k in range(n):
                line[k] = a[i, j, k]
            for k in range(n):
                m = -np.inf
                for kk in range(max(0, k - halo), min(n, k + halo + 1)):
                    if line[kk] > m:
                        m = line[kk]
                a[i, j, k] = m


@njit(cache=True, fastmath=False)
def _window_max(a, halo):
    """Maximum over the ``(2 halo + 1)^3`` cube about each cell of ``a``, cells outside
    ignored (the caller pads with -inf): exact, one axis at a time (z, y, then x)."""
    out = a.copy()
    _max_along_last(out, halo)
    _max_along_last(out.transpose(0, 2, 1), halo)
    _max_along_last(out.transpose(1, 2, 0), halo)
    return out


@njit(cache=True, fastmath=False)
def _mark_candidates(padded, halo, thr, marks):
    """``marks[i, j, k] = 1`` at the interior cubes of ``padded`` (``halo`` cubes of
    neighbours on each side, -inf outside the grid) equal to the maximum of their
    ``(2 halo + 1)^3`` cube, ``>= thr`` and ``> 0``; returns how many."""
    a = _window_max(padded, halo)
    nx, ny, nz = padded.shape
    n = 0
    for i in range(halo, nx - halo):
        for j in range(halo, ny - halo):
            for k in range(halo, nz - halo):
                v = padded[i, j, k]
                if v == a[i, j, k] and v >= thr and v > 0:
                    marks[i - halo, j - halo, k - halo] = 1
                    n += 1
    return n


@njit(parallel=True, cache=True, fastmath=False)
def pool_candidates(pool, where, cy, cz, b, nx, ny, nz, targets, halo, thr, marks):
    """Candidates (:func:`_mark_candidates`) of the blocks ``targets`` (coarse flat indices),
    their halo assembled from the traced blocks ``pool[where[C]]`` of the neighbours (each a
    ``b^3`` array, its in-grid part used): ``marks[t, i, j, k]`` = 1 at the candidates of
    target ``t`` (block-local cube ``(i, j, k)``). Targets in parallel. Returns, per target,
    False when a neighbour it needs was not traced (the caller's bug)."""
    ring = (halo + b - 1) // b
    ok = np.ones(len(targets), np.bool_)
    for t in prange(len(targets)):
        T = targets[t]
        ti, tj, tk = T // (cy * cz), (T // cz) % cy, T % cz
        l0, l1, l2 = ti * b, tj * b, tk * b
        h0, h1, h2 = min(l0 + b, nx), min(l1 + b, ny), min(l2 + b, nz)
        p0, p1, p2 = l0 - halo, l1 - halo, l2 - halo
        padded = np.full((h0 - l0 + 2 * halo, h1 - l1 + 2 * halo, h2 - l2 + 2 * halo), -np.inf)
        for ci in range(ti - ring, ti + ring + 1):
            for cj in range(tj - ring, tj + ring + 1):
                for ck in range(tk - ring, tk + ring + 1):
                    if ci < 0 or cj < 0 or ck < 0 or ci * b >= nx or cj * b >= ny or ck * b >= nz:
                        continue
                    s = where[(ci * cy + cj) * cz + ck]
                    n0, n1, n2 = ci * b, cj * b, ck * b
                    a0, a1, a2 = max(n0, p0), max(n1, p1), max(n2, p2)
                    z0 = min(min(n0 + b, nx), h0 + halo)
                    z1 = min(min(n1 + b, ny), h1 + halo)
                    z2 = min(min(n2 + b, nz), h2 + halo)
                    if s < 0:
                        if a0 < z0 and a1 < z1 and a2 < z2:
                            ok[t] = False
                        continue
                    for x in range(a0, z0):
                        for y in range(a1, z1):
                            for z in range(a2, z2):
                                padded[x - p0, y - p1, z - p2] = pool[s, x - n0, y - n1, z - n2]
        if ok[t]:
            _mark_candidates(padded, halo, thr, marks[t])
    return ok

"""The one line traversal of the grid (numba kernels, index space), shared by the dense votes
(:mod:`houghcore.vote.dense`) and the sparse ones (:mod:`houghcore.vote._sparse_kernels`).

Amanatides-Woo, in the canonical order: a line is clipped to a box of cubes (entry and exit
events ``(t, axis)``, ties broken x, then y, then z), each axis' state set up from the
entry, and the next plane crossed until the exit. Exactly the cubes the line passes
through, each once, in order: the votes of a box are the same whether the whole grid or a
block of it is traced."""

from __future__ import annotations

import numpy as np
from numba import njit

#: Crossing time of an axis a line never crosses.
HUGE = 1e300


# -- kernel (index space) ------------------------------------------------------------------
@njit(cache=True, fastmath=False)
def cell_after(p, d, inv, axis, lo, hi, t_ev, rank):
    """The cube in ``[lo, hi)`` along ``axis`` after the last crossing that comes before the
    event ``(t_ev, rank)``: ``t < t_ev``, or ``t == t_ev`` and ``axis < rank``. ``d != 0``."""
    sgn, off = (1, 0.0) if d > 0.0 else (-1, 1.0)  # cube c is entered through plane c + off
    first, last = (lo, hi - 1) if d > 0.0 else (hi - 1, lo)
    c = int(min(max(np.floor(p + d * t_ev), lo), hi - 1))  # a guess, then the exact test
    while c != first:
        t = (c + off - p) * inv
        if t < t_ev or (t == t_ev and axis < rank):
            break
        c -= sgn
    while c != last:
        t = (c + sgn + off - p) * inv
        if not (t < t_ev or (t == t_ev and axis < rank)):
            break
        c += sgn
    return c


@njit(cache=True, fastmath=False)
def clip_axis(p, d, inv, a, lo, hi, t_in, a_in, t_out, a_out):
    """Fold axis ``a``'s slab ``[lo, hi]`` into the entry and exit events of the line (all
    scalars: no array traffic in the hot path); ``a_in`` = -2 marks a miss."""
    if d == 0.0:  # for integer bounds: lo <= floor(p) < hi
        return (t_in, a_in, t_out, a_out) if lo <= p < hi else (t_in, -2, t_out, a_out)
    e0, e1 = (lo - p) * inv, (hi - p) * inv
    if d < 0.0:
        e0, e1 = e1, e0
    if a_in != -2 and (e0 > t_in or (e0 == t_in and a > a_in)):
        t_in, a_in = e0, a
    if e1 < t_out or (e1 == t_out and a < a_out):
        t_out, a_out = e1, a
    return t_in, a_in, t_out, a_out


@njit(cache=True, fastmath=False)
def clip_box(px, py, pz, dx, dy, dz, vx, vy, vz, x0, x1, y0, y1, z0, z1):
    """``(ok, t_in, a_in, t_out, a_out)``: entry and exit events of the line and the box
    ``[x0, x1) x [y0, y1) x [z0, z1)``; ``ok``: the line visits a cube of the box."""
    t_in, a_in, t_out, a_out = clip_axis(px, dx, vx, 0, x0, x1, -np.inf, -1, np.inf, 3)
    t_in, a_in, t_out, a_out = clip_axis(py, dy, vy, 1, y0, y1, t_in, a_in, t_out, a_out)
    t_in, a_in, t_out, a_out = clip_axis(pz, dz, vz, 2, z0, z1, t_in, a_in, t_out, a_out)
    ok = a_in != -2 and (t_in < t_out or (t_in == t_out and a_in < a_out))
    return ok, t_in, a_in, t_out, a_out


@njit(cache=True, fastmath=False)
def axis_start(p, d, inv, a, lo, hi, t_in, a_in, t_out, a_out, stride):
    """DDA state on one axis: flat-index offset of the first cube, anchor, reciprocal, next
    plane, its crossing time, plane step, index jump, and the time from which a crossing
    leaves the box (an axis never crossed gets anchor -HUGE, reciprocal 1: time HUGE)."""
    if d == 0.0:
        return int(np.floor(p)) * stride, -HUGE, 1.0, 0.0, HUGE, 0.0, 0, HUGE
    c = cell_after(p, d, inv, a, lo, hi, t_in, a_in + 1)
    plane, sign, jump = (c + 1.0, 1.0, stride) if d > 0.0 else (float(c), -1.0, -stride)
    stop = t_out if a >= a_out else np.nextafter(t_out, np.inf)  # exit event (t_out, a_out)
    return c * stride, p, inv, plane, (plane - p) * inv, sign, jump, stop


@njit(cache=True, fastmath=False)
def dda_step(idx, X, Y, Z):
    """One step of the traversal (Amanatides-Woo, in the canonical order): cross the next
    plane, ties x, then y, then z. ``X``, ``Y``, ``Z``: each axis' state, the last seven of
    :func:`axis_start` (anchor, reciprocal, next plane, its crossing time, plane step, index
    jump, stop). Returns ``(more, idx, X, Y, Z)``: ``more`` False when that crossing leaves
    the box (nothing moved), else the flat index of the next cube and the new state."""
    px, vx, bx, tx, sx, jx, ex = X
    py, vy, by, ty, sy, jy, ey = Y
    pz, vz, bz, tz, sz, jz, ez = Z
    if tx <= ty and tx <= tz:
        if tx >= ex:
            return False, idx, X, Y, Z
        bx += sx
        return True, idx + jx, (px, vx, bx, (bx - px) * vx, sx, jx, ex), Y, Z
    if ty <= tz:
        if ty >= ey:
            return False, idx, X, Y, Z
        by += sy
        return True, idx + jy, X, (py, vy, by, (by - py) * vy, sy, jy, ey), Z
    if tz >= ez:
        return False, idx, X, Y, Z
    bz += sz
    return True, idx + jz, X, Y, (pz, vz, bz, (bz - pz) * vz, sz, jz, ez)


@njit(cache=True, fastmath=False)
def clip_row(q, u, inv, i, x0, x1, y0, y1, z0, z1):
    """:func:`clip_box` of line ``i`` of the arrays ``q`` (points), ``u`` (directions) and
    ``inv`` (their reciprocals), in grid units."""
    return clip_box(q[i, 0], q[i, 1], q[i, 2], u[i, 0], u[i, 1], u[i, 2], inv[i, 0], inv[i, 1], inv[i, 2],
                    x0, x1, y0, y1, z0, z1)  # fmt: skip


@njit(cache=True, fastmath=False)
def trace_line(q, u, inv, i, wi, x0, x1, y0, y1, z0, z1, stride_x, stride_y, base, max_steps, out):
    """Add ``wi`` to every cube of the box ``[x0, x1) x [y0, y1) x [z0, z1)`` that line ``i`` of
    ``q``, ``u``, ``inv`` (as :func:`clip_row`) visits.

    ``out`` is flat, C order, the cube ``(i, j, k)`` at ``i stride_x + j stride_y + k - base``
    (the whole grid: strides ``ny nz``, ``nz`` and base 0; a block: its own strides and the
    flat index of its first cube).
    """
    ok, t_in, a_in, t_out, a_out = clip_row(q, u, inv, i, x0, x1, y0, y1, z0, z1)
    if not ok:
        return
    X = axis_start(q[i, 0], u[i, 0], inv[i, 0], 0, x0, x1, t_in, a_in, t_out, a_out, stride_x)
    Y = axis_start(q[i, 1], u[i, 1], inv[i, 1], 1, y0, y1, t_in, a_in, t_out, a_out, stride_y)
    Z = axis_start(q[i, 2], u[i, 2], inv[i, 2], 2, z0, z1, t_in, a_in, t_out, a_out, 1)
    idx, X, Y, Z = X[0] + Y[0] + Z[0] - base, X[1:], Y[1:], Z[1:]
    for _ in range(max_steps):
        out[idx] += wi
        more, idx, X, Y, Z = dda_step(idx, X, Y, Z)
        if not more:
            break

"""The Hough accumulator: every infinite line votes once in each grid cube it passes through.

Notes
-----
Lines are converted to grid units first (:meth:`VoxelGrid.to_local`: cube ``(i, j, k)`` is
``[i, i+1) x [j, j+1) x [k, k+1)``), in float64, with unit directions and each line's anchor
moved to its point nearest the grid centre; the kernel works in index space only.

The traversal is canonical: a line's crossings of the planes ``x = j`` (``y = j``,
``z = j``) happen at ``t = (j - p) / d`` evaluated by one formula everywhere, ordered by
``t`` and, on ties, x before y before z. The cubes a line visits are the cube after each
crossing inside the grid box. The grid is cut into slabs along axis 0; each slab starts its
lines from that same order, so any slab count (hence any thread count) gives the identical
array. A direction component that is exactly 0 puts the line in cube ``floor(p)`` on that
axis (a line lying in a grid plane votes on the upper side). A cube the line only touches
along an edge or at a corner may or may not be counted.
"""
from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from .grid import VoxelGrid
from .typed import Bool, Float, Int, Points

#: Direction components smaller than this (of a unit vector) are treated as exactly 0; the
#: line moves less than 1e-190 cubes along that axis across any grid.
TINY_COMPONENT = 1e-200
#: Stands in for the crossing time of an axis the line never crosses.
HUGE = 1e300
#: Slabs per thread. Each (line, slab) pair costs a setup of about as much as 6 votes, so
#: slabs are few and cut where they balance the work (:func:`_slab_bounds`).
SLABS_PER_THREAD = 2


# -- validation and preparation (numpy, float64) -------------------------------------------
def _select(points, directions, mask):
    """Validated float64 copies of the selected lines and their original indices."""
    p = np.asarray(points, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {p.shape}")
    if d.shape != p.shape:
        raise ValueError(f"directions must have the shape of points {p.shape}, got {d.shape}")
    index = np.arange(len(p), dtype=np.int64)
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != (len(p),) or m.dtype != np.bool_:
            raise ValueError(f"mask must be a ({len(p)},) bool array, got {m.dtype} {m.shape}")
        p, d, index = p[m], d[m], index[m]
    bad = ~(np.isfinite(p).all(axis=1) & np.isfinite(d).all(axis=1))
    if bad.any():
        raise ValueError(f"{int(bad.sum())} line(s) have non-finite points or directions, "
                         f"first line {int(index[np.argmax(bad)])}")
    zero = ~d.any(axis=1)
    if zero.any():
        raise ValueError(f"{int(zero.sum())} line(s) have a zero direction, "
                         f"first line {int(index[np.argmax(zero)])}")
    return p, d, index


def _local_lines(p: Points, d: Points, grid: VoxelGrid) -> tuple[Float, Float, Float]:
    """Lines in grid units: anchors nearest the grid centre, unit directions, reciprocals."""
    u = d / np.abs(d).max(axis=1)[:, None]  # no under- or overflow in the norm
    u /= np.sqrt(np.einsum("ij,ij->i", u, u))[:, None]
    u[np.abs(u) < TINY_COMPONENT] = 0.0
    q = grid.to_local(p)
    t = np.einsum("ij,ij->i", 0.5 * np.asarray(grid.shape, dtype=np.float64) - q, u)
    q += t[:, None] * u
    with np.errstate(divide="ignore"):
        inv = np.where(u != 0.0, 1.0 / u, 0.0)
    return q, u, inv


# -- kernel (index space) ------------------------------------------------------------------
@njit(cache=True, fastmath=False, inline="always")
def _cell_after(p, d, inv, axis, lo, hi, t_ev, rank):
    """Cube index (in ``[lo, hi)``) along ``axis`` after the last crossing of a plane
    ``axis = j`` that comes before the event ``(t_ev, rank)``: crossing time ``t < t_ev``, or
    ``t == t_ev`` and ``axis < rank``. ``d`` is nonzero; the answer is known to be in range."""
    c = np.floor(p + d * t_ev)
    c = min(max(c, float(lo)), float(hi - 1))
    if d > 0.0:  # crossing plane j enters cube j
        while c > lo:
            t = (c - p) * inv
            if t < t_ev or (t == t_ev and axis < rank):
                break
            c -= 1.0
        while c < hi - 1:
            t = (c + 1.0 - p) * inv
            if not (t < t_ev or (t == t_ev and axis < rank)):
                break
            c += 1.0
    else:  # crossing plane j enters cube j - 1
        while c < hi - 1:
            t = (c + 1.0 - p) * inv
            if t < t_ev or (t == t_ev and axis < rank):
                break
            c += 1.0
        while c > lo:
            t = (c - p) * inv
            if not (t < t_ev or (t == t_ev and axis < rank)):
                break
            c -= 1.0
    return int(c)


@njit(cache=True, fastmath=False, inline="always")
def _event(p, d, inv, lo, hi, a, t_in, a_in, t_out, a_out):
    """Fold axis ``a``'s entry and exit crossings of ``[lo, hi]`` into the running events."""
    e0 = (lo - p) * inv
    e1 = (hi - p) * inv
    if d < 0.0:
        e0, e1 = e1, e0
    if e0 > t_in or (e0 == t_in and a > a_in):
        t_in, a_in = e0, a
    if e1 < t_out or (e1 == t_out and a < a_out):
        t_out, a_out = e1, a
    return t_in, a_in, t_out, a_out


@njit(cache=True, fastmath=False, inline="always")
def _clip(p, d, inv, lo, hi):
    """Entry event ``(t_in, a_in)`` and exit event ``(t_out, a_out)`` of a line and the box
    ``[lo, hi)`` (3 each); ``ok`` is False when the line visits no cube of the box."""
    t_in, a_in, t_out, a_out = -np.inf, -1, np.inf, 3
    for a in range(3):
        if d[a] == 0.0:
            c = np.floor(p[a])
            if c < lo[a] or c >= hi[a]:
                return False, t_in, a_in, t_out, a_out
        else:
            t_in, a_in, t_out, a_out = _event(p[a], d[a], inv[a], lo[a], hi[a], a,
                                              t_in, a_in, t_out, a_out)
    return (t_in < t_out or (t_in == t_out and a_in < a_out)), t_in, a_in, t_out, a_out


@njit(cache=True, fastmath=False, inline="always")
def _start(p, d, inv, a, lo, hi, t_in, a_in, t_out, a_out, stride):
    """One axis's share of the first cube's flat index, then the DDA state on that axis:
    anchor, reciprocal, next plane, its crossing time, plane step, index jump and the stop
    time (a crossing at ``t >= stop`` leaves the box)."""
    if d == 0.0:  # never crossed; anchor -HUGE and reciprocal 1 keep the time finite, huge
        return int(np.floor(p)) * stride, -HUGE, 1.0, 0.0, HUGE, 0.0, 0, HUGE
    c = _cell_after(p, d, inv, a, lo, hi, t_in, a_in + 1)
    if d > 0.0:
        plane, sign, jump = c + 1.0, 1.0, stride
    else:
        plane, sign, jump = float(c), -1.0, -stride
    # the exit event is (t_out, a_out): a crossing at t_out leaves when a >= a_out
    stop = t_out if a >= a_out else np.nextafter(t_out, np.inf)
    return c * stride, p, inv, plane, (plane - p) * inv, sign, jump, stop


@njit(cache=True, fastmath=False)
def _trace(p, d, inv, w, lo, hi, strides, max_steps, out):
    """Add ``w`` to every cube of the box ``[lo, hi)`` that the line visits."""
    ok, t_in, a_in, t_out, a_out = _clip(p, d, inv, lo, hi)
    if not ok:
        return
    ox, px, vx, bx, tx, sx, jx, ex = _start(p[0], d[0], inv[0], 0, lo[0], hi[0],
                                            t_in, a_in, t_out, a_out, strides[0])
    oy, py, vy, by, ty, sy, jy, ey = _start(p[1], d[1], inv[1], 1, lo[1], hi[1],
                                            t_in, a_in, t_out, a_out, strides[1])
    oz, pz, vz, bz, tz, sz, jz, ez = _start(p[2], d[2], inv[2], 2, lo[2], hi[2],
                                            t_in, a_in, t_out, a_out, strides[2])
    idx = ox + oy + oz
    for _ in range(max_steps):
        out[idx] += w
        if tx <= ty and tx <= tz:  # ties: x before y before z, as in _cell_after
            if tx >= ex:
                break
            idx += jx
            bx += sx
            tx = (bx - px) * vx
        elif ty <= tz:
            if ty >= ey:
                break
            idx += jy
            by += sy
            ty = (by - py) * vy
        else:
            if tz >= ez:
                break
            idx += jz
            bz += sz
            tz = (bz - pz) * vz


@njit(parallel=True, cache=True, fastmath=False)
def _extents(p, d, inv, nx, ny, nz):
    """First and last x index of the cubes each line visits, and their number (0: none)."""
    n = p.shape[0]
    first = np.zeros(n, np.int32)
    last = np.zeros(n, np.int32)
    count = np.zeros(n, np.int64)
    lo = np.zeros(3, np.int64)
    hi = np.array([nx, ny, nz], np.int64)
    for i in prange(n):
        ok, t_in, a_in, t_out, a_out = _clip(p[i], d[i], inv[i], lo, hi)
        if not ok:
            continue
        steps = 1
        for a in range(3):
            if d[i, a] == 0.0:
                c0 = c1 = int(np.floor(p[i, a]))
            else:
                c0 = _cell_after(p[i, a], d[i, a], inv[i, a], a, 0, hi[a], t_in, a_in + 1)
                c1 = _cell_after(p[i, a], d[i, a], inv[i, a], a, 0, hi[a], t_out, a_out)
            steps += abs(c1 - c0)
            if a == 0:
                first[i], last[i] = min(c0, c1), max(c0, c1)
        count[i] = steps
    return first, last, count


@njit(parallel=True, cache=True, fastmath=False)
def _vote_kernel(p, d, inv, w, first, last, count, bounds, ny, nz, out):
    """Slab ``s`` (x in ``[bounds[s], bounds[s+1])``) traces every line that reaches it.

    Slabs are disjoint, so each cube is written by one thread, lines in input order."""
    strides = np.array([ny * nz, nz, 1], np.int64)
    max_steps = bounds[-1] + ny + nz + 3
    for s in prange(len(bounds) - 1):
        lo = np.array([bounds[s], 0, 0], np.int64)
        hi = np.array([bounds[s + 1], ny, nz], np.int64)
        for i in range(p.shape[0]):
            # one cube of slack: the slab's own clipping has the final word
            if count[i] == 0 or last[i] + 1 < lo[0] or first[i] - 1 >= hi[0]:
                continue
            _trace(p[i], d[i], inv[i], w[i], lo, hi, strides, max_steps, out)
    return out


def _slab_bounds(first, last, count, nx: int, n_slabs: int):
    """Slab edges along x that give each slab about the same number of votes."""
    hit = count > 0
    f, l, c = first[hit], last[hit], count[hit].astype(np.float64)
    density = c / (l - f + 1)  # a line's votes spread evenly over its x planes
    step = np.bincount(f, density, nx + 1) - np.bincount(l + 1, density, nx + 1)
    work = np.cumsum(np.cumsum(step[:nx]) + 1e-9)
    cuts = np.searchsorted(work, work[-1] * np.arange(1, n_slabs) / n_slabs) + 1
    return np.unique(np.concatenate([[0], np.clip(cuts, 1, nx), [nx]])).astype(np.int64)


# -- public API ----------------------------------------------------------------------------
def vote(points: Points, directions: Points, grid: VoxelGrid, *, weights: Float | None = None,
         mask: Bool | None = None) -> np.ndarray:
    """Accumulate lines: each adds one vote to every grid cube it passes through.

    Parameters
    ----------
    points : (n, 3) float64
        A world point on each line (e.g. face centroids).
    directions : (n, 3) float64
        Line directions, any nonzero length (e.g. face normals). Lines extend both ways.
    grid : VoxelGrid
        The accumulator grid; lines are clipped to its box.
    weights : (n,) float64, optional
        Vote of each line instead of 1; the result is then float64.
    mask : (n,) bool, optional
        Lines that vote; the others are ignored (and not validated).

    Returns
    -------
    votes : grid.shape int32, or float64 with ``weights``
        ``votes[i, j, k]`` counts (sums the weights of) the lines through cube ``(i, j, k)``,
        each line at most once per cube.

    Raises
    ------
    ValueError
        Bad shapes, a selected line with a non-finite value or a zero direction.
    GridTooLargeError
        The dense array would not fit in memory.

    Notes
    -----
    Exact up to cubes the line only touches (see the module notes), deterministic, and
    identical for any number of threads. Parallel over slabs along axis 0 with no copy of
    the grid per thread.
    """
    p, d, index = _select(points, directions, mask)
    if weights is None:
        dtype = np.dtype(np.int32)
        w = np.ones(len(p), dtype)
    else:
        dtype = np.dtype(np.float64)
        w = np.asarray(weights, dtype=dtype)
        if w.shape != (np.shape(points)[0],):
            raise ValueError(f"weights must have shape ({np.shape(points)[0]},), got {w.shape}")
        w = w[index]
        if not np.isfinite(w).all():
            raise ValueError("weights of the voting lines must be finite")
    grid.check_memory(dtype.itemsize)
    out = np.zeros(grid.n_cells, dtype)
    if len(p):
        q, u, inv = _local_lines(p, d, grid)
        nx, ny, nz = grid.shape
        first, last, count = _extents(q, u, inv, nx, ny, nz)
        bounds = _slab_bounds(first, last, count, nx, SLABS_PER_THREAD * numba.get_num_threads())
        with numba.parallel_chunksize(1):
            _vote_kernel(q, u, inv, w, first, last, count, bounds, ny, nz, out)
    return out.reshape(grid.shape)


def lines_through_cell(points: Points, directions: Points, grid: VoxelGrid, ijk, *,
                       mask: Bool | None = None, pad: float = 0.0) -> Int:
    """Indices of the lines that pass through cube ``ijk`` (the cube's face references).

    Parameters
    ----------
    points, directions : (n, 3) float64
        The lines, as for :func:`vote`.
    grid : VoxelGrid
    ijk : (3,) int
        The cube, inside ``grid.shape``.
    mask : (n,) bool, optional
        Only these lines are considered.
    pad : float
        Grow the cube by this many cube edges on every side (0 = the cube itself).

    Returns
    -------
    (k,) int64
        Ascending indices into ``points``.

    Notes
    -----
    A line is in the (grown) box when its part inside the closed box has positive length;
    on an axis where the direction is 0, when ``i - pad <= p < i + 1 + pad``, as in
    :func:`vote`. Agrees with :func:`vote` for ``pad=0`` up to cubes only touched.
    """
    c = np.asarray(ijk).reshape(-1)
    if c.shape != (3,) or not np.issubdtype(c.dtype, np.integer):
        raise ValueError(f"ijk must be 3 integers, got {ijk!r}")
    if np.any(c < 0) or np.any(c >= np.asarray(grid.shape)):
        raise ValueError(f"cube {tuple(c)} is outside the grid of shape {grid.shape}")
    if not (np.isfinite(pad) and pad >= 0):
        raise ValueError(f"pad must be a finite number >= 0, got {pad!r}")
    p, d, index = _select(points, directions, mask)
    if not len(p):
        return index
    q, u, _ = _local_lines(p, d, grid)
    lo = c - float(pad)
    hi = c + 1.0 + float(pad)
    moving = u != 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (lo - q) / u
        t1 = (hi - q) / u
    t_lo = np.where(moving, np.minimum(t0, t1), -np.inf).max(axis=1)
    t_hi = np.where(moving, np.maximum(t0, t1), np.inf).min(axis=1)
    still_in = np.where(moving, True, (q >= lo) & (q < hi)).all(axis=1)
    return index[still_in & (t_lo < t_hi)]


def line_point_distance(points: Points, directions: Points, q) -> Float:
    """Distance from each line (through ``points`` along ``directions``) to the point ``q``.

    Parameters
    ----------
    points, directions : (n, 3) float64
        Directions need not be unit; zero directions raise ``ValueError``.
    q : (3,) float64

    Returns
    -------
    (n,) float64
    """
    p = np.asarray(points, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64).reshape(3)
    if p.ndim != 2 or p.shape[1] != 3 or d.shape != p.shape:
        raise ValueError(f"points and directions must both be (n, 3), got {p.shape}, {d.shape}")
    norm = np.linalg.norm(d, axis=1)
    if np.any(norm == 0):
        raise ValueError("a line has a zero direction")
    return np.linalg.norm(np.cross(q - p, d), axis=1) / norm


def count_traversed(points: Points, directions: Points, grid: VoxelGrid, *,
                    mask: Bool | None = None) -> int:
    """Total number of (line, cube) visits: ``vote(...).sum()`` without the grid's memory."""
    p, d, _ = _select(points, directions, mask)
    if not len(p):
        return 0
    return int(_extents(*_local_lines(p, d, grid), *grid.shape)[2].sum())


def warmup() -> None:
    """Compile (or load from the on-disk cache) both kernel specialisations on a tiny grid."""
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (2, 2, 2))
    pts = np.array([[0.5, 0.5, 0.5]])
    dirs = np.array([[1.0, 0.3, 0.2]])
    vote(pts, dirs, grid)
    vote(pts, dirs, grid, weights=np.ones(1))


__all__ = ["vote", "lines_through_cell", "line_point_distance", "count_traversed", "warmup"]

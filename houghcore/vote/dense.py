"""The Hough accumulator: every infinite line votes once in each grid cube it passes through.

Notes
-----
Lines are first put in grid units, in float64: ``(p - origin) / cell_size`` as in
:meth:`VoxelGrid.to_local` (cube ``(i, j, k)`` is ``[i, i+1) x [j, j+1) x [k, k+1)``), each
anchored at its point nearest the grid centre, directions scaled to a largest component of
1. The kernel then works in index space only, so world offsets and units do not matter.

The traversal is canonical. A line crosses the plane ``x = j`` at ``t = (j - p) * (1 / d)``,
one formula everywhere; crossings are ordered by ``t``, ties x before y before z. The line
visits the cube after each crossing inside the grid box. The grid is cut into slabs along
axis 0 (contiguous in C order), one task per slab; a slab starts each line from that same
order, so every cube is written by one task, exactly, and any slab or thread count gives the
identical array. A direction component that is exactly 0 puts the line in cube ``floor(p)``
on that axis (a line in a grid plane votes on its upper side). A cube that a line only
touches along an edge or at a corner may or may not be counted.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from houghcore._kernel_args import readonly
from houghcore._threads import threads_for
from houghcore.typed import Bool, Float, Int, Points
from houghcore.vote._traversal import cell_after, clip_box, clip_row, trace_line
from houghcore.vote.grid import VoxelGrid

#: Direction components below this (the largest being 1) count as 0: the line moves less
#: than 1e-190 cubes along that axis across any grid.
TINY_COMPONENT = 1e-200


#: Slabs per thread. A (line, slab) pair costs a setup worth about 10 votes, so slabs are
#: few and cut where they balance the votes (:func:`slab_bounds`).
SLABS_PER_THREAD = 1


#: ... but no slab much larger than this many bytes, for the cache (256^3 int32: 4 slabs).
SLAB_BYTES = 16 * 2**20


#: Fewer lines than this run on the calling thread: waking the pool costs more.
PARALLEL_MIN_LINES = 4096


def threads_for_lines(n_lines: int):
    """All of numba's threads, or only the calling one for a small job (:mod:`houghcore._threads`)."""
    return threads_for(n_lines, PARALLEL_MIN_LINES)


# -- preparation ---------------------------------------------------------------------------
def prepare_lines(points, directions, grid: VoxelGrid, mask, extents: bool = True):
    """Validate; the selected lines in grid units and their extents (:func:`_local_lines`),
    and their indices."""
    if not isinstance(grid, VoxelGrid):
        raise ValueError(f"grid must be a VoxelGrid, got {type(grid).__name__}")
    p = np.ascontiguousarray(_real_array(points, "points"), dtype=np.float64)
    d = np.ascontiguousarray(_real_array(directions, "directions"), dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {p.shape}")
    if d.shape != p.shape:
        raise ValueError(f"directions must have the shape of points {p.shape}, got {d.shape}")
    if mask is None:
        index = np.arange(len(p), dtype=np.int64)
    else:
        m = np.asarray(mask)
        if m.shape != (len(p),) or m.dtype != np.bool_:
            raise ValueError(f"mask must be a ({len(p)},) bool array, got {m.dtype} {m.shape}")
        index = np.flatnonzero(m)
    p, d = readonly(p), readonly(d)  # one kernel specialisation for all input
    shape = np.asarray(grid.shape, dtype=np.int64)
    with threads_for_lines(len(index)):
        q, u, inv, status, first, last, count = _local_lines(
            p, d, index, np.asarray(grid.origin), grid.cell_size, shape, extents
        )
    for code, problem in (
        (1, "non-finite points or directions"),
        (2, "a zero direction"),
        (3, "points too far from the grid to express in cube units"),
    ):
        bad = status == code
        if bad.any():
            raise ValueError(f"{int(bad.sum())} line(s) have {problem}, first line {int(index[np.argmax(bad)])}")
    return q, u, inv, first, last, count, index


def _real_array(values, name: str) -> np.ndarray:
    """``values`` as an array of real numbers (bool, int or float), without casting: a
    complex, string or object array raises rather than losing its meaning to float64."""
    try:
        a = np.asarray(values)
    except ValueError:  # ragged
        raise ValueError(f"{name} must be an (n, 3) array of real numbers") from None
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{name} must be real numbers, got dtype {a.dtype}")
    return a


@njit(parallel=True, cache=True, fastmath=False)
def _local_lines(p, d, index, origin, cell, shape, extents):
    """Lines ``index`` in grid units: anchors ``q`` (nearest the grid centre), directions
    ``u`` (largest component 1), reciprocals ``inv`` (0 for a 0 component); ``status`` 1:
    non-finite, 2: zero direction, 3: overflow in grid units; with ``extents``,
    :func:`_extent` of each line."""
    n = len(index)
    q, u, inv = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    status = np.zeros(n, np.int8)
    first, last, count = np.zeros(n, np.int32), np.zeros(n, np.int32), np.zeros(n, np.int64)
    reach2 = (0.5 * np.sqrt(np.sum(shape.astype(np.float64) ** 2)) + 1.0) ** 2
    for k in prange(n):
        i = index[k]
        if not (
            np.isfinite(p[i, 0])
            and np.isfinite(p[i, 1])
            and np.isfinite(p[i, 2])
            and np.isfinite(d[i, 0])
            and np.isfinite(d[i, 1])
            and np.isfinite(d[i, 2])
        ):
            status[k] = 1
            continue
        scale = max(abs(d[i, 0]), abs(d[i, 1]), abs(d[i, 2]))
        if scale == 0.0:
            status[k] = 2
            continue
        uu, t = 0.0, 0.0
        for a in range(3):
            u[k, a] = d[i, a] / scale
            if abs(u[k, a]) < TINY_COMPONENT:
                u[k, a] = 0.0
            q[k, a] = (p[i, a] - origin[a]) / cell
            if not np.isfinite(q[k, a]):
                status[k] = 3
            uu += u[k, a] * u[k, a]
            t += (0.5 * shape[a] - q[k, a]) * u[k, a]
        if status[k]:
            continue
        r2 = 0.0
        for a in range(3):
            q[k, a] += t / uu * u[k, a]
            r2 += (q[k, a] - 0.5 * shape[a]) ** 2
            if u[k, a] != 0.0:
                inv[k, a] = 1.0 / u[k, a]
        # a line farther than the half diagonal from the centre misses (and the kernel can
        # rely on |q| being of the grid's size)
        if extents and r2 <= reach2:
            first[k], last[k], count[k] = _extent(
                q[k, 0],
                q[k, 1],
                q[k, 2],
                u[k, 0],
                u[k, 1],
                u[k, 2],
                inv[k, 0],
                inv[k, 1],
                inv[k, 2],
                shape[0],
                shape[1],
                shape[2],
            )
    return q, u, inv, status, first, last, count


@njit(cache=True, fastmath=False)
def _extent(px, py, pz, dx, dy, dz, vx, vy, vz, nx, ny, nz):
    """First and last x index of the cubes the line visits in the grid, and how many cubes
    (0: none)."""
    ok, t_in, a_in, t_out, a_out = clip_box(px, py, pz, dx, dy, dz, vx, vy, vz, 0, nx, 0, ny, 0, nz)
    if not ok:
        return 0, 0, 0
    cubes, first, last = 1, 0, 0
    for a, p, d, v, n in ((0, px, dx, vx, nx), (1, py, dy, vy, ny), (2, pz, dz, vz, nz)):
        c0 = c1 = int(np.floor(p))
        if d != 0.0:
            c0 = cell_after(p, d, v, a, 0, n, t_in, a_in + 1)
            c1 = cell_after(p, d, v, a, 0, n, t_out, a_out)
        cubes += abs(c1 - c0)
        if a == 0:
            first, last = min(c0, c1), max(c0, c1)
    return first, last, cubes


@njit(cache=True, fastmath=False)
def _trace_slab(q, u, inv, w, first, last, count, x0, x1, ny, nz, out):
    """Add ``w[i]`` to every cube of the slab ``[x0, x1) x [0, ny) x [0, nz)`` that line
    ``i`` visits, lines in input order (Amanatides-Woo, in the canonical order)."""
    max_steps = x1 - x0 + ny + nz + 3
    for i in range(q.shape[0]):
        # a cube of slack either side: the slab's own clipping has the final word
        if count[i] == 0 or last[i] + 1 < x0 or first[i] - 1 >= x1:
            continue
        trace_line(q, u, inv, i, w[i], x0, x1, 0, ny, 0, nz, ny * nz, nz, 0, max_steps, out)


@njit(parallel=True, cache=True, fastmath=False)
def _vote_kernel(q, u, inv, w, first, last, count, bounds, ny, nz, out):
    """Slab ``s`` (x in ``[bounds[s], bounds[s+1])``) traces every line that reaches it
    into the flat C-order ``out``; no two slabs share a cube."""
    for s in prange(len(bounds) - 1):
        _trace_slab(q, u, inv, w, first, last, count, bounds[s], bounds[s + 1], ny, nz, out)
    return out


@njit(cache=True, fastmath=False)
def _in_box(q, u, inv, lo, hi):
    """Whether each line visits a cube of the box ``[lo, hi)`` (3 floats each)."""
    hit = np.zeros(q.shape[0], np.bool_)
    for i in range(q.shape[0]):
        if np.isfinite(q[i, 0]) and np.isfinite(q[i, 1]) and np.isfinite(q[i, 2]):
            hit[i] = clip_row(q, u, inv, i, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])[0]
    return hit


def slab_bounds(first, last, count, nx: int, n_slabs: int) -> Int:
    """Slab edges along x that give the slabs about equal numbers of votes."""
    density = count / (last - first + 1.0)  # a line's votes spread evenly over its x range
    step = np.bincount(first, density, nx + 1) - np.bincount(last + 1, density, nx + 1)
    work = np.cumsum(np.cumsum(step[:nx]) + 1e-9)
    cuts = np.searchsorted(work, work[-1] * np.arange(1, n_slabs) / n_slabs) + 1
    return np.unique(np.concatenate([[0], np.clip(cuts, 1, nx), [nx]])).astype(np.int64)


# -- public API ----------------------------------------------------------------------------
def vote(
    points: Points, directions: Points, grid: VoxelGrid, *, weights: Float | None = None, mask: Bool | None = None
) -> np.ndarray:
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
        Lines that vote; the others are ignored and not validated.

    Returns
    -------
    votes : grid.shape int32, or float64 with ``weights``
        ``votes[i, j, k]`` counts the lines through cube ``(i, j, k)`` (sums their weights),
        each line at most once per cube.

    Raises
    ------
    ValueError
        Bad shapes or types (e.g. complex points, a grid that is not a VoxelGrid), or a
        voting line with a non-finite value or a zero direction.
    GridTooLargeError
        The dense array would not fit in memory.

    Notes
    -----
    Exact but for cubes a line only touches (module notes); deterministic and identical for
    any thread count, float sums included (each cube adds its lines in input order).
    Parallel over slabs along axis 0; no copy of the grid per thread.
    """
    q, u, inv, first, last, count, index = prepare_lines(points, directions, grid, mask)
    if weights is None:
        dtype: np.dtype = np.dtype(np.int32)
        w = np.ones(len(q), dtype)
    else:
        dtype = np.dtype(np.float64)
        w = np.asarray(_real_array(weights, "weights"), dtype=dtype)
        if w.shape != (len(points),):
            raise ValueError(f"weights must have shape ({len(points)},), got {w.shape}")
        w = w[index]
        if not np.isfinite(w).all():
            raise ValueError("weights of the voting lines must be finite")
    grid.check_memory(dtype.itemsize)
    out = np.zeros(grid.n_cells, dtype)
    if len(q):
        nx, ny, nz = grid.shape
        with threads_for_lines(len(q)), numba.parallel_chunksize(1):
            n_slabs = max(SLABS_PER_THREAD * numba.get_num_threads(), -(-out.nbytes // SLAB_BYTES))
            bounds = slab_bounds(first, last, count, nx, n_slabs)
            _vote_kernel(q, u, inv, w, first, last, count, bounds, ny, nz, out)
    return out.reshape(grid.shape)


def count_traversed(points: Points, directions: Points, grid: VoxelGrid, *, mask: Bool | None = None) -> int:
    """Number of (line, cube) visits, i.e. ``vote(...).sum()``, without the grid's memory."""
    return int(prepare_lines(points, directions, grid, mask)[5].sum())


def lines_through_cell(
    points: Points, directions: Points, grid: VoxelGrid, ijk, *, mask: Bool | None = None, pad: float = 0.0
) -> Int:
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
        Grow the cube by this many cube edges on every side (0: the cube itself).

    Returns
    -------
    (k,) int64
        Ascending indices into ``points``.

    Notes
    -----
    The slab test of :func:`vote`'s own clipping, on the cube grown by ``pad``: with
    ``pad=0`` a line is listed exactly when :func:`vote` counts it in the cube, touching
    cases included. On an axis where its direction is 0 a line is in the box when
    ``i - pad <= p < i + 1 + pad``.
    """
    if not isinstance(grid, VoxelGrid):
        raise ValueError(f"grid must be a VoxelGrid, got {type(grid).__name__}")
    c = np.asarray(ijk).reshape(-1)
    if c.shape != (3,) or not np.issubdtype(c.dtype, np.integer):
        raise ValueError(f"ijk must be 3 integers, got {ijk!r}")
    if np.any(c < 0) or np.any(c >= np.asarray(grid.shape)):
        raise ValueError(f"cube {tuple(int(v) for v in c)} is outside the grid of shape {grid.shape}")
    if not (np.isfinite(pad) and pad >= 0):
        raise ValueError(f"pad must be a finite number >= 0, got {pad!r}")
    q, u, inv, _, _, _, index = prepare_lines(points, directions, grid, mask, extents=False)
    return index[_in_box(q, u, inv, c - float(pad), c + 1.0 + float(pad))]


def line_point_distance(points: Points, directions: Points, q) -> Float:
    """Distance from each line (through ``points`` along ``directions``) to the point ``q``.

    Parameters
    ----------
    points, directions : (n, 3) float64
        Directions need not be unit; a zero direction raises ``ValueError``.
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


def warmup() -> None:
    """Compile, or load from the on-disk cache, both vote specialisations (int32, float64)."""
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (2, 2, 2))
    pts, dirs = np.array([[0.5, 0.5, 0.5]]), np.array([[1.0, 0.3, 0.2]])
    vote(pts, dirs, grid)
    vote(pts, dirs, grid, weights=np.ones(1))


__all__ = ["vote", "count_traversed", "lines_through_cell", "line_point_distance", "warmup"]

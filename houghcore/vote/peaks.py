"""Accumulator peaks: local maxima with non-maximum suppression, ranked by votes.

Shaped like scikit-image's ``hough_line_peaks`` / ``hough_circle_peaks``, which both delegate
to one ``_prominent_peaks``: every peak finder of the package (the 3-D cubes of
:func:`find_peaks` and of sparse accumulation, the direction sphere, the 2-D circle
accumulator, the 1-D offset histogram) ranks and suppresses through :func:`rank_and_suppress`
(or, when its candidates come from elsewhere, its two steps :func:`rank` and
:func:`suppress`), with the arguments checked once, by :func:`check_peak_args`.

Notes
-----
The rule, on an array of votes of any dimension:

1. **Candidates**: cells equal to the maximum of their neighbourhood (by default the
   ``(2 min_distance + 1)^d`` cube, cells outside the array ignored), with ``votes >=
   threshold`` and ``votes > 0``, not excluded. With ``num_peaks`` given on a 3-D grid, only
   the ranked cells the suppression reads are tested (:func:`_first_peaks`), not the whole
   array.
2. **Rank**: votes descending, ties by the lower flat (C-order) index.
3. **Suppress**: greedily in rank order, a candidate is accepted unless an accepted one is
   near it (by default: Chebyshev distance ``<= min_distance``), until ``num_peaks`` are
   accepted.

Plateaus (neighbouring cells with equal votes) thus yield one peak.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from houghcore.typed import Float, Int
from houghcore.vote.grid import VoxelGrid, real_number, shown_value, whole_number

#: Minimum votes of a peak of :func:`find_peaks` when no threshold is given.
DEFAULT_THRESHOLD = 2.0


@dataclass(frozen=True)
class Peaks:
    """Peaks in rank order (most votes first; ties broken by the lower flat cube index).

    Parameters
    ----------
    cells : (k, 3) int64
        Cube indices ``[i, j, k]``.
    votes : (k,) float64
    centers : (k, 3) float64
        World centres of the cubes.
    """

    cells: Int
    votes: Float
    centers: Float

    def __len__(self) -> int:
        return len(self.votes)


@dataclass(frozen=True)
class PeakArgs:
    """Checked peak arguments (:func:`check_peak_args`).

    Parameters
    ----------
    min_distance : int
        >= 1.
    threshold : float
        Finite.
    num_peaks : int or None
        >= 0, None for no limit.
    exclude : (e, d) int64
        Cells inside the array that may not be peaks.
    """

    min_distance: int
    threshold: float
    num_peaks: int | None
    exclude: Int


def check_peak_args(
    shape, *, min_distance=1, threshold=None, num_peaks=None, exclude=None, default_threshold: float = DEFAULT_THRESHOLD
) -> PeakArgs:
    """The one check of the peak arguments every peak finder takes.

    Parameters
    ----------
    shape : tuple of int
        Shape of the vote array (``exclude`` holds cells of it).
    min_distance : int
        An integer (or integral float) >= 1.
    threshold : float, optional
        A finite real number; default ``default_threshold``.
    num_peaks : int, optional
        An integer >= 0, or None.
    exclude : (e, d) int, optional
        Cells inside ``shape``; one cell ``(d,)``, empty or None for none.

    Raises
    ------
    ValueError
        One line naming the argument and the value given.
    """
    distance = whole_number(min_distance)
    if distance is None or distance < 1:
        raise ValueError(f"min_distance must be an integer >= 1, got {shown_value(min_distance)}")
    limit = None if num_peaks is None else whole_number(num_peaks)
    if num_peaks is not None and (limit is None or limit < 0):
        raise ValueError(f"num_peaks must be None or an integer >= 0, got {shown_value(num_peaks)}")
    thr = float(default_threshold) if threshold is None else real_number(threshold)
    if thr is None or not math.isfinite(thr):
        raise ValueError(f"threshold must be None or a finite number, got {shown_value(threshold)}")
    return PeakArgs(distance, thr, limit, _exclude(exclude, tuple(shape)))


def rank(flat: Int, vals) -> Int:
    """The order of candidates ``flat`` (flat indices) with votes ``vals``: votes descending,
    then flat index ascending."""
    return np.lexsort((flat, -vals))


def suppress(
    cells: Int, min_distance: int, num_peaks: int | None = None, *, near: Callable[[Int, int], bool] | None = None
) -> Int:
    """Greedy non-maximum suppression of ranked candidates: the positions kept.

    Parameters
    ----------
    cells : (n, d) int
        Candidate cells in rank order; with ``near``, (n,) identifiers (e.g. flat indices).
    min_distance : int
        A candidate within this Chebyshev distance of a kept one is suppressed.
    num_peaks : int, optional
        Stop once this many are kept.
    near : callable, optional
        ``near(kept, c) -> bool``: whether candidate ``c`` is suppressed by the kept
        candidates ``kept`` (an array of identifiers, never empty); replaces the Chebyshev
        rule (``min_distance`` is then unused).

    Returns
    -------
    (k,) int64
        Positions into ``cells``, ascending.
    """
    if num_peaks is not None and num_peaks <= 0:
        return np.zeros(0, np.int64)
    if near is None:
        c = np.asarray(cells, np.int64)
        c = np.ascontiguousarray(c.reshape(-1, 1) if c.ndim == 1 else c)
        return _suppress_chebyshev(c, int(min_distance), -1 if num_peaks is None else int(num_peaks))
    ids = np.asarray(cells)
    keep: list[int] = []
    for n in range(len(ids)):
        if keep and near(ids[keep], ids[n]):
            continue
        keep.append(n)
        if num_peaks is not None and len(keep) >= num_peaks:
            break
    return np.asarray(keep, np.int64)


@njit(cache=True, fastmath=False)
def _suppress_chebyshev(cells, min_distance, k_max):
    """:func:`suppress` by Chebyshev distance on ranked ``cells`` ((n, d) int64); stop at
    ``k_max`` kept (< 0: no limit). Kept positions."""
    keep = np.empty(len(cells), np.int64)
    n_keep = 0
    d = cells.shape[1]
    for n in range(len(cells)):
        near = False
        for j in range(n_keep):
            c = keep[j]
            near = True
            for a in range(d):
                if abs(cells[c, a] - cells[n, a]) > min_distance:
                    near = False
                    break
            if near:
                break
        if near:
            continue
        keep[n_keep] = n
        n_keep += 1
        if k_max >= 0 and n_keep >= k_max:
            break
    return keep[:n_keep]


def rank_and_suppress(
    values,
    *,
    min_distance: int | None = 1,
    num_peaks: int | None = None,
    threshold: float | None = None,
    exclude: Int | None = None,
    default_threshold: float = DEFAULT_THRESHOLD,
    local_max=None,
    near: Callable[[Int, int], bool] | None = None,
) -> tuple[Int, np.ndarray]:
    """Peaks of an array of votes of any dimension, by the module's rule.

    Parameters
    ----------
    values : array of int or float
        The votes, e.g. (nx, ny, nz) cubes, (nx, ny) circle cells, (n,) bins or directions.
    min_distance : int, optional
        The Chebyshev radius, in cells, of the neighbourhood a candidate is the maximum of and
        of the suppression. None only with both ``local_max`` and ``near``.
    num_peaks, threshold, exclude
        As :func:`check_peak_args` (``exclude`` as cells of ``values``).
    default_threshold : float
        The threshold when ``threshold`` is None.
    local_max : array like ``values``, optional
        The maximum of each cell's own neighbourhood (itself included), for a neighbourhood
        that is not a cube of cells (e.g. the direction sphere).
    near : callable, optional
        A suppression rule other than Chebyshev distance, as for :func:`suppress`, called
        with flat indices.

    Returns
    -------
    flat : (k,) int64
        Flat (C-order) indices of the peaks, in rank order.
    votes : (k,)
        Their votes, of ``values``' dtype.
    """
    values = np.asarray(values)
    if min_distance is None and (local_max is None or near is None):
        raise ValueError("min_distance must be an integer >= 1, got None")
    args = check_peak_args(
        values.shape,
        min_distance=1 if min_distance is None else min_distance,
        threshold=threshold,
        num_peaks=num_peaks,
        exclude=exclude,
        default_threshold=default_threshold,
    )
    if local_max is None and near is None and args.num_peaks is not None and values.ndim == 3:
        return _first_peaks(values, args)  # the cubes' grids (a circle Hough's 2-D votes filter faster whole)
    if local_max is None:
        from scipy import ndimage

        local_max = ndimage.maximum_filter(values, size=2 * args.min_distance + 1, mode="constant", cval=-np.inf)
    elif np.shape(local_max) != values.shape:
        raise ValueError(f"local_max of shape {np.shape(local_max)} does not match votes of shape {values.shape}")
    cand = (values == local_max) & (values >= args.threshold) & (values > 0)
    if len(args.exclude):
        cand[tuple(args.exclude.T)] = False
    flat = np.flatnonzero(cand)
    vals = values.reshape(-1)[flat]
    order = rank(flat, vals)
    flat, vals = flat[order], vals[order]
    if near is None:
        keep = suppress(np.stack(np.unravel_index(flat, values.shape), axis=1), args.min_distance, args.num_peaks)
    else:
        keep = suppress(flat, args.min_distance, args.num_peaks, near=near)
    return flat[keep], vals[keep]


#: Ranked cells :func:`_first_peaks` tests for being their neighbourhood's maximum at a time.
CHUNK = 256


def _first_peaks(values: np.ndarray, args: PeakArgs) -> tuple[Int, np.ndarray]:
    """:func:`rank_and_suppress` by its rule when at most ``args.num_peaks`` are asked for,
    without the maximum filter of the whole array: the cells over the threshold are ranked,
    and only as many of them as the greedy suppression reads are tested for being the
    maximum of their cube (each against its neighbours, cells outside ignored), a chunk at a
    time. The same peaks: whether a cell is a candidate does not depend on the others', and
    the suppression visits them in rank order either way. A 128^3 grid's filter of 5^3
    cubes took 0.1 to 0.3 s a round."""
    limit = int(args.num_peaks or 0)
    if not limit:
        return np.zeros(0, np.int64), values.reshape(-1)[:0]
    shape = np.asarray(values.shape, np.int64)
    v = values.reshape(-1)
    ok = (v >= args.threshold) & (v > 0)
    if len(args.exclude):
        ok[np.ravel_multi_index(tuple(args.exclude.T), values.shape)] = False
    flat = np.flatnonzero(ok)
    vals = v[flat]
    order = rank(flat, vals)
    flat, vals = flat[order], vals[order]
    d = args.min_distance
    span = np.arange(-d, d + 1)
    offsets = np.stack(np.meshgrid(*[span] * values.ndim, indexing="ij"), -1).reshape(-1, values.ndim)
    kept: list[int] = []  # positions into flat
    cells = np.zeros((0, values.ndim), np.int64)
    for lo in range(0, len(flat), CHUNK):
        ids = flat[lo : lo + CHUNK]
        at = np.stack(np.unravel_index(ids, values.shape), axis=1)
        nb = at[:, None, :] + offsets[None]
        inside = ((nb >= 0) & (nb < shape)).all(axis=2)
        around = np.where(inside, v[np.ravel_multi_index(tuple(np.clip(nb, 0, shape - 1).T), values.shape)].T, -np.inf)
        for i in np.flatnonzero(vals[lo : lo + CHUNK] >= around.max(axis=1)):
            if len(cells) and (np.abs(cells - at[i]).max(axis=1) <= d).any():
                continue
            kept.append(lo + int(i))
            cells = np.vstack([cells, at[i]])
            if len(kept) >= limit:
                return flat[kept], vals[kept]
    return flat[kept], vals[kept]


def find_peaks(
    votes: np.ndarray,
    grid: VoxelGrid,
    *,
    min_distance: int = 1,
    threshold: float | None = None,
    num_peaks: int | None = None,
    exclude: Int | None = None,
) -> Peaks:
    """Local maxima of ``votes`` with non-maximum suppression (:func:`rank_and_suppress`).

    Parameters
    ----------
    votes : grid.shape array
    grid : VoxelGrid
    min_distance : int
        Two peaks are at least this many cubes apart (Chebyshev distance > min_distance), >= 1.
        A cube is a candidate when it is the maximum of its ``2*min_distance+1`` cube.
    threshold : float, optional
        Minimum votes of a peak, finite; default: at least 2 votes.
    num_peaks : int, optional
        Return at most this many (>= 0).
    exclude : (e, 3) int, optional
        Cubes inside the grid that may not be peaks (e.g. already tried); may be empty.

    Raises
    ------
    ValueError
        An argument of the wrong type or value (naming it), e.g. votes not matching the grid,
        non-integer ``min_distance``, or an ``exclude`` cube outside the grid.

    Notes
    -----
    Plateaus (neighbouring cubes with equal votes) yield one peak: candidates are visited in
    rank order and each accepted peak suppresses the candidates within ``min_distance``.
    :class:`houghcore.vote.votes.Votes` gives the same for dense and sparse votes alike.
    """
    if not isinstance(grid, VoxelGrid):
        raise ValueError(f"grid must be a VoxelGrid, got {type(grid).__name__}")
    votes = np.asarray(votes)
    if votes.dtype.kind not in "iuf":
        raise ValueError(f"votes must be an integer or float array, got dtype {votes.dtype}")
    if votes.shape != tuple(grid.shape):
        raise ValueError(f"votes of shape {votes.shape} do not match grid shape {grid.shape}")
    flat, vals = rank_and_suppress(
        votes, min_distance=min_distance, threshold=threshold, num_peaks=num_peaks, exclude=exclude
    )
    cells = np.stack(np.unravel_index(flat, votes.shape), axis=1).astype(np.int64)
    return Peaks(cells=cells, votes=vals.astype(np.float64), centers=grid.cell_center(cells))


def _exclude(exclude, shape) -> Int:
    """``exclude`` as an (e, d) int64 array of cells inside ``shape``; ValueError otherwise."""
    d = len(shape)
    if exclude is None:
        return np.zeros((0, d), np.int64)
    try:
        ex = np.asarray(exclude)
    except ValueError:  # ragged
        raise ValueError(f"exclude must be an (e, {d}) integer array, got {shown_value(exclude)}") from None
    if ex.size == 0:
        return np.zeros((0, d), np.int64)
    if ex.shape == (d,):  # one cell
        ex = ex.reshape(1, d)
    if ex.ndim != 2 or ex.shape[1] != d or ex.dtype.kind not in "iuf":
        raise ValueError(f"exclude must be an (e, {d}) integer array, got {ex.dtype} of shape {ex.shape}")
    if ex.dtype.kind == "f" and not (np.isfinite(ex).all() and (ex == np.floor(ex)).all()):
        bad = ex[~(np.isfinite(ex) & (ex == np.floor(ex))).all(axis=1)][0]
        raise ValueError(f"exclude must hold integer cube indices, got {tuple(bad.tolist())}")
    outside = ((ex < 0) | (ex >= np.asarray(shape))).any(axis=1)
    if outside.any():
        bad = tuple(int(v) for v in ex[np.argmax(outside)])
        raise ValueError(f"exclude cube {bad} is outside the grid of shape {tuple(shape)}")
    return ex.astype(np.int64)


__all__ = [
    "DEFAULT_THRESHOLD",
    "PeakArgs",
    "Peaks",
    "check_peak_args",
    "find_peaks",
    "rank",
    "rank_and_suppress",
    "suppress",
]

"""Accumulator peaks: 3-D local maxima with non-maximum suppression, ranked by votes.

Shaped like scikit-image's ``hough_line_peaks``: the vote array travels with the grid that
gives its cubes world coordinates, and :func:`find_peaks` takes exactly that pair.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .grid import VoxelGrid, _real, _shown, _whole
from .typed import Float, Int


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


def find_peaks(votes: np.ndarray, grid: VoxelGrid, *, min_distance: int = 1,
               threshold: float | None = None, num_peaks: int | None = None,
               exclude: Int | None = None) -> Peaks:
    """Local maxima of ``votes`` with non-maximum suppression.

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
    """
    from scipy import ndimage

    if not isinstance(grid, VoxelGrid):
        raise ValueError(f"grid must be a VoxelGrid, got {type(grid).__name__}")
    votes = np.asarray(votes)
    if votes.dtype.kind not in "iuf":
        raise ValueError(f"votes must be an integer or float array, got dtype {votes.dtype}")
    if votes.shape != tuple(grid.shape):
        raise ValueError(f"votes of shape {votes.shape} do not match grid shape {grid.shape}")
    distance = _whole(min_distance)
    if distance is None or distance < 1:
        raise ValueError(f"min_distance must be an integer >= 1, got {_shown(min_distance)}")
    limit = None if num_peaks is None else _whole(num_peaks)
    if num_peaks is not None and (limit is None or limit < 0):
        raise ValueError(f"num_peaks must be None or an integer >= 0, got {_shown(num_peaks)}")
    thr = 2.0 if threshold is None else _real(threshold)
    if thr is None or not math.isfinite(thr):
        raise ValueError(f"threshold must be None or a finite number, got {_shown(threshold)}")
    ex = _exclude(exclude, grid.shape)
    size = 2 * distance + 1
    local_max = ndimage.maximum_filter(votes, size=size, mode="constant", cval=-np.inf)
    cand = (votes == local_max) & (votes >= thr) & (votes > 0)
    if len(ex):
        cand[ex[:, 0], ex[:, 1], ex[:, 2]] = False
    flat = np.flatnonzero(cand)
    vals = votes.reshape(-1)[flat]
    order = np.lexsort((flat, -vals))          # votes descending, then flat index ascending
    flat, vals = flat[order], vals[order]
    cells = np.stack(np.unravel_index(flat, votes.shape), axis=1).astype(np.int64)
    keep: list[int] = []
    for n in range(len(flat)):
        if limit is not None and len(keep) >= limit:
            break
        c = cells[n]
        if keep and np.any(np.max(np.abs(cells[keep] - c), axis=1) <= distance):
            continue
        keep.append(n)
    cells = cells[keep]
    return Peaks(cells=cells, votes=vals[keep].astype(np.float64), centers=grid.cell_center(cells))


def _exclude(exclude, shape) -> Int:
    """``exclude`` as an (e, 3) int64 array of cubes inside ``shape``; ValueError otherwise."""
    if exclude is None:
        return np.zeros((0, 3), np.int64)
    try:
        ex = np.asarray(exclude)
    except ValueError:                          # ragged
        raise ValueError(f"exclude must be an (e, 3) integer array, got {_shown(exclude)}") from None
    if ex.size == 0:
        return np.zeros((0, 3), np.int64)
    if ex.shape == (3,):                        # one cube
        ex = ex.reshape(1, 3)
    if ex.ndim != 2 or ex.shape[1] != 3 or ex.dtype.kind not in "iuf":
        raise ValueError(f"exclude must be an (e, 3) integer array, got {ex.dtype} of shape {ex.shape}")
    if ex.dtype.kind == "f" and not (np.isfinite(ex).all() and (ex == np.floor(ex)).all()):
        bad = ex[~(np.isfinite(ex) & (ex == np.floor(ex))).all(axis=1)][0]
        raise ValueError(f"exclude must hold integer cube indices, got {tuple(bad.tolist())}")
    outside = ((ex < 0) | (ex >= np.asarray(shape))).any(axis=1)
    if outside.any():
        bad = tuple(int(v) for v in ex[np.argmax(outside)])
        raise ValueError(f"exclude cube {bad} is outside the grid of shape {tuple(shape)}")
    return ex.astype(np.int64)

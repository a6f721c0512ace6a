"""Accumulator peaks: 3-D local maxima with non-maximum suppression, ranked by votes.

Shaped like scikit-image's ``hough_line_peaks``: the vote array travels with the grid that
gives its cubes world coordinates, and :func:`find_peaks` takes exactly that pair.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import VoxelGrid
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
        Two peaks are at least this many cubes apart (Chebyshev distance > min_distance).
        A cube is a candidate when it is the maximum of its ``2*min_distance+1`` cube.
    threshold : float, optional
        Minimum votes of a peak; default: at least 2 votes.
    num_peaks : int, optional
        Return at most this many.
    exclude : (e, 3) int, optional
        Cubes that may not be peaks (e.g. already tried).

    Notes
    -----
    Plateaus (neighbouring cubes with equal votes) yield one peak: candidates are visited in
    rank order and each accepted peak suppresses the candidates within ``min_distance``.
    """
    from scipy import ndimage

    votes = np.asarray(votes)
    if votes.shape != tuple(grid.shape):
        raise ValueError(f"votes of shape {votes.shape} do not match grid shape {grid.shape}")
    if min_distance < 1:
        raise ValueError(f"min_distance must be >= 1, got {min_distance}")
    thr = 2 if threshold is None else threshold
    size = 2 * int(min_distance) + 1
    local_max = ndimage.maximum_filter(votes, size=size, mode="constant", cval=-np.inf)
    cand = (votes == local_max) & (votes >= thr) & (votes > 0)
    if exclude is not None and len(exclude):
        ex = np.asarray(exclude, dtype=np.int64).reshape(-1, 3)
        cand[ex[:, 0], ex[:, 1], ex[:, 2]] = False
    flat = np.flatnonzero(cand)
    vals = votes.reshape(-1)[flat]
    order = np.lexsort((flat, -vals))          # votes descending, then flat index ascending
    flat, vals = flat[order], vals[order]
    cells = np.stack(np.unravel_index(flat, votes.shape), axis=1).astype(np.int64)
    keep: list[int] = []
    for n in range(len(flat)):
        c = cells[n]
        if keep and np.any(np.max(np.abs(cells[keep] - c), axis=1) <= min_distance):
            continue
        keep.append(n)
        if num_peaks is not None and len(keep) >= num_peaks:
            break
    cells = cells[keep]
    return Peaks(cells=cells, votes=vals[keep].astype(np.float64), centers=grid.cell_center(cells))

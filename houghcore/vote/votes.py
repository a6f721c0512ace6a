"""One vote type: the votes of a grid, dense or sparse, with one way to take their peaks.

:func:`cast_votes` lets the active valid faces' normal lines vote in a grid and returns
:class:`Votes`: the dense array (:func:`houghcore.vote.dense.vote`) when it fits the memory
budget, else the block bounds of sparse accumulation (:class:`houghcore.vote.sparse.SparseVotes`).
:meth:`Votes.find_peaks` takes the same arguments and gives the same peaks (cells, votes,
centres, order) either way: both go through :func:`houghcore.vote.peaks.rank_and_suppress`'s
checks, ranking and suppression.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.typed import Int
from houghcore.vote.dense import vote
from houghcore.vote.grid import GridTooLargeError, VoxelGrid
from houghcore.vote.normals import FaceFrames
from houghcore.vote.peaks import Peaks, find_peaks
from houghcore.vote.sparse import SparseVotes, sparse_votes


@dataclass(frozen=True, eq=False)
class Votes:
    """The votes of ``grid``: a dense ``grid.shape`` array or a :class:`SparseVotes`.

    Parameters
    ----------
    grid : VoxelGrid
    data : ndarray or SparseVotes
        An integer or float array of ``grid.shape``, or sparse votes of ``grid``.

    Raises
    ------
    ValueError
        ``grid`` not a VoxelGrid, or ``data`` not votes of it.
    """

    grid: VoxelGrid
    data: np.ndarray | SparseVotes

    def __post_init__(self) -> None:
        if not isinstance(self.grid, VoxelGrid):
            raise ValueError(f"grid must be a VoxelGrid, got {type(self.grid).__name__}")
        if isinstance(self.data, SparseVotes):
            if self.data.grid != self.grid:
                raise ValueError("sparse votes of another grid")
            return
        a = np.asarray(self.data)
        if a.dtype.kind not in "iuf":
            raise ValueError(f"votes must be an integer or float array, got dtype {a.dtype}")
        if a.shape != tuple(self.grid.shape):
            raise ValueError(f"votes of shape {a.shape} do not match grid shape {self.grid.shape}")
        object.__setattr__(self, "data", a)

    @property
    def is_sparse(self) -> bool:
        return isinstance(self.data, SparseVotes)

    @property
    def dense(self) -> np.ndarray | None:
        """The ``grid.shape`` vote array, or None for sparse votes."""
        return None if isinstance(self.data, SparseVotes) else self.data

    @property
    def sparse(self) -> SparseVotes | None:
        """The sparse votes, or None for dense ones."""
        return self.data if isinstance(self.data, SparseVotes) else None

    @property
    def dtype(self) -> np.dtype:
        """int32 for counts, float64 for weighted votes."""
        return self.data.dtype

    def find_peaks(
        self,
        *,
        min_distance: int = 1,
        num_peaks: int | None = None,
        threshold: float | None = None,
        exclude: Int | None = None,
    ) -> Peaks:
        """Local maxima with non-maximum suppression, most votes first.

        Parameters
        ----------
        min_distance, num_peaks, threshold, exclude
            As for :func:`houghcore.vote.peaks.find_peaks`, for dense and sparse votes alike.

        Returns
        -------
        Peaks
            The same cells, votes, centres and order for dense and sparse votes (sparse ones
            give a :class:`~houghcore.vote.sparse.SparsePeaks`, which also says what it cost).

        Raises
        ------
        ValueError
            A bad argument, in one line naming it.
        """
        if isinstance(self.data, SparseVotes):
            return self.data.find_peaks(
                min_distance=min_distance, num_peaks=num_peaks, threshold=threshold, exclude=exclude
            )
        return find_peaks(
            self.data, self.grid, min_distance=min_distance, num_peaks=num_peaks, threshold=threshold, exclude=exclude
        )

    def max(self) -> float:
        """The most votes in a cube; 0.0 when no cube holds a positive vote.

        Sparse votes trace only the blocks that can hold the top cube (the first peak).
        """
        if not isinstance(self.data, SparseVotes):
            return max(float(self.data.max()), 0.0)
        top = self.data.find_peaks(min_distance=1, num_peaks=1, threshold=-np.finfo(np.float64).max)
        return float(top.votes[0]) if len(top) else 0.0


def dense_fits(grid: VoxelGrid, area_weighted: bool = False, *, budget: int | None = None) -> bool:
    """Whether the dense vote array of ``grid`` (int32, float64 when area-weighted) fits the
    memory budget (:meth:`VoxelGrid.check_memory`; default :func:`houghcore.vote.grid.memory_budget`)."""
    try:
        grid.check_memory(8 if area_weighted else 4, budget=budget)
    except GridTooLargeError:
        return False
    return True


def cast_votes(
    frames: FaceFrames,
    grid: VoxelGrid,
    *,
    active=None,
    area_weighted: bool = False,
    sparse: bool | None = None,
    budget: int | None = None,
) -> Votes:
    """The votes of the normal lines of the active valid faces.

    Parameters
    ----------
    frames : FaceFrames
        Centroids, normals, areas and the valid mask of the faces.
    grid : VoxelGrid
    active : (m,) bool, optional
        Faces that vote (with ``frames.valid``); default all valid faces.
    area_weighted : bool
        Each line votes its face's area (float64 votes) instead of 1 (int32).
    sparse : bool, optional
        Force sparse (True) or dense (False) votes; default sparse exactly when the dense
        array does not fit the budget (:func:`dense_fits`).
    budget : int, optional
        Bytes the votes may take; default :func:`houghcore.vote.grid.memory_budget` (dense votes
        must fit that too: :func:`houghcore.vote.dense.vote` checks it).

    Raises
    ------
    ValueError
        A bad argument (naming it).
    GridTooLargeError
        Forced dense votes, or even sparse ones, do not fit the budget.
    """
    if sparse is not None and not isinstance(sparse, (bool, np.bool_)):
        raise ValueError(f"sparse must be None, True or False, got {sparse!r}")
    if not isinstance(grid, VoxelGrid):
        raise ValueError(f"grid must be a VoxelGrid, got {type(grid).__name__}")
    valid = np.asarray(frames.valid, bool)
    if active is None:
        mask = valid
    else:
        a = np.asarray(active)
        if a.shape != valid.shape:
            raise ValueError(f"active must be a boolean mask of {len(valid)} faces, got shape {a.shape}")
        mask = valid & a.astype(bool)
    weights = frames.areas if area_weighted else None
    if sparse is None:
        sparse = not dense_fits(grid, area_weighted, budget=budget)
    if sparse:
        return Votes(
            grid, sparse_votes(frames.centroids, frames.normals, grid, weights=weights, mask=mask, budget=budget)
        )
    if budget is not None:
        grid.check_memory(8 if area_weighted else 4, budget=budget)
    return Votes(grid, vote(frames.centroids, frames.normals, grid, weights=weights, mask=mask))


__all__ = ["Votes", "cast_votes", "dense_fits"]

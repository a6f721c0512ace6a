"""Sparse accumulation: the peaks of a grid too large to hold densely, exactly as the dense ones.

Notes
-----
Exact coarse-to-fine branch and bound (kernels in :mod:`houghcore.vote._sparse_kernels`):

1. **Coarse pass.** The fine grid is cut into blocks of ``b x b x b`` fine cubes (planes at
   multiples of ``b``, the last block on an axis may be shorter). One traversal of every line
   with the fine grid's own crossing arithmetic gives each block the number of lines through
   it and the sum of their (non-negative parts of the) weights: an exact upper bound of every
   fine vote inside the block.
2. **Blocks by bound.** Blocks whose bound can hold a peak (``>= threshold`` and ``> 0``) are
   taken in descending bound, in batches of doubling size. For a batch, one more coarse pass
   lists the lines (in input order) of each block of the batch and of its neighbours within
   ``ceil(min_distance / b)`` blocks; each such block's fine votes are traced on its own box,
   which gives the very values :func:`houghcore.vote.dense.vote` gives there (same cubes, same
   float sums in input order). A block's candidates are the local maxima of its fine votes
   with a halo of ``min_distance`` cubes from the neighbours (-inf outside the grid), as in
   :func:`houghcore.vote.peaks.find_peaks`.
3. **Stop.** With ``B`` the bound of the next block not yet traced, every candidate above
   ``B`` has been found, so the candidates ranked above ``B`` are the true head of the ranked
   candidate list. Non-maximum suppression over that head is the dense suppression over it;
   once it accepts ``num_peaks`` peaks the answer is final. Without ``num_peaks`` every block
   that can hold a candidate is traced.

Memory: the lines in grid units (about :data:`LINE_BYTES` each), the coarse arrays
(:data:`COARSE_BYTES` per block), the line lists of one batch (4 bytes per line and block) and
the traced blocks kept for later calls. All is checked against
:func:`houghcore.vote.grid.memory_budget` before it is allocated; what does not fit raises
:class:`~houghcore.vote.grid.GridTooLargeError`, never an out-of-memory kill.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

import numba
import numpy as np

from houghcore.typed import Bool, Float, Int, Points
from houghcore.vote import _sparse_kernels as K
from houghcore.vote import grid as _grid
from houghcore.vote.dense import prepare_lines, slab_bounds, threads_for_lines
from houghcore.vote.grid import GridTooLargeError, VoxelGrid
from houghcore.vote.peaks import Peaks, check_peak_args, rank, suppress

#: Fine cubes along each edge of a block.
DEFAULT_BLOCK = 8
#: Blocks traced in the first batch; each later batch doubles.
FIRST_BATCH = 256
#: Bytes held per line: anchors, directions, reciprocals, extents, index and weights.
LINE_BYTES = 128
#: Bytes held per block: bound, line count, slot and the ranking.
COARSE_BYTES = 40
#: Bytes of one entry of a line list.
LIST_BYTES = 4
#: Fewer blocks than this find their candidates on the calling thread.
PARALLEL_MIN_BLOCKS = 64
#: Fraction of the budget left after lines and coarse arrays that traced blocks may keep.
CACHE_FRACTION = 0.25


@dataclass(frozen=True)
class SparsePeaks(Peaks):
    """:class:`~houghcore.vote.peaks.Peaks` found by sparse accumulation, with what it cost.

    Parameters
    ----------
    nbytes : int
        Peak bytes of the arrays the sparse accumulation held (lines, coarse grid, line
        lists, traced blocks), as counted against the memory budget.
    blocks : int
        Blocks traced at the fine resolution so far.
    """

    nbytes: int = 0
    blocks: int = 0


@contextmanager
def _one_thread_unless(parallel: bool):
    """Numba's threads as they are, or only the calling thread for a small job."""
    before = numba.get_num_threads()
    if not parallel:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _budget(budget) -> int:
    return _grid.memory_budget() if budget is None else int(budget)


def _too_large(grid: VoxelGrid, what: str, need: int, budget: int) -> GridTooLargeError:
    sh = grid.shape
    return GridTooLargeError(
        f"sparse accumulation of a {sh[0]}x{sh[1]}x{sh[2]} grid needs {need / 2**30:.2f} GiB for "
        f"{what}, more than the {budget / 2**30:.2f} GiB available (use a larger cube size, "
        f"fewer faces, or a larger block)"
    )


class SparseVotes:
    """The votes of a grid held as block bounds, traced finely only where peaks can be.

    Build with :func:`sparse_votes`; :meth:`find_peaks` then equals
    :func:`houghcore.vote.peaks.find_peaks` on the dense :func:`houghcore.vote.dense.vote` array.
    Traced blocks are kept, so repeated calls (other ``exclude``) cost little.
    """

    def __init__(
        self,
        points: Points,
        directions: Points,
        grid: VoxelGrid,
        *,
        weights: Float | None = None,
        mask: Bool | None = None,
        block: int = DEFAULT_BLOCK,
        budget: int | None = None,
    ):
        if isinstance(block, bool) or int(block) != block or block < 1:
            raise ValueError(f"block must be a positive integer, got {block!r}")
        self.grid, self.block = grid, int(block)
        self.budget = _budget(budget)
        b = self.block
        self.coarse_shape = tuple(-(-n // b) for n in grid.shape)
        n_coarse = math.prod(self.coarse_shape)
        n = len(np.asarray(points)) if mask is None else int(np.count_nonzero(mask))
        fixed = n * LINE_BYTES + n_coarse * COARSE_BYTES
        if fixed > self.budget:
            raise _too_large(grid, f"{n:,} lines and {n_coarse:,} blocks of {b}^3 cubes", fixed, self.budget)
        q, u, inv, first, last, count, index = prepare_lines(points, directions, grid, mask)
        if weights is None:
            self.dtype: np.dtype = np.dtype(np.int32)
            w = w_bound = np.ones(len(q), self.dtype)
            cvotes = np.zeros(n_coarse, np.int64)
        else:
            self.dtype = np.dtype(np.float64)
            w = np.asarray(weights, dtype=np.float64)
            if w.shape != (len(points),):
                raise ValueError(f"weights must have shape ({len(points)},), got {w.shape}")
            w = np.ascontiguousarray(w[index])
            if not np.isfinite(w).all():
                raise ValueError("weights of the voting lines must be finite")
            w_bound = np.maximum(w, 0.0)  # rounding is monotone: sums of these bound any subset sum
            cvotes = np.zeros(n_coarse, np.float64)
        self._q, self._u, self._inv, self._w, self._count = q, u, inv, w, count
        ccounts = np.zeros(n_coarse, np.int64)
        self._slot = np.full(n_coarse, -1, np.int64)
        nx, ny, nz = grid.shape
        cx, cy, cz = self.coarse_shape
        if len(q):
            with threads_for_lines(len(q)), numba.parallel_chunksize(1):
                self._bounds = slab_bounds(first // b, last // b, count, cx, 2 * numba.get_num_threads())
                K.coarse_pass(q, u, inv, w_bound, count, b, nx, ny, nz, self._bounds, cy, cz,
                              0, cvotes, ccounts, self._slot,
                              np.zeros(0, np.int64), np.zeros(0, np.int32))  # fmt: skip
        else:
            self._bounds = np.array([0, cx], np.int64)
        self.bounds, self.counts = cvotes, ccounts
        self._fixed = fixed
        self._where = np.full(n_coarse, -1, np.int64)  # coarse flat index -> slot in the pool
        self._pool = np.zeros((0, b, b, b), self.dtype)  # traced fine votes of blocks
        self._n_pool = 0
        self._cands: dict = {}  # (min_distance, thr) -> {block: (flat, vals)}
        self.nbytes = fixed

    # -- tracing -----------------------------------------------------------------------
    def _box(self, c: Int):
        """Fine boxes ``[lo, hi)`` of the blocks with coarse flat indices ``c``."""
        lo = np.stack(np.unravel_index(c, self.coarse_shape), axis=1).astype(np.int64) * self.block
        hi = np.minimum(lo + self.block, np.asarray(self.grid.shape, np.int64))
        return lo, hi

    def _neighbours(self, c: Int, ring: int) -> Int:
        """Coarse flat indices within ``ring`` blocks (Chebyshev) of the blocks ``c``."""
        ijk = np.stack(np.unravel_index(c, self.coarse_shape), axis=1)
        r = np.arange(-ring, ring + 1)
        off = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
        nb = (ijk[:, None, :] + off[None, :, :]).reshape(-1, 3)
        ok = np.all((nb >= 0) & (nb < np.asarray(self.coarse_shape)), axis=1)
        return np.unique(np.ravel_multi_index(tuple(nb[ok].T), self.coarse_shape))

    def _trace(self, c: Int) -> None:
        """Trace the fine votes of blocks ``c`` (not yet traced) and keep them."""
        if len(c) == 0:
            return
        sizes = self.counts[c]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        lo, hi = self._box(c)
        cells = np.prod(hi - lo, axis=1)
        offsets = np.concatenate([[0], np.cumsum(cells)]).astype(np.int64)
        need = int(sizes.sum()) * LIST_BYTES + int(offsets[-1]) * self.dtype.itemsize
        self.nbytes = max(self.nbytes, self._fixed + self._pool.nbytes + need)
        lists = np.empty(int(sizes.sum()), np.int32)
        cursor = starts.copy()
        self._slot[c] = np.arange(len(c))
        nx, ny, nz = self.grid.shape
        _, cy, cz = self.coarse_shape
        try:
            with threads_for_lines(len(self._q)), numba.parallel_chunksize(1):
                K.coarse_pass(self._q, self._u, self._inv, self._w, self._count, self.block,
                              nx, ny, nz, self._bounds, cy, cz,
                              1, self.bounds, self.counts, self._slot, cursor, lists)  # fmt: skip
        finally:
            self._slot[c] = -1
        if not np.array_equal(cursor, starts + sizes):  # the two passes must agree exactly
            raise RuntimeError("sparse accumulation: coarse line lists disagree with the counts")
        out = np.zeros(int(offsets[-1]), self.dtype)
        with threads_for_lines(int(sizes.sum())):
            K.trace_blocks(self._q, self._u, self._inv, self._w, lists, starts, starts + sizes, lo, hi, out, offsets)
        del lists
        if self._n_pool + len(c) > len(self._pool):
            grown = np.zeros((max(2 * len(self._pool), self._n_pool + len(c)),) + self._pool.shape[1:], self.dtype)
            self.nbytes = max(self.nbytes, self._fixed + self._pool.nbytes + grown.nbytes + out.nbytes)
            grown[: self._n_pool] = self._pool[: self._n_pool]
            self._pool = grown
        for k, ci in enumerate(c.tolist()):
            sx, sy, sz = (int(v) for v in hi[k] - lo[k])
            self._pool[self._n_pool, :sx, :sy, :sz] = out[offsets[k] : offsets[k + 1]].reshape(sx, sy, sz)
            self._where[ci] = self._n_pool
            self._n_pool += 1

    def _room(self, targets: Int, ring: int) -> tuple[Int, int]:
        """The blocks to trace for ``targets`` and the bytes that takes."""
        new = self._neighbours(targets, ring)
        new = new[self._where[new] < 0]
        grow = max(0, self._n_pool + len(new) - len(self._pool))
        block_bytes = self.block**3 * self.dtype.itemsize
        need = (
            int(self.counts[new].sum()) * LIST_BYTES
            + len(new) * block_bytes
            + (max(grow, len(self._pool)) + len(self._pool)) * block_bytes * (grow > 0)
        )
        return new, need

    def _forget(self) -> None:
        """Drop every traced block."""
        self._where[:] = -1
        self._pool = np.zeros((0,) + self._pool.shape[1:], self.dtype)
        self._n_pool = 0

    def _prepare_batch(self, targets: Int, ring: int) -> Int:
        """Trace what ``targets`` need, fewer targets when that does not fit; the targets done."""
        room = self.budget - self._fixed
        if self._pool.nbytes > CACHE_FRACTION * room:
            self._forget()
        while True:
            new, need = self._room(targets, ring)
            if self._pool.nbytes + need <= room:
                break
            if self._n_pool:
                self._forget()  # drop kept blocks before shrinking the batch
                continue
            if len(targets) == 1:
                raise _too_large(
                    self.grid, "the line lists of one block and its neighbours", self._fixed + need, self.budget
                )
            targets = targets[: len(targets) // 2]
        self._trace(new)
        return targets

    def _candidates(self, targets: Int, m: int, thr: float) -> list:
        """``(flat fine indices, votes)`` of the candidates in each block of ``targets``."""
        nx, ny, nz = self.grid.shape
        _, cy, cz = self.coarse_shape
        b = self.block
        targets = np.ascontiguousarray(targets, np.int64)
        marks = np.zeros((len(targets), b, b, b), np.uint8)
        self.nbytes = max(self.nbytes, self._fixed + self._pool.nbytes + marks.nbytes)
        with _one_thread_unless(len(targets) >= PARALLEL_MIN_BLOCKS):
            ok = K.pool_candidates(self._pool, self._where, cy, cz, b, nx, ny, nz, targets, int(m), float(thr), marks)
        if not ok.all():
            raise RuntimeError("sparse accumulation: a neighbouring block was not traced")
        t, i, j, k = np.nonzero(marks)
        vals = self._pool[self._where[targets[t]], i, j, k].astype(np.float64)
        lo = np.stack(np.unravel_index(targets[t], self.coarse_shape), axis=1) * b
        flat = np.ravel_multi_index((lo[:, 0] + i, lo[:, 1] + j, lo[:, 2] + k), self.grid.shape)
        cut = np.searchsorted(t, np.arange(1, len(targets)))
        return list(zip(np.split(flat.astype(np.int64), cut), np.split(vals, cut)))

    # -- peaks -------------------------------------------------------------------------
    def find_peaks(
        self,
        *,
        min_distance: int = 1,
        threshold: float | None = None,
        num_peaks: int | None = None,
        exclude: Int | None = None,
    ) -> SparsePeaks:
        """:func:`houghcore.vote.peaks.find_peaks` of the dense votes, without the dense array.

        Parameters
        ----------
        min_distance, threshold, num_peaks, exclude
            As for :func:`houghcore.vote.peaks.find_peaks`.

        Returns
        -------
        SparsePeaks
            Identical cells, votes and centres, in the same order.
        """
        args = check_peak_args(
            self.grid.shape, min_distance=min_distance, threshold=threshold, num_peaks=num_peaks, exclude=exclude
        )
        m, thr, k_max = args.min_distance, args.threshold, args.num_peaks
        ex = set(np.ravel_multi_index(tuple(args.exclude.T), self.grid.shape).tolist()) if len(args.exclude) else set()
        if k_max == 0:  # as find_peaks: no peak asked, none given
            return SparsePeaks(
                np.zeros((0, 3), np.int64), np.zeros(0, np.float64), np.zeros((0, 3)), nbytes=self.nbytes, blocks=0
            )
        ring = -(-m // self.block)
        ok = (self.bounds >= thr) & (self.bounds > 0)
        eligible = np.flatnonzero(ok)
        eligible = eligible[np.argsort(-self.bounds[eligible], kind="stable")]
        self.nbytes = max(self.nbytes, self._fixed + self._pool.nbytes + eligible.nbytes)
        found = self._cands.setdefault((m, float(thr)), {})
        done, batch = 0, FIRST_BATCH
        shape = self.grid.shape
        while True:
            todo = eligible[done : done + batch]
            todo = todo[[ci not in found for ci in todo.tolist()]] if len(todo) else todo
            if len(todo):
                todo_done = self._prepare_batch(todo, ring)
                found.update(zip(todo_done.tolist(), self._candidates(todo_done, m, thr)))
                if len(todo_done) < len(todo):  # memory cut the batch: go on from there
                    done = int(np.flatnonzero(eligible == todo[len(todo_done)])[0])
                    continue
            done = min(done + batch, len(eligible))
            batch *= 2
            if k_max is None and done < len(eligible):
                continue  # every candidate is needed: rank once
            bound_next = self.bounds[eligible[done]] if done < len(eligible) else -np.inf
            flat, vals = _gather(found, eligible[:done], ex)
            head = vals > bound_next
            keep = suppress(np.stack(np.unravel_index(flat[head], shape), axis=1), m, k_max)
            if done >= len(eligible) or (k_max is not None and len(keep) >= k_max):  # k_max None: done is all
                break
        cells = np.stack(np.unravel_index(flat[head][keep], shape), axis=1).astype(np.int64)
        return SparsePeaks(
            cells=cells,
            votes=vals[head][keep].astype(np.float64),
            centers=self.grid.cell_center(cells),
            nbytes=int(self.nbytes),
            blocks=self._n_pool,
        )


def _gather(found: dict, blocks: Int, ex: set):
    """Candidates of ``blocks`` less the excluded, ranked: votes descending, flat ascending."""
    parts = [found[ci] for ci in blocks.tolist()]
    flat = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, np.int64)
    vals = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0)
    if ex and len(flat):
        keep = ~np.isin(flat, np.fromiter(ex, np.int64, len(ex)))
        flat, vals = flat[keep], vals[keep]
    order = rank(flat, vals)
    return flat[order], vals[order]


#: The coarse pass of the lines, a :class:`SparseVotes` to take peaks from (its constructor).
sparse_votes = SparseVotes


def find_peaks_sparse(
    points: Points,
    directions: Points,
    grid: VoxelGrid,
    *,
    min_distance: int = 1,
    num_peaks: int | None = None,
    threshold: float | None = None,
    exclude: Int | None = None,
    weights: Float | None = None,
    mask: Bool | None = None,
    block: int = DEFAULT_BLOCK,
    budget: int | None = None,
) -> SparsePeaks:
    """``find_peaks(vote(points, directions, grid, ...), grid, ...)`` without the dense grid.

    Parameters
    ----------
    points, directions : (n, 3) float64
        The lines, as for :func:`houghcore.vote.dense.vote`.
    grid : VoxelGrid
    weights : (n,) float64, optional
        Vote of each line instead of 1.
    mask : (n,) bool, optional
        Lines that vote.
    min_distance, num_peaks, threshold, exclude
        As for :func:`houghcore.vote.peaks.find_peaks`.
    block : int
        Fine cubes along each edge of a block of the coarse pass.
    budget : int, optional
        Bytes it may hold; default :func:`houghcore.vote.grid.memory_budget`.

    Returns
    -------
    SparsePeaks
        The dense result exactly (cells, votes, centres, order), and ``nbytes``: the memory
        it held at most.

    Raises
    ------
    ValueError
        Bad lines or peak arguments.
    GridTooLargeError
        Even the sparse arrays would not fit in ``budget``.
    """
    sv = SparseVotes(points, directions, grid, weights=weights, mask=mask, block=block, budget=budget)
    return sv.find_peaks(min_distance=min_distance, threshold=threshold, num_peaks=num_peaks, exclude=exclude)


__all__ = ["DEFAULT_BLOCK", "SparsePeaks", "SparseVotes", "find_peaks_sparse", "sparse_votes"]

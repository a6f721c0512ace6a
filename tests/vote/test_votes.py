"""One vote type (houghcore.vote.votes) and the one peak helper (houghcore.vote.peaks.rank_and_suppress)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import houghcore.vote.grid as grid_mod
from houghcore.vote.dense import vote
from houghcore.vote.grid import GridTooLargeError, VoxelGrid
from houghcore.vote.normals import FaceFrames
from houghcore.vote.peaks import Peaks, check_peak_args, find_peaks, rank_and_suppress, suppress
from houghcore.vote.sparse import SparsePeaks, SparseVotes
from houghcore.vote.votes import Votes, cast_votes, dense_fits


def _frames(rng, n, shape, grid, centres=5, spread=1.5):
    """Face frames whose normal lines aim (with noise) at a few centres; some faces invalid."""
    c = rng.uniform(6, np.asarray(shape) - 6, (centres, 3))
    p = rng.uniform(-5, np.asarray(shape) + 5, (n, 3))
    d = c[rng.integers(0, centres, n)] - p + rng.normal(0, spread, (n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    valid = rng.random(n) < 0.95
    d[~valid] = 0.0
    areas = np.where(valid, rng.uniform(0.1, 2.0, n), 0.0)
    return FaceFrames(p * grid.cell_size + np.asarray(grid.origin), d, areas, valid)


def _same(a: Peaks, b: Peaks):
    np.testing.assert_array_equal(a.cells, b.cells)
    np.testing.assert_array_equal(a.votes, b.votes)
    np.testing.assert_array_equal(a.centers, b.centers)


def _one_line(err) -> bool:
    return "\n" not in str(err) and len(str(err)) < 200


# == Votes: dense and sparse alike =======================================================
@pytest.mark.parametrize("shape, weighted", [((40, 36, 30), False), ((33, 41, 29), True)])
def test_dense_and_sparse_votes_give_identical_peaks(shape, weighted):
    rng = np.random.default_rng(sum(shape))
    grid = VoxelGrid((-1.0, 2.0, 0.5), 0.5, shape)
    frames = _frames(rng, 1500, shape, grid)
    active = rng.random(1500) < 0.85
    dense = cast_votes(frames, grid, active=active, area_weighted=weighted, sparse=False)
    sparse = cast_votes(frames, grid, active=active, area_weighted=weighted, sparse=True)
    assert not dense.is_sparse and dense.dense is not None and dense.sparse is None
    assert sparse.is_sparse and sparse.dense is None and isinstance(sparse.sparse, SparseVotes)
    assert dense.dtype == sparse.dtype == (np.float64 if weighted else np.int32)
    mask = frames.valid & active
    np.testing.assert_array_equal(
        dense.dense, vote(frames.centroids, frames.normals, grid, mask=mask, weights=frames.areas if weighted else None)
    )
    assert dense.max() == sparse.max() == float(dense.dense.max()) > 0
    for m in (1, 2, 3):
        for k in (None, 1, 6):
            d = dense.find_peaks(min_distance=m, num_peaks=k)
            s = sparse.find_peaks(min_distance=m, num_peaks=k)
            assert isinstance(s, SparsePeaks) and len(d) > 0
            _same(d, s)
            _same(d, find_peaks(dense.dense, grid, min_distance=m, num_peaks=k))
    # exclusions: the top peaks, one cube, and random cubes; with a threshold
    top = dense.find_peaks(min_distance=2, num_peaks=3).cells
    for ex in (top, top[0], rng.integers(0, shape, (20, 3)), np.zeros((0, 3), np.int64), []):
        for thr in (None, 1.5, 4):
            _same(
                dense.find_peaks(min_distance=2, num_peaks=6, exclude=ex, threshold=thr),
                sparse.find_peaks(min_distance=2, num_peaks=6, exclude=ex, threshold=thr),
            )


def test_votes_without_any_vote():
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (8, 8, 8))
    frames = FaceFrames(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1), np.zeros(1, bool))
    for sparse in (False, True):
        v = cast_votes(frames, grid, sparse=sparse)
        assert v.max() == 0.0 and len(v.find_peaks()) == 0 and v.find_peaks().cells.shape == (0, 3)


def test_cast_votes_picks_sparse_when_the_budget_is_small(monkeypatch):
    rng = np.random.default_rng(3)
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (64, 64, 64))
    frames = _frames(rng, 300, grid.shape, grid)
    need = grid.nbytes(4)
    assert dense_fits(grid, budget=need) and not dense_fits(grid, budget=need - 1)
    assert dense_fits(grid, True, budget=2 * need) and not dense_fits(grid, True, budget=2 * need - 1)
    assert not cast_votes(frames, grid).is_sparse  # the machine's budget
    assert not cast_votes(frames, grid, budget=need).is_sparse
    assert cast_votes(frames, grid, budget=need - 1).is_sparse
    assert cast_votes(frames, grid, area_weighted=True, budget=need).is_sparse  # float64: twice the bytes
    assert cast_votes(frames, grid, sparse=True).is_sparse  # forced either way
    assert not cast_votes(frames, grid, sparse=False).is_sparse
    with pytest.raises(GridTooLargeError):
        cast_votes(frames, grid, sparse=False, budget=need - 1)
    with pytest.raises(GridTooLargeError, match="sparse accumulation"):
        cast_votes(frames, grid, budget=100)  # even sparse does not fit
    want = cast_votes(frames, grid).find_peaks(min_distance=2, num_peaks=4)
    monkeypatch.setattr(grid_mod, "memory_budget", lambda: need // 2)  # as test_sparse forces it
    v = cast_votes(frames, grid)
    assert v.is_sparse and v.sparse.budget == need // 2
    _same(v.find_peaks(min_distance=2, num_peaks=4), want)


G = VoxelGrid((0.0, 0.0, 0.0), 1.0, (6, 6, 6))
_P = np.array([[3.5, 3.5, 3.5]] * 3)
_FR = FaceFrames(_P, np.eye(3), np.ones(3), np.ones(3, bool))


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
@pytest.mark.parametrize(
    "kwargs, named",
    [
        ({"min_distance": 0}, "min_distance"),
        ({"min_distance": 1.5}, "min_distance"),
        ({"min_distance": math.nan}, "min_distance"),
        ({"min_distance": "1"}, "min_distance"),
        ({"min_distance": True}, "min_distance"),
        ({"num_peaks": -1}, "num_peaks"),
        ({"num_peaks": 1.5}, "num_peaks"),
        ({"threshold": math.nan}, "threshold"),
        ({"threshold": math.inf}, "threshold"),
        ({"threshold": "2"}, "threshold"),
        ({"exclude": [[9, 9, 9]]}, "exclude"),
        ({"exclude": [[-1, 0, 0]]}, "exclude"),
        ({"exclude": [[1.5, 1, 1]]}, "exclude"),
        ({"exclude": [[1, 2]]}, "exclude"),
        ({"exclude": [[1], [2, 3]]}, "exclude"),
    ],
)
def test_peak_argument_errors_are_one_line_naming_the_argument(sparse, kwargs, named):
    v = cast_votes(_FR, G, sparse=sparse)
    with pytest.raises(ValueError, match=named) as info:
        v.find_peaks(**kwargs)
    assert _one_line(info.value)


@pytest.mark.parametrize(
    "call, named",
    [
        (lambda: cast_votes(_FR, G, sparse="yes"), "sparse"),
        (lambda: cast_votes(_FR, G, active=np.ones(2, bool)), "active"),
        (lambda: cast_votes(_FR, None), "grid"),
        (lambda: Votes(G, np.zeros((2, 2, 2))), "shape"),
        (lambda: Votes(G, np.zeros((6, 6, 6), complex)), "votes"),
        (lambda: Votes(None, np.zeros((6, 6, 6))), "grid"),
    ],
)
def test_cast_votes_and_votes_argument_errors_are_one_line(call, named):
    with pytest.raises(ValueError, match=named) as info:
        call()
    assert _one_line(info.value)


def test_num_peaks_0_finds_none_and_every_form_of_exclude_is_taken():
    for sparse in (False, True):
        v = cast_votes(_FR, G, sparse=sparse)
        assert v.find_peaks(min_distance=1).cells.tolist() == [[3, 3, 3]]
        assert len(v.find_peaks(num_peaks=0)) == 0
        for ex in ([3, 3, 3], [[3.0, 3.0, 3.0]], np.array([[3, 3, 3]], np.int32)):
            assert len(v.find_peaks(exclude=ex)) == 0


# == the shared helper against a brute-force reference ====================================
def _brute(values, m, num_peaks, thr, exclude):
    """Candidates, ranking and greedy suppression written out cell by cell."""
    shape = values.shape
    ex = {tuple(c) for c in np.asarray(exclude, np.int64).reshape(-1, len(shape)).tolist()}
    cand = []
    for idx in np.ndindex(shape):
        box = tuple(slice(max(0, i - m), i + m + 1) for i in idx)
        v = values[idx]
        if v == values[box].max() and v >= thr and v > 0 and idx not in ex:
            cand.append((-v, np.ravel_multi_index(idx, shape), idx))
    cand.sort()
    kept = []
    for _, flat, idx in cand:
        if num_peaks is not None and len(kept) >= num_peaks:
            break
        if all(max(abs(a - b) for a, b in zip(idx, k)) > m for _, k in kept):
            kept.append((flat, idx))
    return [f for f, _ in kept]


@pytest.mark.parametrize("shape", [(1,), (57,), (9, 13), (1, 7), (7, 6, 5), (4, 1, 9)])
def test_rank_and_suppress_matches_brute_force(shape):
    rng = np.random.default_rng(len(shape) * 100 + sum(shape))
    for trial in range(12):
        values = rng.integers(-1, 5, shape)  # small ints: plateaus and ties
        if trial % 2:
            values = values.astype(np.float64) * 0.5
        for m in (1, 2, 3):
            for k in (None, 0, 1, 3):
                for thr in (None, 0.0, 1.5):
                    ex = rng.integers(0, shape, (int(rng.integers(0, 3)), len(shape)))
                    flat, vals = rank_and_suppress(values, min_distance=m, num_peaks=k, threshold=thr, exclude=ex)
                    want = _brute(values, m, k, 2.0 if thr is None else thr, ex)
                    assert flat.tolist() == want
                    np.testing.assert_array_equal(vals, values.reshape(-1)[want])
                    assert vals.dtype == values.dtype and flat.dtype == np.int64


def test_rank_and_suppress_with_its_own_neighbourhood():
    """A ring of n cells (cell 0 next to cell n-1): precomputed local maxima and a callable
    suppression rule, against the brute force on the ring."""
    rng = np.random.default_rng(11)
    n, m = 40, 2
    for _ in range(20):
        v = rng.integers(0, 6, n).astype(np.float64)
        around = (np.arange(n)[:, None] + np.arange(-m, m + 1)[None, :]) % n
        local_max = v[around].max(axis=1)

        def ring_near(kept, i):
            d = np.abs(kept - i)
            return bool(np.any(np.minimum(d, n - d) <= m))

        flat, _ = rank_and_suppress(v, min_distance=None, threshold=0.0, local_max=local_max, near=ring_near)
        cand = sorted((-v[i], i) for i in range(n) if v[i] == local_max[i] and v[i] > 0)
        want: list[int] = []
        for _, i in cand:
            if not want or not ring_near(np.asarray(want), i):
                want.append(i)
        assert flat.tolist() == want
    with pytest.raises(ValueError, match="min_distance"):
        rank_and_suppress(v, min_distance=None)
    with pytest.raises(ValueError, match="local_max"):
        rank_and_suppress(v, local_max=v[:-1], near=ring_near)


def test_suppress_chebyshev_equals_a_callable_rule_and_the_checks_are_shared():
    rng = np.random.default_rng(5)
    cells = rng.integers(0, 10, (200, 3))
    for m in (1, 2, 4):
        for k in (None, 0, 1, 5):
            a = suppress(cells, m, k)
            b = suppress(
                np.arange(len(cells)),
                m,
                k,
                near=lambda kept, i: bool(np.any(np.abs(cells[kept] - cells[i]).max(axis=1) <= m)),
            )
            assert a.tolist() == b.tolist() and a.dtype == np.int64
    assert suppress(np.zeros((0, 2), np.int64), 1).tolist() == []
    args = check_peak_args((4, 5), min_distance=2.0, threshold=1, num_peaks=np.int64(3), exclude=[1, 4])
    assert (args.min_distance, args.threshold, args.num_peaks, args.exclude.tolist()) == (2, 1.0, 3, [[1, 4]])
    assert check_peak_args((4,)).threshold == 2.0 and check_peak_args((4,), default_threshold=0).threshold == 0.0

import numpy as np
import pytest

from houghcore.vote.grid import VoxelGrid
from houghcore.vote.peaks import find_peaks


def _grid(shape):
    return VoxelGrid((0.0, 0.0, 0.0), 1.0, shape)


def test_ranked_by_votes_with_suppression():
    v = np.zeros((10, 10, 10), np.int32)
    v[2, 2, 2], v[2, 3, 2] = 50, 40  # 40 is a neighbour: suppressed
    v[7, 7, 7] = 30
    v[5, 1, 8] = 45
    p = find_peaks(v, _grid(v.shape), min_distance=1)
    assert p.cells.tolist() == [[2, 2, 2], [5, 1, 8], [7, 7, 7]]
    assert p.votes.tolist() == [50, 45, 30]
    assert np.allclose(p.centers[0], [2.5, 2.5, 2.5])


def test_plateau_gives_one_peak_and_ties_break_by_index():
    v = np.zeros((6, 6, 6), np.int32)
    v[1:3, 1:3, 1:3] = 9  # a plateau of 8 equal cubes
    v[4, 4, 4] = 9  # same votes elsewhere
    p = find_peaks(v, _grid(v.shape), min_distance=1)
    assert len(p) == 2
    assert p.cells.tolist() == [[1, 1, 1], [4, 4, 4]]


def test_min_distance_num_peaks_threshold_exclude():
    v = np.zeros((12, 12, 12), np.int32)
    v[2, 2, 2], v[4, 2, 2], v[9, 9, 9] = 10, 8, 3
    g = _grid(v.shape)
    assert len(find_peaks(v, g, min_distance=1)) == 3
    assert find_peaks(v, g, min_distance=2).cells.tolist() == [[2, 2, 2], [9, 9, 9]]
    assert len(find_peaks(v, g, min_distance=1, num_peaks=1)) == 1
    assert find_peaks(v, g, min_distance=1, threshold=5).votes.tolist() == [10, 8]
    assert find_peaks(v, g, min_distance=1, exclude=[[2, 2, 2]]).cells[0].tolist() == [4, 2, 2]


def test_shape_mismatch_raises():
    with pytest.raises(ValueError, match="shape"):
        find_peaks(np.zeros((2, 2, 2)), _grid((3, 3, 3)))


def test_the_first_peaks_are_those_of_the_maximum_filter():
    """Asked for at most ``num_peaks``, the peaks come from testing only the ranked cells the
    suppression reads (:func:`houghcore.vote.peaks._first_peaks`): on random 3-D votes, ties and
    plateaus, exclusions and thresholds, the same cells and votes as
    the rule's maximum filter of the whole array gives."""
    from scipy import ndimage

    from houghcore.vote.peaks import check_peak_args, rank_and_suppress

    rng = np.random.default_rng(7)
    for _ in range(150):
        shape = tuple(int(s) for s in rng.integers(2, 12, size=3))
        votes = rng.poisson(rng.uniform(0.2, 3.0), size=shape).astype(rng.choice([np.float64, np.int64]))
        d, k = int(rng.integers(1, 4)), int(rng.integers(0, 12))
        exclude = np.stack([rng.integers(0, s, size=3) for s in shape], axis=1) if rng.random() < 0.4 else None
        threshold = None if rng.random() < 0.5 else float(rng.integers(0, 4))
        args = check_peak_args(shape, min_distance=d, threshold=threshold, num_peaks=k, exclude=exclude)
        whole = ndimage.maximum_filter(votes, size=2 * args.min_distance + 1, mode="constant", cval=-np.inf)
        kw = {"min_distance": d, "num_peaks": k, "exclude": exclude, "threshold": threshold}
        flat, vals = rank_and_suppress(votes, **kw)
        want_flat, want_vals = rank_and_suppress(votes, local_max=whole, **kw)
        assert np.array_equal(flat, want_flat) and np.array_equal(vals, want_vals)
        assert vals.dtype == want_vals.dtype

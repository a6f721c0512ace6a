"""The voting kernel against brute force, and its invariances, determinism and errors."""

import numba
import numpy as np
import pytest

from houghcore.vote import dense as accumulator
from houghcore.vote.dense import count_traversed, line_point_distance, lines_through_cell, vote
from houghcore.vote.grid import GridTooLargeError, VoxelGrid

EPS = 1e-6  # cube units


def _unit(d):
    return d / np.linalg.norm(d, axis=1)[:, None]


def _clip_lengths(q, u, lo, hi, *, open_box):
    """Length of each line (n) inside each box (m): (n, m). ``open_box`` excludes faces."""
    q, u = q[:, None, :], u[:, None, :]
    moving = u != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - q) / u, (hi - q) / u
    t_lo = np.where(moving, np.minimum(t0, t1), -np.inf).max(-1)
    t_hi = np.where(moving, np.maximum(t0, t1), np.inf).min(-1)
    still = (q > lo) & (q < hi) if open_box else (q >= lo) & (q <= hi)
    inside = np.where(moving, True, still).all(-1)
    return np.where(inside & (t_hi >= t_lo), t_hi - t_lo, -1.0)


def brute_force(points, directions, grid):
    """(must, may): (n, cells) bool. ``must``: the line runs more than EPS inside the open
    cube; ``may``: the line meets the cube grown by EPS (closed)."""
    q, u = grid.to_local(points), _unit(directions)
    cells = np.indices(grid.shape).reshape(3, -1).T.astype(np.float64)
    must = _clip_lengths(q, u, cells, cells + 1, open_box=True) > EPS
    may = _clip_lengths(q, u, cells - EPS, cells + 1 + EPS, open_box=False) >= 0
    return must, may


def per_line_votes(points, directions, grid):
    return np.array([vote(points[i : i + 1], directions[i : i + 1], grid).ravel() for i in range(len(points))])


def tricky_lines(grid, n, rng):
    """Random lines, many of them on grid planes, edges and vertices (exactly: the grid
    and the offsets are dyadic), axis-parallel, missing the grid or anchored far outside."""
    lo, hi = grid.bounds
    s = grid.cell_size
    p = lo + (hi - lo) * rng.uniform(-0.5, 1.5, (n, 3))
    d = rng.normal(size=(n, 3))
    k = rng.integers(-1, max(grid.shape) + 2, (n, 3))
    on_grid = lo + s * (k + rng.choice([0.0, 0.0, 0.25, 0.5], (n, 3)))
    p[: n // 2] = on_grid[: n // 2]
    m = n // 12
    d[0 * m : 1 * m, 1:] = 0  # along x
    d[1 * m : 2 * m, [0, 2]] = 0  # along y
    d[2 * m : 3 * m, :2] = 0  # along z
    d[3 * m : 4 * m, 0] = 0  # in a plane x = const
    d[4 * m : 5 * m] = rng.choice([-1.0, 1.0], (m, 3))  # diagonals through grid vertices
    d[5 * m : 6 * m] = rng.choice([-2.0, -1.0, 0.0, 1.0, 2.0], (m, 3))
    d[5 * m : 6 * m, 2] = 3.0
    p[6 * m : 7 * m] -= 1e3 * s * _unit(d[6 * m : 7 * m])  # anchor far out along the line
    return p, d


def small_grid(seed):
    rng = np.random.default_rng(seed)
    shape = (7, 5, 6) if seed % 2 == 0 else tuple(int(v) for v in rng.integers(1, 9, 3))
    s = float(rng.choice([0.375, 1.25, 0.0625, 3.0]))
    return VoxelGrid(tuple(rng.integers(-40, 40, 3) * 0.125), s, shape), rng


@pytest.mark.parametrize("seed", range(5))
def test_vote_matches_brute_force(seed):
    grid, rng = small_grid(seed)
    p, d = tricky_lines(grid, 360, rng)
    must, may = brute_force(p, d, grid)
    got = per_line_votes(p, d, grid)
    assert got.max() <= 1  # at most once per line and cube
    assert not (must & (got == 0)).any(), "a line misses a cube it runs through"
    assert not ((got > 0) & ~may).any(), "a line votes in a cube it does not reach"
    assert must.any(axis=1).sum() > len(p) // 8  # many lines do cross the grid
    total = vote(p, d, grid)
    assert total.dtype == np.int32 and total.shape == grid.shape
    np.testing.assert_array_equal(total.ravel(), got.sum(axis=0))
    assert count_traversed(p, d, grid) == got.sum()


def test_generic_lines_count_exactly_the_cubes_they_cross():
    grid, rng = small_grid(0)
    lo, hi = grid.bounds
    p = lo + (hi - lo) * rng.uniform(0, 1, (300, 3))
    d = rng.normal(size=(300, 3))
    must, may = brute_force(p, d, grid)
    assert (must == may).all()  # no touching cases in general position
    np.testing.assert_array_equal(per_line_votes(p, d, grid), must)


@pytest.fixture
def restore_threads():
    n = numba.get_num_threads()
    yield
    numba.set_num_threads(n)


def test_same_votes_for_any_threads_and_slabs(restore_threads, monkeypatch):
    grid = VoxelGrid((-1.0, 0.5, 2.0), 0.25, (37, 23, 16))
    p, d = tricky_lines(grid, 6000, np.random.default_rng(7))  # above PARALLEL_MIN_LINES
    w = np.random.default_rng(8).uniform(0.1, 3.0, len(p))
    ref, ref_w = vote(p, d, grid), vote(p, d, grid, weights=w)
    numba.set_num_threads(1)
    for slabs in (1, 5, 100):  # 1, 5 and 37 slabs
        monkeypatch.setattr(accumulator, "SLABS_PER_THREAD", slabs)
        np.testing.assert_array_equal(vote(p, d, grid), ref)
        np.testing.assert_array_equal(vote(p, d, grid, weights=w), ref_w)  # bit for bit
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    np.testing.assert_array_equal(vote(p, d, grid), ref)
    np.testing.assert_array_equal(vote(p, d, grid, weights=w), ref_w)


def test_weights_and_mask():
    grid, rng = small_grid(2)
    p, d = tricky_lines(grid, 200, rng)
    w = rng.uniform(-1.0, 2.0, len(p))
    ind = per_line_votes(p, d, grid)
    weighted = vote(p, d, grid, weights=w)
    assert weighted.dtype == np.float64
    np.testing.assert_allclose(weighted.ravel(), w @ ind, rtol=1e-12, atol=1e-12)
    mask = rng.random(len(p)) < 0.4
    np.testing.assert_array_equal(vote(p, d, grid, mask=mask).ravel(), ind[mask].sum(axis=0))
    np.testing.assert_allclose(
        vote(p, d, grid, weights=w, mask=mask).ravel(), w[mask] @ ind[mask], rtol=1e-12, atol=1e-12
    )
    # lines that are masked out are not validated
    p_bad, d_bad = p.copy(), d.copy()
    p_bad[~mask] = np.nan
    d_bad[~mask] = 0.0
    np.testing.assert_array_equal(vote(p_bad, d_bad, grid, mask=mask), vote(p, d, grid, mask=mask))


def test_lines_through_a_common_point_peak_there():
    grid = VoxelGrid((-2.0, -2.0, -2.0), 0.2, (20, 20, 20))
    centre = np.array([0.13, -0.07, 0.31])
    rng = np.random.default_rng(3)
    normals = _unit(rng.normal(size=(2000, 3)))
    points = centre + normals * rng.uniform(0.5, 1.5, (2000, 1))  # a sphere's faces
    votes = vote(points, normals, grid)
    cell = tuple(grid.world_to_index(centre))
    assert votes[cell] == 2000
    assert (votes < 2000).sum() == votes.size - 1


def test_translation_and_scaling_give_identical_votes():
    grid, rng = small_grid(4)
    p, d = tricky_lines(grid, 400, rng)  # dyadic: shifting and scaling are exact
    ref = vote(p, d, grid)
    shift = np.array([1e6, -2e6, 3e6])
    moved = VoxelGrid(tuple(np.asarray(grid.origin) + shift), grid.cell_size, grid.shape)
    np.testing.assert_array_equal(vote(p + shift, d, moved), ref)
    scaled = VoxelGrid(tuple(np.asarray(grid.origin) * 1000), grid.cell_size * 1000, grid.shape)
    np.testing.assert_array_equal(vote(p * 1000, d * 0.5**10, scaled), ref)
    # generic lines, inexact shift: the same cubes
    lo, hi = grid.bounds
    q = lo + (hi - lo) * rng.uniform(0, 1, (300, 3)) + rng.normal(size=(300, 3)) * 1e-3
    e = rng.normal(size=(300, 3))
    np.testing.assert_array_equal(vote(q + shift, e, moved), vote(q, e, grid))


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_lines_through_cell_agrees_with_vote():
    for seed in (0, 3):  # grid planes, edges and vertices included: the same clipping
        grid, rng = small_grid(seed)
        p, d = tricky_lines(grid, 360, rng)
        votes = per_line_votes(p, d, grid)
        mask = rng.random(len(p)) < 0.5
        for c, ijk in enumerate(np.ndindex(grid.shape)):
            np.testing.assert_array_equal(
                lines_through_cell(p, d, grid, ijk), np.flatnonzero(votes[:, c]), err_msg=f"cube {ijk}"
            )
            np.testing.assert_array_equal(
                lines_through_cell(p, d, grid, ijk, mask=mask), np.flatnonzero(votes[:, c] & mask)
            )
    # a pad of 1 gives the lines through the 3 x 3 x 3 block (general position)
    grid, rng = small_grid(0)
    lo, hi = grid.bounds
    q = lo + (hi - lo) * rng.uniform(0, 1, (300, 3))
    e = rng.normal(size=(300, 3))
    votes = per_line_votes(q, e, grid).reshape(300, *grid.shape)
    near = np.flatnonzero(votes[:, 2:5, 1:4, 2:5].any(axis=(1, 2, 3)))
    np.testing.assert_array_equal(lines_through_cell(q, e, grid, (3, 2, 3), pad=1.0), near)
    assert len(lines_through_cell(q, e, grid, (3, 2, 3), pad=0.5)) < len(near)


def test_line_point_distance():
    rng = np.random.default_rng(5)
    d = rng.normal(size=(50, 3))
    perp = np.cross(d, rng.normal(size=(50, 3)))
    perp = _unit(perp)
    dist = rng.uniform(0, 4, 50)
    q = np.array([1e3, -2.0, 0.5])
    p = q + dist[:, None] * perp + rng.normal(size=(50, 1)) * d  # off along the line
    np.testing.assert_allclose(line_point_distance(p, d, q), dist, atol=1e-9)
    with pytest.raises(ValueError, match="zero direction"):
        line_point_distance(p, np.zeros((50, 3)), q)


def test_bad_inputs_raise():
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (4, 4, 4))
    p = np.full((3, 3), 1.5)
    d = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]])
    bad = p.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite.*line 1"):
        vote(bad, d, grid)
    bad = d.copy()
    bad[2] = [0.0, np.inf, 0]
    with pytest.raises(ValueError, match="non-finite.*line 2"):
        vote(p, bad, grid)
    bad = d.copy()
    bad[1] = 0.0
    with pytest.raises(ValueError, match="zero direction.*line 1"):
        vote(p, bad, grid)
    with pytest.raises(ValueError, match="zero direction"):
        lines_through_cell(p, bad, grid, (1, 1, 1))
    with pytest.raises(ValueError, match="directions must have the shape"):
        vote(p, d[:2], grid)
    with pytest.raises(ValueError, match="points must have shape"):
        vote(p.ravel(), d.ravel(), grid)
    with pytest.raises(ValueError, match="mask"):
        vote(p, d, grid, mask=np.ones(2, bool))
    with pytest.raises(ValueError, match="weights must have shape"):
        vote(p, d, grid, weights=np.ones(4))
    with pytest.raises(ValueError, match="weights"):
        vote(p, d, grid, weights=np.array([1.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match="outside the grid"):
        lines_through_cell(p, d, grid, (4, 0, 0))
    with pytest.raises(ValueError, match="pad"):
        lines_through_cell(p, d, grid, (0, 0, 0), pad=-1)
    with pytest.raises(ValueError, match="too far from the grid"):
        vote(p * 1e300, d, VoxelGrid((0.0, 0.0, 0.0), 1e-10, (4, 4, 4)))
    with pytest.raises(GridTooLargeError):
        vote(p, d, VoxelGrid((0.0, 0.0, 0.0), 1.0, (100_000, 100_000, 100_000)))


def test_no_lines_or_lines_missing_the_grid():
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (3, 4, 5))
    empty = vote(np.zeros((0, 3)), np.zeros((0, 3)), grid)
    assert empty.shape == (3, 4, 5) and empty.dtype == np.int32 and not empty.any()
    p = np.array([[10.0, 0.5, 0.5], [0.5, -1.0, 0.5], [3.5, 3.5, 0.5]])
    d = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 1.0], [1.0, -1.0, 0.0]])  # last touches a corner
    assert vote(p[:2], d[:2], grid).sum() == 0
    assert vote(p, d, grid).sum() <= 1
    assert lines_through_cell(p[:2], d[:2], grid, (2, 0, 0)).size == 0

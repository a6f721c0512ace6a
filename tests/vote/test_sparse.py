"""Sparse accumulation (houghcore.vote.sparse): the dense peaks exactly, in bounded memory."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import houghcore.vote.grid as grid_mod
from houghcore import synthetic as synthetic
from houghcore.detectors.engine import run
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters, make_grid
from houghcore.pipeline import accumulate
from houghcore.vote.dense import vote
from houghcore.vote.grid import GridTooLargeError, VoxelGrid
from houghcore.vote.peaks import find_peaks
from houghcore.vote.sparse import SparsePeaks, find_peaks_sparse, sparse_votes

REPO = Path(__file__).resolve().parents[2]


def _same(dense, sparse):
    assert isinstance(sparse, SparsePeaks)
    np.testing.assert_array_equal(sparse.cells, dense.cells)
    np.testing.assert_array_equal(sparse.votes, dense.votes)
    np.testing.assert_array_equal(sparse.centers, dense.centers)


def _scene(rng, n, shape, centres=5, spread=1.5):
    """Lines aimed (with noise) at a few centres, from anchors in and around the grid."""
    c = rng.uniform(8, np.asarray(shape) - 8, (centres, 3))
    p = rng.uniform(-5, np.asarray(shape) + 5, (n, 3))
    d = c[rng.integers(0, centres, n)] - p + rng.normal(0, spread, (n, 3))
    return p, d


@pytest.mark.parametrize(
    "shape, block, weighted, masked",
    [
        ((64, 64, 64), 8, False, False),
        ((72, 50, 41), 4, False, True),  # blocks cut short at the far borders
        ((64, 64, 64), 8, True, True),  # area-like float weights, input-order sums
        ((33, 70, 47), 8, True, False),
    ],
)
def test_equals_dense_on_random_scenes(shape, block, weighted, masked):
    rng = np.random.default_rng(sum(shape) + block)
    grid = VoxelGrid((-1.0, 2.0, 0.5), 0.75, shape)
    p, d = _scene(rng, 2500, shape)
    p = p * 0.75 + np.asarray(grid.origin)
    w = rng.uniform(0.0, 2.0, len(p)) if weighted else None
    mask = rng.random(len(p)) < 0.8 if masked else None
    votes = vote(p, d, grid, weights=w, mask=mask)
    sv = sparse_votes(p, d, grid, weights=w, mask=mask, block=block)
    for m in (1, 2, 3):
        for k in (1, 6, 25):
            _same(find_peaks(votes, grid, min_distance=m, num_peaks=k), sv.find_peaks(min_distance=m, num_peaks=k))
    _same(find_peaks(votes, grid, min_distance=2), sv.find_peaks(min_distance=2))
    top = find_peaks(votes, grid, min_distance=2, num_peaks=3).cells
    _same(
        find_peaks(votes, grid, min_distance=2, num_peaks=6, exclude=top, threshold=3.5),
        sv.find_peaks(min_distance=2, num_peaks=6, exclude=top, threshold=3.5),
    )


def _axis_lines(cells, copies):
    """``copies`` lines along x, y and z through the centre of each cube."""
    p, d = [], []
    for c, k in zip(cells, copies):
        for axis in range(3):
            for _ in range(k):
                p.append(np.asarray(c, float) + 0.5)
                d.append(np.eye(3)[axis])
    return np.array(p), np.array(d)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("block", [4, 8])
def test_ties_plateaus_and_block_borders(block):
    """Equal peaks in different blocks rank by flat index; a plateau across a block border
    gives one peak; a peak on the grid's last cube and next to it a suppressed neighbour."""
    n = 40
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (n, n, n))
    cells = [
        (7, 3, 3),
        (8, 3, 3),  # plateau across the border of blocks 0 and 1
        (15, 16, 23),
        (24, 31, 8),  # ties with each other, each next to a border
        (39, 39, 39),
        (0, 0, 0),  # grid corners
        (16, 16, 16),
        (17, 17, 15),  # neighbours across a corner of 8 blocks
        (31, 32, 12),
        (20, 5, 33),
    ]
    copies = [5, 5, 4, 4, 3, 3, 6, 5, 2, 2]
    p, d = _axis_lines(cells, copies)
    votes = vote(p, d, grid)
    assert votes[7, 3, 3] == votes[8, 3, 3] and votes[15, 16, 23] == votes[24, 31, 8]
    for m in (1, 2, 5, 9):
        for k in (None, 1, 2, 3, 8):
            _same(
                find_peaks(votes, grid, min_distance=m, num_peaks=k),
                find_peaks_sparse(p, d, grid, min_distance=m, num_peaks=k, block=block),
            )
        _same(
            find_peaks(votes, grid, min_distance=m, exclude=[[7, 3, 3], [39, 39, 39]]),
            find_peaks_sparse(p, d, grid, min_distance=m, exclude=[[7, 3, 3], [39, 39, 39]], block=block),
        )


def test_no_lines_and_no_peaks():
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (20, 20, 20))
    empty = find_peaks_sparse(np.zeros((0, 3)), np.zeros((0, 3)), grid)
    assert len(empty) == 0 and empty.cells.shape == (0, 3)
    far = find_peaks_sparse(np.array([[100.0, 100, 100]]), np.array([[1.0, 0, 0]]), grid)
    assert len(far) == 0


def test_rejects_bad_arguments_and_too_small_a_budget():
    grid = VoxelGrid((0.0, 0.0, 0.0), 1.0, (16, 16, 16))
    p, d = np.array([[8.0, 8, 8]]), np.array([[1.0, 0.5, 0.2]])
    with pytest.raises(ValueError, match="min_distance"):
        find_peaks_sparse(p, d, grid, min_distance=0)
    with pytest.raises(ValueError, match="num_peaks"):
        find_peaks_sparse(p, d, grid, num_peaks=-1)
    assert len(find_peaks_sparse(p, d, grid, num_peaks=0)) == 0  # as find_peaks: none asked
    with pytest.raises(ValueError, match="block"):
        find_peaks_sparse(p, d, grid, block=0)
    with pytest.raises(GridTooLargeError, match="sparse accumulation of a 16x16x16 grid"):
        find_peaks_sparse(p, d, grid, budget=100)
    big = VoxelGrid((0.0, 0.0, 0.0), 1.0, (2**20, 2**20, 2**20))
    with pytest.raises(GridTooLargeError, match="GiB"):
        find_peaks_sparse(p, d, big)


def _two_spheres():
    sc = synthetic.add_noise(
        synthetic.combine(
            synthetic.icosphere((0.0, 0.0, 0.0), 1.0, 3),
            synthetic.icosphere((2.6, 0.4, 0.3), 0.7, 3),
            synthetic.box((1.2, -2.0, 0.0), (1.0, 1.0, 1.0), 2),
        ),
        0.002,
        3,
    )
    return sc, from_arrays(sc.vertices, sc.faces)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("area_weighted", [False, True])
def test_detect_on_a_grid_forced_sparse_finds_the_dense_spheres(monkeypatch, area_weighted):
    sc, mesh = _two_spheres()
    params = Parameters(resolution=160, spheres=2, area_weighted=area_weighted)
    dense = run(mesh, params)
    assert isinstance(_evidence(dense), np.ndarray)
    need = make_grid(mesh.bounds, params).nbytes(8 if area_weighted else 4)
    monkeypatch.setattr(grid_mod, "memory_budget", lambda: need // 2)  # dense no longer fits
    sparse = run(mesh, params)
    assert not isinstance(_evidence(sparse), np.ndarray)
    assert len(sparse.steps) == len(dense.steps) >= (1 if area_weighted else 2)
    for a, b in zip(dense.steps, sparse.steps):
        assert a.provenance["cell"] == b.provenance["cell"] and a.provenance["votes"] == b.provenance["votes"]
        np.testing.assert_array_equal(a.primitive.center, b.primitive.center)
        assert a.primitive.radius == b.primitive.radius
        np.testing.assert_array_equal(a.faces, b.faces)
    for f in sparse.primitives:  # each a true sphere
        assert (
            min(np.linalg.norm(np.subtract(p.center, f.center)) + abs(p.radius - f.radius) for _, p in sc.spheres())
            < 0.02
        )


def _evidence(result):
    """The votes the sphere detector cast last at its (one) scale."""
    return result.state.memory["sphere"]["votes"][0][1]


def test_default_detect_stays_dense():
    _, mesh = _two_spheres()
    params = Parameters(resolution=48)
    res = run(mesh, params)
    grid = make_grid(mesh.bounds, params)
    assert res.grid == grid
    ctx = res.state.context
    np.testing.assert_array_equal(_evidence(res), accumulate(ctx.frames, grid, active=res.state.active))


@pytest.mark.slow  # a 1024-cube grid in a subprocess
def test_detect_at_1024_cubes_per_axis_in_bounded_memory(tmp_path):
    """A fresh process: detect at resolution 1024 under a 1 GiB budget, where the dense int32
    grid alone would need 4 GiB; the detection adds less than that budget to the resident
    memory of the process (Python, numba and the mesh already loaded)."""
    sc = synthetic.add_noise(
        synthetic.combine(*[synthetic.icosphere((3.0 * i, 3.0 * i, 3.0 * i), 1.0, 4) for i in range(3)]), 0.001, 5
    )
    np.savez(tmp_path / "mesh.npz", vertices=sc.vertices, faces=sc.faces)
    code = textwrap.dedent(f"""
        import json, resource, sys
        sys.path.insert(0, {str(REPO)!r})
        import numpy as np
        import houghcore.vote.grid as grid_mod
        from houghcore.io.load import from_arrays
        from houghcore.detectors.engine import run
        from houghcore.parameters import Parameters
        grid_mod.memory_budget = lambda: 2**30
        d = np.load({str(tmp_path / "mesh.npz")!r})
        mesh = from_arrays(d["vertices"], d["faces"])
        from houghcore import synthetic
        tiny = synthetic.icosphere((0, 0, 0), 1.0, 1)                      # compiles every kernel first
        run(from_arrays(tiny.vertices, tiny.faces), Parameters(resolution=1024, spheres=1))
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # Python, compiled numba, the mesh
        res = run(mesh, Parameters(resolution=1024, spheres=1))
        votes = res.state.memory["sphere"]["votes"][0][1]
        print(json.dumps(dict(shape=res.grid.shape, sparse=not isinstance(votes, np.ndarray),
                              centres=[list(map(float, p.center)) for p in res.primitives],
                              base=base, maxrss=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert max(r["shape"]) == 1024 and r["sparse"]
    dense_bytes = int(np.prod(r["shape"])) * 4
    assert dense_bytes > 2**31  # the dense grid: more than 2 GiB
    assert r["maxrss"] - r["base"] < 2**30  # the detection stays within its 1 GiB budget
    assert len(r["centres"]) == 1  # one sphere asked for: one cast
    assert min(np.linalg.norm(np.subtract(r["centres"][0], p.center)) for _, p in sc.spheres()) < 0.01

import numpy as np
import pytest

from houghcore.vote.grid import GridTooLargeError, VoxelGrid


def test_from_resolution_uses_longest_edge_and_ceil_shape():
    bounds = np.array([[1.0, 2.0, 3.0], [5.0, 3.0, 3.5]])  # extents 4, 1, 0.5
    g = VoxelGrid.from_resolution(bounds, 8)
    assert g.cell_size == pytest.approx(0.5)
    assert g.shape == (8, 2, 1)
    assert g.origin == (1.0, 2.0, 3.0)


def test_from_cell_size_shape_and_explicit_origin_shape():
    bounds = np.array([[0.0, 0.0, 0.0], [1.0, 0.25, 0.0]])  # flat in z: at least 1 cube
    g = VoxelGrid.from_cell_size(bounds, 0.3)
    assert g.shape == (4, 1, 1)
    g2 = VoxelGrid.from_cell_size(bounds, 0.3, origin=(-1, -1, -1), shape=(2, 3, 4))
    assert g2.origin == (-1.0, -1.0, -1.0) and g2.shape == (2, 3, 4)


def test_world_index_round_trip_and_cell_centres():
    g = VoxelGrid((10.0, -5.0, 2.0), 0.25, (4, 4, 4))
    ijk = np.array([[0, 0, 0], [3, 1, 2]])
    centres = g.cell_center(ijk)
    assert np.array_equal(g.world_to_index(centres), ijk)
    assert np.allclose(centres[1], [10 + 0.875, -5 + 0.375, 2 + 0.625])
    assert np.allclose(g.bounds, [[10, -5, 2], [11, -4, 3]])


@pytest.mark.parametrize(
    "bad",
    [
        dict(cell_size=0),
        dict(cell_size=-1),
        dict(cell_size=float("nan")),
        dict(shape=(0, 1, 1)),
        dict(origin=(0, float("inf"), 0)),
    ],
)
def test_invalid_grids_raise(bad):
    kw = dict(origin=(0, 0, 0), cell_size=1.0, shape=(1, 1, 1)) | bad
    with pytest.raises(ValueError):
        VoxelGrid(**kw)


def test_memory_guard_names_what_fits():
    g = VoxelGrid((0, 0, 0), 1.0, (2000, 2000, 2000))
    with pytest.raises(GridTooLargeError, match=r"2000x2000x2000.*GiB.*fit"):
        g.check_memory(4, budget=2**30)
    VoxelGrid((0, 0, 0), 1.0, (100, 100, 100)).check_memory(4, budget=2**30)

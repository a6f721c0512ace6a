import numpy as np
import pytest

from houghcore.primitives import Sphere
from houghcore.substitute import substitute


def test_removes_faces_drops_unused_vertices_keeps_order():
    v = np.arange(18, dtype=float).reshape(6, 3)
    f = np.array([[0, 1, 2], [2, 3, 4], [3, 4, 5], [0, 2, 4]])
    out = substitute(v, f, [Sphere([0, 0, 0], 1.0, faces=[1, 2])])
    assert out.kept_faces.tolist() == [0, 3]
    assert out.kept_vertices.tolist() == [0, 1, 2, 4]          # 3 and 5 are no longer used
    assert np.array_equal(out.vertices, v[[0, 1, 2, 4]])
    assert out.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.array_equal(out.vertices[out.faces], v[f[[0, 3]]])   # same triangles


def test_no_primitives_is_identity_and_out_of_range_raises():
    v = np.zeros((3, 3))
    f = np.array([[0, 1, 2]])
    out = substitute(v, f, [])
    assert np.array_equal(out.faces, f) and np.array_equal(out.vertices, v)
    with pytest.raises(ValueError, match="face 5"):
        substitute(v, f, [Sphere([0, 0, 0], 1.0, faces=[5])])

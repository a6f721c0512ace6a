import numpy as np
import pytest

from houghcore.kinds import Sphere
from houghcore.model.substitute import substitute


def test_removes_faces_drops_unused_vertices_keeps_order():
    v = np.arange(18, dtype=float).reshape(6, 3)
    f = np.array([[0, 1, 2], [2, 3, 4], [3, 4, 5], [0, 2, 4]])
    out = substitute(v, f, [Sphere([0, 0, 0], 1.0, faces=[1, 2])])
    assert out.kept_faces.tolist() == [0, 3]
    assert out.kept_vertices.tolist() == [0, 1, 2, 4]  # 3 and 5 are no longer used
    assert np.array_equal(out.vertices, v[[0, 1, 2, 4]])
    assert out.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.array_equal(out.vertices[out.faces], v[f[[0, 3]]])  # same triangles


def test_no_primitives_is_identity_and_out_of_range_raises():
    v = np.zeros((3, 3))
    f = np.array([[0, 1, 2]])
    out = substitute(v, f, [])
    assert np.array_equal(out.faces, f) and np.array_equal(out.vertices, v)
    with pytest.raises(ValueError, match="face 5"):
        substitute(v, f, [Sphere([0, 0, 0], 1.0, faces=[5])])


def test_corner_attributes_follow_the_kept_faces():
    v = np.arange(18, dtype=float).reshape(6, 3)
    f = np.array([[0, 1, 2], [2, 3, 4], [3, 4, 5], [0, 2, 4]])
    uv = np.arange(10, dtype=float).reshape(5, 2)
    ft = np.array([[4, 3, 2], [1, 1, 1], [0, 0, 0], [2, -1, 4]])  # -1: a corner without one
    vn = np.eye(3)
    fn = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [0, 0, 0]])
    out = substitute(
        v,
        f,
        [Sphere([0, 0, 0], 1.0, faces=[1, 2])],
        texcoords=uv,
        face_texcoords=ft,
        file_normals=vn,
        face_file_normals=fn,
    )
    # texcoords 2, 3, 4 are used by the kept faces 0 and 3: kept in input order, renumbered 0, 1, 2
    np.testing.assert_array_equal(out.texcoords, uv[[2, 3, 4]])
    np.testing.assert_array_equal(out.face_texcoords, [[2, 1, 0], [0, -1, 2]])
    np.testing.assert_array_equal(out.file_normals, vn[[0]])
    np.testing.assert_array_equal(out.face_file_normals, [[0, 0, 0], [0, 0, 0]])
    # every kept corner still sees the value it had
    kept = ft[out.kept_faces]
    np.testing.assert_array_equal(np.where(kept >= 0, 1, 0), np.where(out.face_texcoords >= 0, 1, 0))
    np.testing.assert_array_equal(out.texcoords[out.face_texcoords[kept >= 0]], uv[kept[kept >= 0]])
    plain = substitute(v, f, [])
    assert plain.texcoords is plain.face_texcoords is plain.file_normals is plain.face_file_normals is None


def test_corner_attributes_are_validated():
    v, f = np.zeros((3, 3)), np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="texcoords and face_texcoords must be given together"):
        substitute(v, f, texcoords=np.zeros((1, 2)))
    with pytest.raises(ValueError, match="face_file_normals must have the shape of faces"):
        substitute(v, f, file_normals=np.zeros((1, 3)), face_file_normals=[[0, 0]])
    with pytest.raises(ValueError, match=r"face_texcoords must lie in -1\.\.0"):
        substitute(v, f, texcoords=np.zeros((1, 2)), face_texcoords=[[0, 1, 0]])

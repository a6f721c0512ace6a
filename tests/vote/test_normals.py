import numpy as np

from houghcore.vote.normals import face_frames, paper_normals


def test_paper_normals_equal_twice_the_area_vector():
    rng = np.random.default_rng(0)
    v = rng.normal(size=(30, 3))
    f = rng.integers(0, 30, size=(40, 3))
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    n = paper_normals(v, f)
    ref = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert np.allclose(n, ref, atol=1e-12)


def test_unit_normals_centroids_areas_and_orientation():
    v = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0, 3]], float)
    f = np.array([[0, 1, 2], [0, 3, 1]])
    fr = face_frames(v, f)
    assert np.allclose(fr.normals, [[0, 0, 1], [0, 1, 0]])
    assert np.allclose(fr.centroids[0], [2 / 3, 2 / 3, 0])
    assert np.allclose(fr.areas, [2.0, 3.0])
    assert fr.valid.all() and fr.n_degenerate == 0


def test_zero_area_faces_do_not_vote_but_thin_faces_do():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1e-4, 0], [0, 0, 0]], float)
    f = np.array(
        [
            [0, 1, 2],  # collinear
            [0, 1, 4],  # repeated position
            [0, 0, 1],  # repeated index
            [0, 1, 3],
        ]
    )  # thin (1e-4 aspect) but real
    fr = face_frames(v, f)
    assert fr.valid.tolist() == [False, False, False, True]
    assert fr.n_degenerate == 3
    assert np.allclose(fr.normals[:3], 0) and np.allclose(fr.normals[3], [0, 0, 1])


def test_frames_are_translation_invariant_far_from_origin():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(20, 3))
    f = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    a, b = face_frames(v, f), face_frames(v + 1e6, f)
    assert np.allclose(a.normals, b.normals, atol=1e-6)
    assert np.allclose(a.centroids + 1e6, b.centroids)

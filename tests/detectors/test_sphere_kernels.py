"""The sphere step's compiled kernels against the numpy expressions they replace."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from houghcore import synthetic as S
from houghcore.detectors import _sphere_kernels as K
from houghcore.vote.dense import line_point_distance
from houghcore.vote.normals import face_frames

RTOL = 1e-13  # the kernels follow numpy's summation order; allow a few ulps anyway


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(7)
    scene = S.add_noise(
        S.combine(S.icosphere((1e3, -2e3, 5e2), 3.0, 3), S.box((1e3 + 6, -2e3, 5e2), (2, 2, 2), 2)), 0.05, rng=1
    )
    fr = face_frames(scene.vertices, scene.faces)
    return scene, fr, rng


def test_line_and_point_distances(data):
    scene, fr, rng = data
    q = np.array([1e3 + 0.1, -2e3, 5e2 - 0.2])
    mask = rng.random(len(fr.normals)) < 0.7
    got = K.line_distances(fr.centroids, fr.normals, q, mask)
    np.testing.assert_allclose(got[mask], line_point_distance(fr.centroids[mask], fr.normals[mask], q), rtol=RTOL)
    assert np.isinf(got[~mask]).all()
    idx = np.flatnonzero(mask)
    np.testing.assert_allclose(K.distances(scene.vertices, q), np.linalg.norm(scene.vertices - q, axis=1), rtol=RTOL)
    np.testing.assert_allclose(
        K.distances(fr.centroids, q, idx), np.linalg.norm(fr.centroids[idx] - q, axis=1), rtol=RTOL
    )


def test_radial_cosines(data):
    _, fr, _ = data
    q = np.array([1e3, -2e3, 5e2])
    radial = fr.centroids - q
    want = np.einsum("ij,ij->i", fr.normals, radial) / np.linalg.norm(radial, axis=1)
    np.testing.assert_allclose(K.radial_cosines(fr.centroids, fr.normals, q), want, rtol=RTOL, atol=1e-15)


def test_ring_cosines_average_the_normals_of_every_face_sharing_a_vertex(data):
    scene, fr, rng = data
    q = np.array([1e3, -2e3, 5e2])
    faces = scene.faces
    idx = np.sort(rng.choice(len(faces), len(faces) // 2, replace=False))
    used = np.unique(faces[idx])
    remap = np.full(len(scene.vertices), -1)
    remap[used] = np.arange(len(used))
    local = remap[faces[idx]]
    raw = K.radial_cosines(fr.centroids, fr.normals, q, idx)
    signed, unsigned = K.ring_cosines(local, len(used), fr.centroids, fr.normals, fr.areas, idx, q, raw)
    # brute force: for each face, the faces (of idx) sharing a vertex, counted once per shared vertex
    shared = (local[:, None, :, None] == local[None, :, None, :]).any(axis=3).sum(axis=2)  # (n, n) vertices shared
    radial = fr.centroids[idx] - q
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    for turn, got in ((np.ones(len(idx)), signed), (np.where(raw >= 0, 1.0, -1.0), unsigned)):
        wn = fr.normals[idx] * (fr.areas[idx] * turn)[:, None]
        avg = shared @ wn
        avg /= np.linalg.norm(avg, axis=1, keepdims=True)
        want = np.einsum("ij,ij->i", avg, radial)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    on_ball = scene.labels[idx] == 0  # turned away from q: outward on the sphere
    assert (unsigned[on_ball] > 0.9).all() and (unsigned[on_ball] >= np.abs(raw[on_ball]) - 0.05).mean() > 0.9


def test_on_sphere_and_big_patches(data):
    scene, fr, rng = data
    faces = scene.faces
    res = rng.normal(scale=0.1, size=len(scene.vertices))
    cos = rng.uniform(-1, 1, len(faces))
    valid = rng.random(len(faces)) < 0.95
    allowed = rng.random(len(faces)) < 0.9
    for sign in (-1, 0, 1):
        aligned = (sign * cos >= 0.5) if sign else (np.abs(cos) >= 0.5)
        want = np.all(np.abs(res[faces]) <= 0.12, axis=1) & allowed & (aligned | ~valid)
        got = K.on_sphere(res, faces, valid, cos, tolerance=0.12, cmin=0.5, sign=sign, allowed=allowed)
        np.testing.assert_array_equal(got, want)
    idx = np.flatnonzero(want)
    m, n = len(idx), len(scene.vertices)
    graph = coo_matrix((np.ones(3 * m), (np.repeat(np.arange(m), 3), m + faces[idx].ravel())), shape=(m + n,) * 2)
    labels = connected_components(graph, directed=False)[1][:m]
    sizes = np.bincount(labels)
    np.testing.assert_array_equal(K.big_patches(faces, idx, n, 0.2), sizes[labels] >= max(0.2 * sizes.max(), 1))


def test_used_vertices_and_line_system(data):
    scene, fr, rng = data
    idx = np.sort(rng.choice(len(scene.faces), 50, replace=False))
    np.testing.assert_array_equal(K.used_vertices(scene.faces, len(scene.vertices), idx), np.unique(scene.faces[idx]))
    np.testing.assert_array_equal(K.used_vertices(scene.faces, len(scene.vertices)), np.unique(scene.faces))
    p, d, w, c = fr.centroids, fr.normals, rng.random(len(fr.normals)), fr.centroids[0] + 0.5
    P = np.eye(3)[None] - d[:, :, None] * d[:, None, :]
    A, b = K.line_system(p, d, c, w)
    np.testing.assert_allclose(A, np.einsum("n,nij->ij", w, P), rtol=1e-11)
    np.testing.assert_allclose(b, np.einsum("n,nij,nj->i", w, P, p - c), rtol=1e-9, atol=1e-9 * np.abs(b).max())


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_gauss_newton_terms_and_neighbour_ratios(data):
    scene, fr, rng = data
    q, c, r, fs = scene.vertices, np.array([1e3, -2e3, 5e2]), 3.0, 0.03
    J, JW, res = K.gauss_newton_terms(q, c, r, fs)
    diff = q - c
    dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    want_res = dist - r
    w = 1.0 / np.sqrt(1.0 + (want_res / fs) ** 2)
    np.testing.assert_allclose(res, want_res, rtol=RTOL, atol=1e-13)
    np.testing.assert_allclose(J[:, :3], -diff / dist[:, None], rtol=RTOL)
    assert (J[:, 3] == -1).all()
    np.testing.assert_allclose(JW, J * w[:, None], rtol=RTOL)
    n = fr.normals[:200]
    j = rng.integers(0, 200, size=(200, 5))
    dd = rng.random((200, 5)) + 0.1
    np.testing.assert_allclose(
        K.neighbour_ratios(n, j, dd, 2.0),
        2.0 * np.linalg.norm(n[:, None, :] - n[j[:, 1:]], axis=2) / np.maximum(dd[:, 1:], 1e-300),
        rtol=RTOL,
    )

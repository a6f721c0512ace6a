"""Sphere detection with default parameters on synthetic meshes of every kind of difficulty.

Each case recovers centre and radius within 1 % of r (3 % with noise) and the sphere's faces
(recall >= 0.9, precision >= 0.98 on clean meshes) through the one engine (``houghcore.detectors.engine.run``).
"""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors._common.sphere_fit import fit_sphere_points
from houghcore.detectors.engine import run
from houghcore.detectors.radius import nearest_point_to_lines, radius_curve
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters


def _detect(scene, k):
    """The paper's path: spheres at one cube size (resolution 48). The budget (5 % of the
    diagonal) is wider than these scenes' noise, so it is the sphere step that is tested."""
    return run(from_arrays(scene.vertices, scene.faces), Parameters(spheres=k, resolution=48, max_error=0.05))


def _check(scene, det, *, rel=0.01, recall=0.9, precision=0.98):
    truths = scene.spheres()
    found = list(det.primitives)
    assert len(found) >= len(truths), f"found {len(found)} spheres, expected {len(truths)}"
    for part, p in truths:
        s = min(found, key=lambda f: np.linalg.norm(f.center - p.center) + abs(f.radius - p.radius))
        assert np.linalg.norm(s.center - p.center) <= rel * p.radius, (s.center, p.center)
        assert abs(s.radius - p.radius) <= rel * p.radius, (s.radius, p.radius)
        truth = set(scene.faces_of(part).tolist())
        got = set(s.faces.tolist())
        tp = len(truth & got)
        assert tp / len(truth) >= recall, f"recall {tp / len(truth):.3f}"
        assert tp / len(got) >= precision, f"precision {tp / len(got):.3f}"


CLEAN = {
    "icosphere": lambda: S.combine(S.icosphere((0.3, -0.2, 0.1), 1.0, 3)),
    "uv-sphere-thin-poles": lambda: S.combine(S.uv_sphere((0, 0, 0), 2.0, (32, 96))),
    "dome-on-box": lambda: S.combine(S.sphere_cap((0, 0, 0.5), 1.0, 4, min_z=0.05), S.box((0, 0, 0), (3, 3, 1), 3)),
    "quarter-sphere": lambda: S.combine(S.sphere_cap((0, 0, 0), 1.0, 4, min_z=0.5, axis=(1, 1, 0))),
    "sphere-among-boxes": lambda: S.combine(
        S.box((-1.6, 0, 0), (1, 2, 1), 3),
        S.icosphere((0, 0, 0), 0.5, 3),
        S.box((1.3, 0.2, 0), (1, 1, 3), 3),
        S.cylinder((0, 1.8, 0), 0.4, 2.0, 48),
    ),
    "small-sphere-big-scene": lambda: S.combine(S.box((0, 0, 0), (20, 20, 1), 3), S.icosphere((3, 4, 1.5), 0.4, 3)),
}


@pytest.mark.parametrize("name", sorted(CLEAN))
def test_clean_scenes(name):
    scene = CLEAN[name]()
    _check(scene, _detect(scene, len(scene.spheres())))


def test_vertex_noise():
    scene = S.add_noise(S.combine(S.icosphere((0, 0, 0), 1.0, 4), S.box((2.2, 0, 0), (1.5, 1.5, 1.5), 3)), 0.01, rng=1)
    _check(scene, _detect(scene, 1), rel=0.03, recall=0.9, precision=0.95)


def test_far_from_origin_in_millimetres():
    scene = S.transform(CLEAN["sphere-among-boxes"](), scale=1000.0, translation=(3e6, -1e6, 2e6))
    _check(scene, _detect(scene, 1))


def test_several_sizes_touching_and_overlapping():
    scene = S.combine(
        S.icosphere((0, 0, 0), 1.0, 4),
        S.icosphere((1.5, 0, 0), 0.5, 3),  # touches the first at (1, 0, 0)
        S.icosphere((-0.8, 1.2, 0), 0.7, 3),  # overlaps the first
        S.box((0, -2.5, 0), (2, 1, 1), 3),
    )
    det = _detect(scene, 3)
    _check(scene, det)
    faces = [set(s.faces.tolist()) for s in det.primitives]
    assert all(not (a & b) for i, a in enumerate(faces) for b in faces[i + 1 :]), "spheres share faces"


def test_k_requested_spheres_are_distinct_and_stop_when_none_left():
    scene = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((4, 0, 0), 1.0, 3), S.box((2, 3, 0), (2, 1, 1), 3))
    det = _detect(scene, 5)
    centres = np.array([s.center for s in det.primitives])
    assert len(det.primitives) >= 2
    for a in range(len(centres)):
        for b in range(a + 1, len(centres)):
            assert np.linalg.norm(centres[a] - centres[b]) > 0.5
    # the two real spheres come first, each exactly once
    first = sorted(det.primitives[:2], key=lambda s: s.center[0])
    assert np.allclose(first[0].center, [0, 0, 0], atol=0.01) and np.allclose(first[1].center, [4, 0, 0], atol=0.01)


@pytest.mark.parametrize("seed", [0, 1])
def test_invariance_under_similarity(seed):
    base = CLEAN["sphere-among-boxes"]()
    rot = S.random_rotation(seed)
    moved = S.transform(base, scale=3.7, rotation=rot, translation=(5, -2, 9))
    a, b = _detect(base, 1).primitives[0], _detect(moved, 1).primitives[0]
    assert np.allclose(3.7 * rot @ a.center + [5, -2, 9], b.center, atol=1e-3 * 3.7 * a.radius)
    assert b.radius == pytest.approx(3.7 * a.radius, rel=1e-3)
    assert np.array_equal(a.faces, b.faces)


def test_nearest_point_to_lines_is_exact_for_concurrent_lines():
    rng = np.random.default_rng(3)
    q = np.array([10.0, -4.0, 2.5])
    d = rng.normal(size=(50, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = q + d * rng.uniform(-5, 5, size=(50, 1))
    assert np.allclose(nearest_point_to_lines(p, d), q, atol=1e-9)
    assert nearest_point_to_lines(p[:5], np.tile(d[:1], (5, 1))) is None  # parallel lines


def test_fit_sphere_points_far_from_origin_and_partial():
    rng = np.random.default_rng(4)
    u = rng.normal(size=(400, 3))
    u = u[u[:, 2] > 0.3]  # a cap only
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    c = np.array([1e6, 2e6, -3e5])
    c_fit, r_fit, rms = fit_sphere_points(c + 0.25 * u)
    assert np.allclose(c_fit, c, atol=1e-6) and r_fit == pytest.approx(0.25, rel=1e-8) and rms < 1e-8


def test_radius_curve_peaks_at_the_sphere():
    # 100 faces on a sphere of radius 2 whose lines hit C, 60 clutter faces beyond it that miss
    rng = np.random.default_rng(5)
    on = rng.normal(size=(100, 3))
    on = 2 * on / np.linalg.norm(on, axis=1, keepdims=True)
    far = rng.normal(size=(60, 3))
    far = 3 * far / np.linalg.norm(far, axis=1, keepdims=True)
    cen = np.concatenate([on, far])
    line_dist = np.r_[np.zeros(100), np.full(60, 1.0)]
    curve = radius_curve(cen, line_dist, np.zeros(3), cell_size=0.1, hit_radius=0.1, active=np.ones(160, bool))
    assert curve.radius == pytest.approx(2.0)
    assert curve.best_score == 100
    i = np.searchsorted(curve.radii, 2.5)
    assert curve.fa[i] == 100 and curve.fb[i] == 0 and curve.fb[-1] == 60


def _flip(scene, fraction, seed=0):
    rng = np.random.default_rng(seed)
    f = scene.faces.copy()
    m = rng.random(len(f)) < fraction
    f[m] = f[m][:, ::-1]
    return S.Scene(scene.vertices, f, scene.labels, scene.parts)


def _soup(scene):
    """Every face with its own three vertices, as in an STL file."""
    v = scene.vertices[scene.faces].reshape(-1, 3)
    return S.Scene(v, np.arange(len(v)).reshape(-1, 3), scene.labels, scene.parts)


def _with_box(sphere):
    return S.combine(sphere, S.box((2.2, 0, 0), (1.5, 1.5, 1.5), 3))


@pytest.mark.parametrize(
    "name, make",
    [
        ("inside-out", lambda: _flip(_with_box(S.icosphere((0, 0, 0), 1.0, 3)), 1.0)),
        ("mixed-orientation", lambda: _flip(_with_box(S.icosphere((0, 0, 0), 1.0, 3)), 0.5)),
        ("triangle-soup", lambda: _soup(_with_box(S.icosphere((0, 0, 0), 1.0, 3)))),
        ("low-poly-80-faces", lambda: _with_box(S.icosphere((0, 0, 0), 1.0, 1))),
        (
            "closed-hemisphere",
            lambda: S.combine(S.sphere_cap((0, 0, 0), 1.0, 4, min_z=0.0), S.box((0, 0, -0.05), (2.2, 2.2, 0.1), 3)),
        ),
    ],
)
def test_orientation_connectivity_and_tessellation(name, make):
    scene = make()
    if name == "low-poly-80-faces":
        # its sphere has 7 % more area than its 80 facets (3.5 % of the scene's): under bytes,
        # which judges the file against the mesh as given, that is past the area budget; as
        # shape detection (coverage: the facets' corners are the sphere's) it is the sphere
        mesh = from_arrays(scene.vertices, scene.faces)
        params = dict(spheres=1, resolution=48, max_error=0.05)
        assert run(mesh, Parameters(**params)).primitives == ()
        _check(scene, run(mesh, Parameters(**params, objective="coverage")))
        return
    _check(scene, _detect(scene, 1))


def test_stronger_noise_two_percent():
    scene = S.add_noise(_with_box(S.icosphere((0, 0, 0), 1.0, 4)), 0.02, rng=2)
    _check(scene, _detect(scene, 1), rel=0.03, recall=0.85, precision=0.95)


def test_planes_and_boxes_are_not_spheres():
    # only flat faces: no peak may become a sphere (a plane would fit as a huge sphere)
    scene = S.combine(S.box((0, 0, 0), (2, 1, 1), 4), S.box((3, 0, 0), (1, 3, 1), 4), S.box((0, 3, 0), (4, 1, 2), 4))
    assert _detect(scene, 3).primitives == ()


def test_a_big_sphere_beside_fine_boxes_gives_only_the_sphere():
    scene = S.combine(S.icosphere((0, 0, 0), 1.0, 5), S.box((2.2, 0, 0), (1.5, 1.5, 1.5), 5))
    det = _detect(scene, 3)
    _check(scene, det)
    assert len(det.primitives) == 1


def test_curvature_consistency_is_one_on_spheres_and_zero_on_planes():
    from houghcore.detectors.sphere import curvature_consistency
    from houghcore.vote.normals import face_frames

    ball = S.icosphere((1, 2, 3), 2.0, 4)
    fr = face_frames(ball.vertices, ball.faces)
    k = curvature_consistency(fr, np.arange(len(ball.faces)), np.array([1.0, 2, 3]), 2.0)
    assert k == pytest.approx(1.0, abs=0.1)
    # flipping every face changes nothing; a plane gives 0 whatever sphere it is tested against
    fr_flip = face_frames(ball.vertices, ball.faces[:, ::-1])
    assert curvature_consistency(fr_flip, np.arange(len(ball.faces)), np.array([1.0, 2, 3]), 2.0) == pytest.approx(k)
    slab = S.box((0, 0, 0), (4, 4, 0.01), 4)
    fr = face_frames(slab.vertices, slab.faces)
    top = np.flatnonzero(fr.normals[:, 2] > 0.9)
    assert curvature_consistency(fr, top, np.array([0.0, 0, -1]), 1.0) == 0.0


def _median_normal_error(scene, part, center):
    from houghcore.vote.normals import face_frames

    fr = face_frames(scene.vertices, scene.faces)
    idx = scene.faces_of(part)
    radial = fr.centroids[idx] - center
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    return float(
        np.median(np.degrees(np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", fr.normals[idx], radial)), 0, 1))))
    )


@pytest.mark.parametrize("noise, recall, min_error", [(0.09, 0.9, 15.0), (0.18, 0.8, 28.0)])
def test_fine_scan_noise_scatters_face_normals_by_tens_of_degrees(noise, recall, min_error):
    """A fine UV sphere (edge ~ pi/64 r) with vertex noise of ``noise`` edge lengths beside a
    box, as a dense scan is: the face normals scatter by more than ``min_error`` degrees
    (median), so their lines miss the centre by r sin(error), far beyond the cube. The hit
    radius widens until the paper's rule has a real seed, and the face assignment compares
    normals averaged over each face's 1-ring, so the sphere is still found exactly (the
    vertices are unbiased) and holds most of its faces, and nothing else."""
    center = (0.3, -0.2, 0.1)
    scene = S.add_noise(
        S.combine(S.uv_sphere(center, 1.0, (64, 128)), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 4)),
        noise * np.pi / 64,
        rng=3,
    )
    assert _median_normal_error(scene, 0, center) > min_error
    _check(scene, _detect(scene, 1), rel=0.01, recall=recall, precision=0.98)


@pytest.mark.parametrize("axes", [(1.3, 0.9, 0.8), (1.0, 0.7, 0.7)])
def test_a_head_on_a_rounded_body_does_not_creep_over_the_body(axes):
    """A sphere overlapping a noisy ellipsoid (a head on a body, as on the cow or the
    penguin): the body is round enough that a distance tolerance grown round after round
    from the faces just taken would spread the sphere over it. The head is found, alone."""
    body = S.icosphere((0, 0, 0), 1.0, 4)
    scene = S.add_noise(
        S.combine(
            S.icosphere((1.55, 0, 0.2), 0.5, 4), S.Part(body.vertices * np.asarray(axes), body.faces, "ellipsoid")
        ),
        0.005,
        rng=4,
    )
    _check(scene, _detect(scene, 1), rel=0.03, recall=0.9, precision=0.98)

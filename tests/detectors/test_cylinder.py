"""Cylinder detection on synthetic meshes with known axes and radii.

Each case recovers the axis direction within 1 degree, the radius within 1 % (3 % with
noise of 1 % of r), the axis position within 1 % of r, and the wall's faces (recall >= 0.9,
precision >= 0.98 on clean meshes), with default options.
"""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors._common.axis_hough import direction_hough
from houghcore.detectors._common.hough2d import robust_centre_2d
from houghcore.detectors.cylinder.detector import CylinderOptions, find_cylinders
from houghcore.detectors.cylinder.fit import assign_cylinder_faces, fit_cylinder_points
from houghcore.detectors.cylinder.gates import cylinder_curvature
from houghcore.detectors.directions import direction_grid, direction_peaks, smooth_directions
from houghcore.kinds import Cylinder
from houghcore.model.text import parse_primitive_line
from houghcore.vote.normals import face_frames

AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
C0 = np.array([0.1, 0.2, 0.3])


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _find(scene, **kw):
    return find_cylinders(scene.vertices, scene.faces, face_frames(scene.vertices, scene.faces), **kw)


def _moved(scene, truths, *, scale=1.0, rotation=None, translation=(0, 0, 0)):
    """The scene and its truths ``(part, point, axis, radius)`` under ``x -> s R x + t``."""
    R = np.eye(3) if rotation is None else rotation
    t = np.asarray(translation, float)
    out = S.transform(scene, scale=scale, rotation=R, translation=t)
    return out, [(k, scale * R @ p + t, R @ a, scale * r) for k, p, a, r in truths]


def _check(scene, fits, truths, *, rel=0.01, angle=1.0, recall=0.9, precision=0.98, faces_of=None):
    """Every truth has a fit with the right axis, radius, position and faces; returns the matches."""
    matched = []
    for part, point, axis, radius in truths:
        truth = set((scene.faces_of(part) if faces_of is None else faces_of(part)).tolist())
        best = max(fits, key=lambda f: len(truth & set(f.faces.tolist())), default=None)
        assert best is not None, "no cylinder found"
        c = best.cylinder
        ang = np.degrees(np.arccos(min(1.0, abs(c.axis @ axis))))
        assert ang <= angle, f"axis off by {ang:.3f} deg"
        assert abs(c.radius - radius) <= rel * radius, (c.radius, radius)
        off = np.linalg.norm(np.cross(point - c.axis_point, c.axis))
        assert off <= 0.01 * radius, f"axis {off / radius:.4f} r from the true axis"
        got = set(c.faces.tolist())
        tp = len(truth & got)
        assert tp / len(truth) >= recall, f"recall {tp / len(truth):.3f}"
        assert tp / len(got) >= precision, f"precision {tp / len(got):.3f}"
        matched.append(best)
    return matched


def _open():
    return S.combine(S.open_cylinder(C0, 0.5, 2.0, 48, 8, AXIS)), [(0, C0, AXIS, 0.5)]


def _closed():
    return S.weld(S.combine(*S.closed_cylinder(C0, 0.5, 2.0, 48, 8, AXIS))), [(0, C0, AXIS, 0.5)]


def _tube():
    return (S.weld(S.combine(*S.tube(C0, 0.3, 0.5, 2.0, 48, 8, AXIS))), [(0, C0, AXIS, 0.5), (1, C0, AXIS, 0.3)])


def _bent():
    parts = S.bent_pipe(C0, 0.5, 2.0, 60.0, 48, 8, AXIS)
    second = _unit(np.asarray(parts[1].center) - C0)
    return S.weld(S.combine(*parts)), [
        (0, np.asarray(parts[0].center), AXIS, 0.5),
        (1, np.asarray(parts[1].center), second, 0.5),
    ]


def _among_boxes():
    parts = (
        S.box((-1.6, 0, 0), (1, 2, 1), 3),
        S.open_cylinder((0, 0, 0), 0.4, 2.0, 48, 8, AXIS),
        S.box((1.3, 0.2, 0), (1, 1, 3), 3),
        S.icosphere((0, 2, 0), 0.5, 3),
    )
    return S.weld(S.combine(*parts)), [(1, np.zeros(3), AXIS, 0.4)]


def _capsule():
    return S.weld(S.combine(*S.capsule(C0, 0.5, 2.0, 48, 8, 8, AXIS))), [(0, C0, AXIS, 0.5)]


CASES = {
    "open": _open,
    "closed": _closed,
    "tube": _tube,
    "bent-pipe": _bent,
    "among-boxes": _among_boxes,
    "capsule": _capsule,
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_clean(name):
    scene, truths = CASES[name]()
    fits = _find(scene)
    _check(scene, fits, truths)
    assert len(fits) == len(truths), [f.cylinder for f in fits]  # nothing else is a cylinder
    taken = np.concatenate([f.faces for f in fits])
    assert len(np.unique(taken)) == len(taken), "cylinders share faces"


def test_closed_cylinder_leaves_its_caps():
    scene, _ = _closed()
    (fit,) = _find(scene)
    assert set(scene.labels[fit.faces].tolist()) == {0}
    assert fit.cylinder.h0 == pytest.approx(-1.0, abs=1e-9) and fit.cylinder.h1 == pytest.approx(1.0, abs=1e-9)


def test_one_ring_trimesh_cylinder_long_thin_faces():
    scene = S.combine(S.cylinder(C0, 0.5, 2.0, 64, AXIS))  # caps and 128 full-height slivers
    frames = face_frames(scene.vertices, scene.faces)
    wall = lambda part: np.flatnonzero(np.abs(frames.normals @ AXIS) < 1e-6)  # noqa: E731
    (fit,) = _find(scene)
    _check(scene, [fit], [(0, C0, AXIS, 0.5)], faces_of=wall, recall=1.0, precision=1.0)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_capsule_takes_the_wall_only():
    scene, truths = _capsule()
    (fit,) = _find(scene)
    assert set(scene.labels[fit.faces].tolist()) == {0}
    assert fit.cylinder.height == pytest.approx(2.0, rel=1e-9)


def test_tube_walls_are_distinct_and_face_opposite_ways():
    scene, truths = _tube()
    outer, inner = _check(scene, _find(scene), truths)
    assert outer is not inner
    assert outer.cylinder.info["orientation"] == 1 and inner.cylinder.info["orientation"] == -1


def test_bent_pipe_axes_meet_at_the_bend():
    scene, truths = _bent()
    a, b = _check(scene, _find(scene), truths)
    between = np.degrees(np.arccos(abs(a.cylinder.axis @ b.cylinder.axis)))
    assert between == pytest.approx(60.0, abs=0.1)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("name", ["closed", "tube", "bent-pipe", "among-boxes"])
def test_noise_one_percent_of_r(name):
    scene, truths = CASES[name]()
    sigma = 0.01 * min(t[3] for t in truths)
    noisy = S.add_noise(scene, sigma, rng=2)
    _check(noisy, _find(noisy), truths, rel=0.03, recall=0.9, precision=0.95)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_noisy_capsule_geometry():
    """Under noise the hemispheres' first ring is within the tolerance of the wall (its
    sagitta is 2 % of r): the geometry holds, precision is lower."""
    scene, truths = _capsule()
    noisy = S.add_noise(scene, 0.005, rng=2)
    fits = _find(noisy)
    assert len(fits) == 1
    _check(noisy, fits, truths, rel=0.03, recall=0.9, precision=0.75)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("name", ["closed", "tube", "bent-pipe", "among-boxes"])
def test_rotated_far_from_origin_in_millimetres(name):
    scene, truths = CASES[name]()
    moved, moved_truths = _moved(
        scene, truths, scale=1000.0, rotation=S.random_rotation(5), translation=(3e6, -1e6, 2e6)
    )
    _check(moved, _find(moved), moved_truths)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_invariance_under_similarity():
    scene, truths = _among_boxes()
    R, t, s = S.random_rotation(11), np.array([5.0, -2.0, 9.0]), 3.7
    (a,), (b,) = _find(scene), _find(S.transform(scene, scale=s, rotation=R, translation=t))
    assert np.array_equal(a.faces, b.faces)
    assert b.cylinder.radius == pytest.approx(s * a.cylinder.radius, rel=1e-9)
    assert abs(b.cylinder.axis @ (R @ a.cylinder.axis)) == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(b.cylinder.axis_point, s * R @ a.cylinder.axis_point + t, atol=1e-9 * s)


def test_active_mask_and_max_count():
    scene, truths = _tube()
    outer_only = _find(scene, max_count=1)
    assert len(outer_only) == 1
    active = np.ones(len(scene.faces), bool)
    active[outer_only[0].faces] = False
    rest = _find(scene, active=active)
    assert len(rest) == 1 and not np.intersect1d(rest[0].faces, outer_only[0].faces).size
    assert _find(scene, active=np.zeros(len(scene.faces), bool)) == []


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_planes_and_spheres_are_no_cylinders():
    scene = S.weld(
        S.combine(S.box((0, 0, 0), (1, 2, 3), 3), S.icosphere((3, 0, 0), 1.0, 4), S.uv_sphere((0, 4, 0), 0.7, (24, 48)))
    )
    assert _find(scene) == []


def test_evidence_is_kept_for_plotting():
    scene, truths = _open()
    (fit,) = _find(scene)
    grid = fit.axis_votes.grid
    peak = grid.directions[int(np.argmax(fit.axis_votes.votes))]
    assert np.degrees(np.arccos(abs(peak @ AXIS))) <= 2 * np.degrees(grid.spacing)
    circle = fit.circle
    i, j = np.unravel_index(np.argmax(circle.votes), circle.votes.shape)
    centre = circle.origin + circle.cell * (np.array([i, j]) + 0.5)
    assert np.hypot(*(centre - [C0 @ circle.u, C0 @ circle.v])) <= 2 * circle.cell
    assert fit.radii.centers[np.argmax(fit.radii.votes)] == pytest.approx(0.5, abs=2 * circle.cell)


@pytest.mark.parametrize(
    "parts, volume",
    [
        (S.closed_cylinder(C0, 0.5, 2.0, 256, 2, AXIS), np.pi * 0.25 * 2.0),
        (S.capsule(C0, 0.5, 2.0, 256, 2, 64, AXIS), np.pi * 0.25 * 2.0 + 4 / 3 * np.pi * 0.125),
        (S.tube(C0, 0.3, 0.5, 2.0, 256, 2, AXIS), np.pi * (0.25 - 0.09) * 2.0),
    ],
)
def test_welded_builders_are_closed_and_face_outwards(parts, volume):
    import trimesh

    scene = S.weld(S.combine(*parts))
    mesh = trimesh.Trimesh(scene.vertices, scene.faces, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(volume, rel=2e-3)


# --------------------------------------------------------------------------- steps
def test_direction_hough_planes_cast_no_votes():
    """Coplanar pairs have n_i x n_j = 0: a box votes only for its three edge directions."""
    scene = S.combine(S.box((0, 0, 0), (1, 2, 3), 2))
    fr = face_frames(scene.vertices, scene.faces)
    grid = direction_grid(4096)
    raw = direction_hough(fr.centroids, fr.normals, fr.areas, grid)
    hit = grid.directions[raw > 0]
    assert len(hit) and np.all(np.max(np.abs(hit), axis=1) > np.cos(np.radians(1.5)))
    peaks = direction_peaks(smooth_directions(raw, grid, sigma=grid.spacing), grid, num_peaks=3)
    assert np.allclose(np.sort(np.max(np.abs(peaks.directions), axis=1)), 1.0, atol=1e-3)


def test_fit_cylinder_points_partial_arc_far_from_origin():
    rng = np.random.default_rng(4)
    a = _unit([0.3, -0.5, 0.8])
    u = _unit(np.cross(a, [1, 0, 0]))
    v = np.cross(a, u)
    phi, h = rng.uniform(0, 1.2, 500), rng.uniform(-3, 3, 500)  # a 70-degree sliver
    p0 = np.array([1e6, -2e6, 5e5])
    pts = p0 + h[:, None] * a + 0.25 * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
    x0, axis, r, rms = fit_cylinder_points(pts, init=(p0 + 0.01 * u, _unit(a + 0.02 * u), 0.27))
    assert r == pytest.approx(0.25, rel=1e-8) and rms < 1e-8
    assert abs(axis @ a) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(np.cross(x0 - p0, a)) < 1e-7
    with pytest.raises(ValueError):
        fit_cylinder_points(pts[:4], init=(p0, a, 0.25))


def test_robust_centre_2d_ignores_clutter():
    rng = np.random.default_rng(6)
    q = np.array([1e5, -3e5])
    phi = rng.uniform(0, np.pi, 60)
    d = np.stack([np.cos(phi), np.sin(phi)], 1)
    p = q + d * rng.uniform(-2, 2, (60, 1))
    clutter_d = np.tile([[1.0, 0.0]], (20, 1))
    clutter_p = q + np.stack([rng.uniform(-1, 1, 20), rng.uniform(0.5, 1.0, 20)], 1)
    got = robust_centre_2d(np.r_[p, clutter_p], np.r_[d, clutter_d], q + [0.05, -0.05], scale=0.1)
    assert np.allclose(got, q, atol=1e-9)
    start = q + 1.0
    assert np.array_equal(robust_centre_2d(clutter_p, clutter_d, start, scale=0.1), start)  # parallel


def test_assignment_and_curvature_on_known_cylinder():
    scene = S.weld(S.combine(*S.closed_cylinder(C0, 0.5, 2.0, 48, 8, AXIS)))
    fr = face_frames(scene.vertices, scene.faces)
    got = assign_cylinder_faces(
        scene.vertices, scene.faces, fr, axis_point=C0, axis=AXIS, radius=0.5, tolerance=1e-3, max_angle=15.0, sign=1
    )
    assert np.array_equal(got, scene.faces_of(0))
    assert cylinder_curvature(fr, got, C0, AXIS, 0.5) == pytest.approx(1.0, abs=0.1)
    assert cylinder_curvature(fr, scene.faces_of(1), C0, AXIS, 0.5) < 0.05  # a flat cap


def test_bad_inputs_raise():
    scene, _ = _open()
    fr = face_frames(scene.vertices, scene.faces)
    with pytest.raises(ValueError, match="vertices"):
        find_cylinders(scene.vertices[:, :2], scene.faces, fr)
    with pytest.raises(ValueError, match="faces"):
        find_cylinders(scene.vertices, scene.faces + len(scene.vertices), fr)
    with pytest.raises(ValueError, match="active"):
        find_cylinders(scene.vertices, scene.faces, fr, active=np.ones(3, bool))
    assert find_cylinders(scene.vertices, scene.faces, fr, max_count=0) == []
    for bad in ({"min_faces": 0}, {"band": -1.0}, {"levels": 2.5}, {"min_angle": 50.0}, {"smoothing": float("nan")}):
        with pytest.raises(ValueError):
            CylinderOptions(**bad)


# --------------------------------------------------------------------------- primitive
def test_cylinder_primitive_text_distance_and_tessellation():
    c = Cylinder(C0, 2 * AXIS, 0.5, -1.0, 1.5, faces=[3, 1, 2])
    assert np.allclose(c.axis, AXIS) and c.faces.tolist() == [1, 2, 3]
    line = c.obj_line("%.17g")
    assert line.startswith("#cylinder ") and c.bytes == len(c.obj_line())
    back = parse_primitive_line(line)
    assert isinstance(back, Cylinder)
    assert np.allclose(back.axis_point, c.axis_point) and back.radius == c.radius and (back.h0, back.h1) == (-1.0, 1.5)
    u = _unit(np.cross(AXIS, [1, 0, 0]))
    on = C0 + 0.7 * AXIS + 0.5 * u
    assert c.distance(on[None])[0] == pytest.approx(0.0, abs=1e-12)
    assert c.distance((C0 + 0.2 * u)[None])[0] == pytest.approx(0.3)  # inside, mid-height
    assert c.distance((C0 + 2.5 * AXIS + 0.5 * u)[None])[0] == pytest.approx(1.0)  # beyond the top rim
    assert c.distance((C0 + 2.5 * AXIS)[None])[0] == pytest.approx(np.hypot(1.0, 0.5))  # no caps
    v, f = c.tessellate(16)
    assert f.shape == (32, 3) and np.allclose(c.distance(v), 0.0, atol=1e-12)
    assert parse_primitive_line("#cylinder 1 2 3") is None
    with pytest.raises(ValueError):
        Cylinder(C0, AXIS, 0.5, 1.0, -1.0)


# --------------------------------------------------------------------------- compiled kernels
def _circle_hough_numpy(points, directions, weights, *, origin, cell, shape):
    """The numpy accumulator the kernel replaced (chunks of 1024 lines, one bincount each)."""
    votes = np.zeros(shape[0] * shape[1])
    reach = cell * float(np.hypot(*shape))
    t = np.arange(-reach, reach + 0.4 * cell, 0.8 * cell)
    for s in range(0, len(points), 1024):
        p, d, w = points[s : s + 1024], directions[s : s + 1024], weights[s : s + 1024]
        ij = np.floor((p[:, None, :] + t[None, :, None] * d[:, None, :] - origin) / cell).astype(np.int64)
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < shape[0]) & (ij[..., 1] >= 0) & (ij[..., 1] < shape[1])
        flat = ij[..., 0] * shape[1] + ij[..., 1]
        votes += np.bincount(
            flat[inside], weights=np.broadcast_to(w[:, None], inside.shape)[inside], minlength=len(votes)
        )
    return votes.reshape(shape)


def test_circle_hough_kernel_equals_numpy_bit_for_bit():
    from houghcore.detectors._common.hough2d import circle_hough

    rng = np.random.default_rng(3)
    p = rng.normal(size=(2500, 2))
    d = rng.normal(size=(2500, 2))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    w = rng.random(2500)
    p[:200] *= 4  # some outside the box, some lines missing it
    d[200:210] = [[1.0, 0.0], [0.0, -1.0]] * 5  # axis-parallel lines
    kw = dict(origin=np.array([-3.0, -2.5]), cell=0.05, shape=(120, 100))
    np.testing.assert_array_equal(circle_hough(p, d, w, **kw), _circle_hough_numpy(p, d, w, **kw))
    kw = dict(origin=np.array([-1.0, -0.5]), cell=0.013, shape=(97, 131))
    np.testing.assert_array_equal(circle_hough(p, d, w, **kw), _circle_hough_numpy(p, d, w, **kw))


def _fit_cylinder_numpy(q, pw, x0, a, r, fs, iterations):
    """The numpy Gauss-Newton rounds the kernel replaced."""
    from houghcore.detectors.cylinder.fit import basis_across

    ones = np.ones(len(q))
    for _ in range(iterations):
        x0 = x0 - (x0 @ a) * a
        u, v = basis_across(a)
        d = q - x0
        h = d @ a
        radial = d - h[:, None] * a
        rho = np.linalg.norm(radial, axis=1)
        rho[rho == 0] = 1e-300
        res = rho - r
        ru, rv = (radial @ u) / rho, (radial @ v) / rho
        J = np.stack([ru, rv, h * ru, h * rv, ones], axis=1)
        JW = J * (pw / np.sqrt(1.0 + (res / fs) ** 2))[:, None]
        step = np.linalg.solve(JW.T @ J, JW.T @ res)
        x0 = x0 + step[0] * u + step[1] * v
        a = a + step[2] * u + step[3] * v
        a /= np.linalg.norm(a)
        r += float(step[4])
        if np.abs(step).max() < 1e-9 * max(abs(r), 1.0):
            break
    from houghcore.detectors.cylinder.fit import cylinder_residuals

    x0, r = x0 - (x0 @ a) * a, abs(r)
    return x0, a, r, float(np.sqrt(np.average(cylinder_residuals(q, x0, a, r) ** 2, weights=pw)))


@pytest.mark.parametrize("iterations", [1, 3, 50])
def test_cylinder_gauss_newton_kernel_equals_numpy(iterations):
    from houghcore.detectors.cylinder._kernels import cylinder_gauss_newton

    rng = np.random.default_rng(5)
    a = _unit([0.3, -0.2, 1.0])
    u, v = np.linalg.svd(a[None])[2][1:]
    phi, h = rng.uniform(0, 2.0, 400), rng.uniform(-1, 1, 400)
    q = (0.7 + 0.01 * rng.normal(size=400))[:, None] * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
    q += h[:, None] * a + rng.normal(scale=0.02, size=(400, 3)) * (rng.random(400) < 0.1)[:, None]
    pw = rng.random(400) + 0.5
    init = (np.array([0.05, -0.03, 0.02]), _unit(a + [0.05, 0.0, -0.03]), 0.6)
    got = cylinder_gauss_newton(q, pw, *init, 0.007, iterations)
    want = _fit_cylinder_numpy(q, pw, *init, 0.007, iterations)
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=1e-11, atol=1e-13)


def test_cylinder_terms_kernel_equals_numpy():
    from houghcore.detectors.cylinder._kernels import cylinder_terms
    from houghcore.detectors.cylinder.fit import cylinder_cosines, cylinder_residuals

    scene = S.add_noise(S.combine(S.open_cylinder(C0, 0.4, 1.0, 48, 12, AXIS)), 0.01, rng=2)
    fr = face_frames(scene.vertices, scene.faces)
    x0, a = C0 + [0.01, -0.02, 0.0], _unit(AXIS + [0.02, 0, 0])
    res, cos = cylinder_terms(scene.vertices, fr.centroids, fr.normals, x0, a, 0.41)
    np.testing.assert_allclose(res, cylinder_residuals(scene.vertices, x0, a, 0.41), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cos, cylinder_cosines(fr, x0, a), rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------- parts: every radius in one run
def _radius_tolerance(r, sections):
    """A fit of a bore tessellated with ``sections`` sides lies between its inscribed and
    circumscribed circles: within ``1 - cos(pi / sections)`` of r, with a margin."""
    return 1.5 * (1 - np.cos(np.pi / sections)) * r + 1e-3 * r


def _bores(fits, truths, sections):
    """Each truth ``(x, y, r)`` (axis z) has exactly one fit about it with its radius."""
    for x, y, r in truths:
        near = [
            f
            for f in fits
            if abs(abs(f.cylinder.axis[2]) - 1) < 1e-3 and np.hypot(*(f.cylinder.axis_point[:2] - (x, y))) < 0.05 * r
        ]
        assert len(near) == 1, (x, y, r, len(near))
        assert abs(near[0].cylinder.radius - r) <= _radius_tolerance(r, sections), (x, y, r, near[0].cylinder.radius)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_plate_with_twelve_holes_of_four_radii_all_come_out():
    """Twelve bores of four radii (1.5 % to 6 % of the plate's width) share the axis z with
    the plate's four side walls: after the one axis peak every circle centre comes out."""
    holes = [(-0.75 + 0.5 * i, -0.45 + 0.45 * j, r) for j in range(3) for i, r in enumerate([0.03, 0.05, 0.08, 0.12])]
    scene = S.weld(S.combine(*S.plate_with_holes(holes, sections=32)))
    fits = _find(scene)
    _bores(fits, holes, 32)
    assert sum(f.cylinder.radius < 0.2 for f in fits) == len(holes)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_block_fillets_quarter_cylinders_come_out():
    """Four quarter-cylinder fillets along a block's straight edges (arcs of 90 degrees, 8
    facets each) are partial cylinders the gates accept."""
    scene = S.weld(S.combine(*S.filleted_block((1.0, 0.8, 0.5), fillet=0.1, sections=8)))
    fits = _find(scene)
    corners = [(sx * 0.4, sy * 0.3, 0.1) for sx in (-1, 1) for sy in (-1, 1)]
    _bores(fits, corners, 32)  # 8 facets per quarter: 32 per turn
    assert len(fits) == 4


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_every_fillet_of_a_grid_of_pockets_comes_out():
    """Nine milled pockets in rows, 36 corner fillets (quarter cylinders of six facets, one
    quad high: twelve triangles each) sharing the axis z with 36 two-triangle walls: the
    fillets' normal lines of a row meet the same points, the walls' lines cross everywhere.
    Every fillet comes out, once, with its radius, and nothing else is a cylinder."""
    parts, fillets = S.pocket_grid((3, 3), fillet=0.08, sections=6)
    scene = S.weld(S.combine(*parts))
    fits = _find(scene)
    _bores(fits, [(c[0], c[1], r) for c, r in fillets], 24)  # six facets per quarter: 24 per turn
    assert len(fits) == len(fillets)
    assert all(len(f.cylinder.faces) == 12 for f in fits)


def test_sphere_band_is_no_partial_cylinder():
    """A band of a sphere about its equator turns along the axis: the partial-arc gate
    (:func:`houghcore.detectors.cylinder.gates.axial_bend`) tells it from a fillet."""
    from houghcore.detectors.cylinder.gates import axial_bend

    sph = S.uv_sphere(radius=0.5, count=(24, 48))
    fr = face_frames(sph.vertices, sph.faces)
    band = np.flatnonzero((np.abs(fr.centroids[:, 2]) < 0.15) & (fr.centroids[:, 0] > 0.3))
    assert axial_bend(fr, band, np.zeros(3), np.array([0, 0, 1.0]), 0.5) > 0.5
    wall = S.arc_cylinder(radius=0.5, height=0.3, arc=(-30, 30))
    fw = face_frames(wall.vertices, wall.faces)
    assert axial_bend(fw, np.arange(len(wall.faces)), np.zeros(3), np.array([0, 0, 1.0]), 0.5) < 1e-6


def test_line_index_finds_exactly_the_lines_near_a_point():
    """LineIndex.near is np.flatnonzero(line_distances_2d(...) <= radius), exactly: random
    lines, lines of a few directions only (axis-parallel walls), points far and near, radii
    from zero to wider than the scene."""
    from houghcore.detectors._common.hough2d import LineIndex, line_distances_2d

    rng = np.random.default_rng(7)
    for trial in range(60):
        k = int(rng.integers(0, 2000))
        p = rng.normal(size=(k, 2)) * rng.uniform(0.01, 3.0)
        d = rng.normal(size=(k, 2))
        if trial % 3 == 0 and k:
            d[: k // 2] = [[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]][trial % 3]
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        index = LineIndex(p, d)
        for c, r in [(rng.normal(size=2) * rng.uniform(0, 5), rng.uniform(0, 0.3)) for _ in range(10)] + [
            (p[0] if k else np.zeros(2), 0.0),
            (np.zeros(2), 50.0),
        ]:
            want = np.flatnonzero(line_distances_2d(p, d, c) <= r)
            assert np.array_equal(index.near(c, r), want)


def test_robust_centre_2d_is_the_numpy_reweighted_least_squares_point():
    """The compiled rounds agree with the numpy rounds they replaced, to rounding."""
    from houghcore.detectors._common.assign import MAD_TO_SIGMA
    from houghcore.detectors._common.hough2d import line_distances_2d

    def numpy_rounds(points, directions, start, scale, iterations=8):
        c = np.asarray(start, np.float64)
        n = np.stack([-directions[:, 1], directions[:, 0]], axis=1)
        for _ in range(iterations):
            dist = line_distances_2d(points, directions, c)
            w = (dist <= max(2.5 * MAD_TO_SIGMA * float(np.median(dist)), scale)).astype(np.float64)
            A = (n * w[:, None]).T @ n
            if w.sum() < 2 or np.linalg.eigvalsh(A)[0] <= 1e-9 * np.trace(A):
                break
            x = np.linalg.solve(A, (n * (w * np.einsum("ij,ij->i", n, points - c))[:, None]).sum(axis=0))
            c = c + x
            if np.linalg.norm(x) < 1e-9 * scale:
                break
        return c

    rng = np.random.default_rng(3)
    for trial in range(300):
        k = int(rng.integers(2, 300))
        centre = rng.normal(size=2)
        phi = rng.uniform(0, 2 * np.pi, k)
        d = np.stack([np.cos(phi), np.sin(phi)], 1)
        if trial % 10 == 0:
            d[:] = d[0]  # parallel lines: no point, the start comes back
        p = centre + d * rng.uniform(-1, 1, (k, 1)) + rng.normal(size=(k, 2)) * 0.02 * (rng.random((k, 1)) < 0.3)
        want = numpy_rounds(p, d, centre + 0.01, 0.02)
        assert np.allclose(robust_centre_2d(p, d, centre + 0.01, scale=0.02), want, rtol=0, atol=1e-12)


def test_cube_orders_are_the_lexsort_of_cube_then_random_rank():
    """The pairing order of the direction Hough: faces sorted by cube, ties in a random rank,
    exactly as ``np.lexsort((rank, cube key))`` with the same random draws."""
    from houghcore.detectors._common.axis_hough import cube_orders

    pts = np.random.default_rng(3).random((5000, 3))
    ref_rng = np.random.default_rng(11)
    c = pts - pts.min(axis=0)
    got = list(cube_orders(pts, 4, 2, np.random.default_rng(11)))
    assert len(got) == 8
    for level in range(1, 5):
        h = 2.0**-level
        cube = np.floor((c + ref_rng.uniform(0, h, 3)) / h).astype(np.int64)
        key = (cube[:, 0] * (2**21) + cube[:, 1]) * (2**21) + cube[:, 2]
        for p in range(2):
            order, k = got[2 * (level - 1) + p]
            assert np.array_equal(k, key)
            assert np.array_equal(order, np.lexsort((ref_rng.permutation(len(pts)), key)))


def test_coincident_lines_of_four_patches_or_more_vote_as_one():
    from houghcore.detectors.cylinder.circle import coincident_weights

    cell = 0.1
    # five walls in a row (patches 0..4): their normal lines lie on y = 1, some pointing back
    row = np.stack([np.arange(5.0), np.ones(5)], 1)
    row_dirs = np.array([[1.0, 0], [-1, 0], [1, 0], [-1, 0], [1, 1e-4]])
    # three walls on x = 7 (a regular tessellation's chance), one patch's four lines on y = 3
    few = np.array([[7.0, 0], [7, 2], [7, 4]])
    one = np.stack([np.arange(4.0), np.full(4, 3.0)], 1)
    # a cylinder's lines through (0, 0): no two coincide
    phi = np.linspace(0, np.pi, 6, endpoint=False)
    circle = np.stack([np.cos(phi), np.sin(phi)], 1)
    points = np.concatenate([row, few, one, circle])
    dirs = np.concatenate([row_dirs, [[0, 1.0]] * 3, [[1.0, 0]] * 4, circle])
    patches = np.concatenate([np.arange(5), [5, 6, 7], [8] * 4, [9] * 6])
    w = coincident_weights(points, dirs, patches, cell)
    np.testing.assert_allclose(w[:5], 0.2)
    np.testing.assert_allclose(w[5:], 1.0)

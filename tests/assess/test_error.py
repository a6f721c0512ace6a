"""Geometric error of simplified models, on cases whose answer is known from the geometry.

Tolerances: distances that are exact by construction are checked to 1e-12; sampled means
within five standard errors (``5 sigma / sqrt(n)``, sigma from an independent quadrature).
"""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.error import compare_meshes, hausdorff, model_distance
from houghcore.assess.sampling import surface_samples
from houghcore.closest import closest_points_on_triangles, point_to_mesh_distance
from houghcore.io.load import from_arrays
from houghcore.kinds import Cylinder, Plane, Sphere
from houghcore.model.patches import sample_primitive
from houghcore.pipeline import simplify


# -- an independent reference: plane projection if inside, else the nearest edge -----------------
def _segment_distance(p, a, b):
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(ll > 0, ll, 1), 0, 1)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _to_each_triangle(p, v, f):
    """(m,) distance from one point to each triangle."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    P = np.broadcast_to(p, a.shape)
    edges = np.minimum(np.minimum(_segment_distance(P, a, b), _segment_distance(P, b, c)), _segment_distance(P, c, a))
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.einsum("ij,ij->i", p - a, n) / nn  # signed offset / |n|
        q = p - h[:, None] * n  # foot on the plane
        inside = np.ones(len(f), bool)
        for x, y in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("ij,ij->i", np.cross(y - x, q - x), n) >= 0
        plane = np.abs(h) * np.sqrt(nn)
    return np.where((nn > 0) & inside, plane, edges)


def _brute(points, v, f):
    """Minimum over the triangles, one point at a time: plane offset if the foot is inside,
    else the nearest edge."""
    return np.array([_to_each_triangle(p, v, f).min() for p in points])


def _random_mesh(seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(40, 3))
    f = np.array([rng.choice(40, 3, replace=False) for _ in range(60)])
    f[0] = [3, 3, 7]  # a repeated corner: a segment
    v[12] = 0.5 * (v[10] + v[11])
    f[1] = [10, 11, 12]  # collinear corners: a segment
    f[2] = [20, 20, 20]  # a point
    return v, f


@pytest.mark.parametrize("seed", range(5))
def test_point_to_mesh_distance_equals_brute_force(seed):
    v, f = _random_mesh(seed)
    rng = np.random.default_rng(100 + seed)
    pts = np.concatenate(
        [rng.normal(size=(300, 3)) * 2, v[:10], 0.5 * (v[f[5:15, 0]] + v[f[5:15, 1]]), rng.normal(size=(20, 3)) * 50]
    )
    d, face = point_to_mesh_distance(pts, v, f, return_faces=True)
    np.testing.assert_allclose(d, _brute(pts, v, f), rtol=0, atol=1e-12)
    np.testing.assert_allclose([_brute(p[None], v, f[[k]])[0] for p, k in zip(pts, face)], d, atol=1e-12)


def test_points_on_the_surface_and_slivers_are_at_distance_zero():
    v, f = _random_mesh(7)
    keep = np.array([i for i in range(len(f)) if len(set(f[i])) == 3])
    pts, _ = surface_samples(v, f[keep], 2000, rng=3)
    assert point_to_mesh_distance(pts, v, f).max() <= 1e-12
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-9, 0]], float)  # width 1e-9
    p = np.array([[0.5, 0.5e-9, 1.0], [0.5, -1.0, 0.0], [2.0, 0.0, 0.0]])
    np.testing.assert_allclose(point_to_mesh_distance(p, sliver, [[0, 1, 2]]), [1.0, 1.0, 1.0], atol=1e-12)


def test_closest_points_on_triangles_lie_on_them_and_are_nearest():
    v, f = _random_mesh(2)
    p = np.random.default_rng(0).normal(size=(len(f), 3)) * 2
    q = closest_points_on_triangles(v[f], p)
    for k in range(len(f)):
        assert _brute(q[k : k + 1], v, f[[k]])[0] <= 1e-12
        assert abs(np.linalg.norm(q[k] - p[k]) - _brute(p[k : k + 1], v, f[[k]])[0]) <= 1e-12


# -- icosphere against its circumscribed sphere ---------------------------------------------------
def _icosphere(subdivisions, center=(0.3, -0.2, 0.5), radius=1.7):
    part = S.icosphere(center, radius, subdivisions)
    mesh = from_arrays(part.vertices, part.faces)
    return mesh, Sphere(center, radius, faces=np.arange(mesh.n_faces))


def _quadrature(mesh, levels=8):
    """Midpoint-rule points and weights on every face (levels^2 sub-triangles each)."""
    i, j = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    up = (i + j) < levels
    bary = [np.stack([(i + 1 / 3) / levels, (j + 1 / 3) / levels], -1)[up]]
    down = (i + j) < levels - 1
    bary.append(np.stack([(i + 2 / 3) / levels, (j + 2 / 3) / levels], -1)[down])
    uv = np.concatenate(bary)  # levels^2 centroids
    t = mesh.vertices[mesh.faces]
    a, ab, ac = t[:, None, 0], t[:, None, 1] - t[:, None, 0], t[:, None, 2] - t[:, None, 0]
    pts = a + uv[None, :, :1] * ab + uv[None, :, 1:] * ac
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    return pts.reshape(-1, 3), np.repeat(area / len(uv), len(uv))


def _fibonacci_sphere(center, radius, n):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.asarray(center) + radius * np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


@pytest.mark.parametrize("subdivisions", [2, 3, 4])
def test_icosphere_against_its_sphere_max_is_the_largest_sagitta(subdivisions):
    mesh, sphere = _icosphere(subdivisions)
    rep = hausdorff(mesh, simplify(mesh, [sphere]), samples=20_000, rng=1)
    sagitta = sphere.radius - _to_each_triangle(sphere.center, mesh.vertices, mesh.faces).min()
    assert rep.original_to_model.max == pytest.approx(sagitta, abs=1e-12)
    assert rep.model_to_original.max == pytest.approx(sagitta, abs=1e-12)  # convex: above that foot
    assert rep.hausdorff == pytest.approx(sagitta, abs=1e-12)
    (prim,) = rep.primitives
    assert prim.hausdorff == pytest.approx(sagitta, abs=1e-12)
    assert rep.original_to_model.area == pytest.approx(mesh_area(mesh), rel=1e-12)
    assert rep.model_to_original.area == pytest.approx(4 * math.pi * sphere.radius**2, rel=0.01)


@pytest.mark.parametrize("subdivisions", [2, 4])
def test_icosphere_against_its_sphere_means_match_quadrature(subdivisions):
    mesh, sphere = _icosphere(subdivisions)
    n = 20_000
    rep = hausdorff(mesh, simplify(mesh, [sphere]), samples=n, rng=2)
    q, w = _quadrature(mesh)
    d = sphere.radius - np.linalg.norm(q - sphere.center, axis=1)  # inside the sphere
    mean, sd = w @ d / w.sum(), math.sqrt(w @ (d - w @ d / w.sum()) ** 2 / w.sum())
    assert abs(rep.original_to_model.mean - mean) <= 5 * sd / math.sqrt(n)
    assert abs(rep.original_to_model.rms - math.sqrt(w @ d**2 / w.sum())) <= 5 * sd / math.sqrt(n)
    back = point_to_mesh_distance(_fibonacci_sphere(sphere.center, sphere.radius, 200_000), mesh.vertices, mesh.faces)
    assert abs(rep.model_to_original.mean - back.mean()) <= 5 * back.std() / math.sqrt(n)
    assert rep.mean == pytest.approx(0.5 * (rep.original_to_model.mean + rep.model_to_original.mean))


def mesh_area(mesh):
    t = mesh.vertices[mesh.faces]
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()


def test_full_region_of_a_whole_sphere_matches_its_patch_and_exceeds_a_caps():
    mesh, sphere = _icosphere(3)
    simp = simplify(mesh, [sphere])
    a, b = hausdorff(mesh, simp, rng=0), hausdorff(mesh, simp, rng=0, region="full")
    assert b.model_to_original.max <= a.model_to_original.max + 1e-12
    assert b.model_to_original.mean == pytest.approx(a.model_to_original.mean, rel=0.05)
    cap = S.sphere_cap((0, 0, 0), 1.0, 3, min_z=0.3)
    m = from_arrays(cap.vertices, cap.faces)
    s = simplify(m, [Sphere((0, 0, 0), 1.0, faces=np.arange(m.n_faces))])
    faces_only, full = hausdorff(m, s), hausdorff(m, s, region="full")
    assert faces_only.model_to_original.max < 0.01  # the cap's own patch: a sagitta
    assert full.model_to_original.max > 1.0  # the far side of the sphere


def _prism(sections=24, rings=6, radius=0.8, height=2.0, axis_point=(0.1, 0.2, -0.3)):
    """The open lateral surface of a regular prism inscribed in a cylinder along z."""
    phi = 2 * np.pi * np.arange(sections) / sections
    z = np.linspace(0, height, rings + 1)
    v = np.array([[radius * np.cos(p), radius * np.sin(p), h] for h in z for p in phi]) + axis_point
    f = []
    for r in range(rings):
        for k in range(sections):
            a, b = r * sections + k, r * sections + (k + 1) % sections
            f += [[a, b, b + sections], [a, b + sections, a + sections]]
    return from_arrays(v, np.array(f))


def test_prism_against_its_cylinder_max_is_the_sagitta_and_the_patch_its_area():
    sections, radius, height = 24, 0.8, 2.0
    mesh = _prism(sections, radius=radius, height=height)
    cyl = Cylinder((0.1, 0.2, -0.3), (0, 0, 1), radius, 0.0, height, faces=np.arange(mesh.n_faces))
    rep = hausdorff(mesh, simplify(mesh, [cyl]), samples=20_000, rng=4)
    sagitta = radius * (1 - math.cos(math.pi / sections))  # mid-line of each side
    assert rep.original_to_model.max == pytest.approx(sagitta, abs=1e-12)
    assert rep.model_to_original.max == pytest.approx(sagitta, rel=1e-3)
    assert rep.model_to_original.area == pytest.approx(2 * math.pi * radius * height, rel=0.005)
    full = hausdorff(mesh, simplify(mesh, [cyl]), samples=20_000, rng=4, region="full")
    assert full.model_to_original.area == pytest.approx(2 * math.pi * radius * height, rel=1e-12)


def test_plane_patch_at_an_offset_is_the_offset_both_ways():
    v, f = _grid()
    mesh = from_arrays(v, f)
    plane = Plane((0, 0, 1), 0.01, outline=[[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], faces=np.arange(len(f)))
    rep = hausdorff(mesh, simplify(mesh, [plane]), samples=5000)
    for side in (rep.original_to_model, rep.model_to_original):
        for value in (side.max, side.mean, side.rms):
            assert value == pytest.approx(0.01, abs=1e-12)
    assert rep.model_to_original.area == pytest.approx(4.0, rel=1e-12)
    assert hausdorff(mesh, simplify(mesh, [plane]), samples=5000, region="full").hausdorff == pytest.approx(0.01)


# -- exact zeros and exact offsets -----------------------------------------------------------------
def test_a_mesh_against_itself_is_all_zeros():
    scene = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 2, 1), 2))
    mesh = from_arrays(scene.vertices, scene.faces)
    rep = hausdorff(mesh, simplify(mesh, []))
    assert (rep.hausdorff, rep.mean, rep.rms) == (0.0, 0.0, 0.0)
    assert rep.relative == {"hausdorff": 0.0, "mean": 0.0, "rms": 0.0}
    same = compare_meshes(mesh, mesh.vertices, mesh.faces, samples=5000)
    assert same.hausdorff <= 1e-12 * mesh.diagonal


def _grid(n=10, size=2.0):
    x, y = np.meshgrid(np.linspace(0, size, n + 1), np.linspace(0, size, n + 1), indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    i = (np.arange(n)[:, None] * (n + 1) + np.arange(n)).ravel()
    f = np.concatenate([np.stack([i, i + n + 1, i + 1], 1), np.stack([i + 1, i + n + 1, i + n + 2], 1)])
    return v, f


@pytest.mark.parametrize("offset", [1e-3, 0.25])
def test_a_plane_against_its_offset_copy_is_the_offset_everywhere(offset):
    v, f = _grid()
    rot = S.random_rotation(4)
    a = from_arrays(v @ rot.T, f)
    b = (v + [0, 0, offset]) @ rot.T
    rep = compare_meshes(a, b, f, samples=4000, rng=5)
    for side in (rep.original_to_model, rep.model_to_original):
        for value in (side.max, side.mean, side.rms):
            assert value == pytest.approx(offset, abs=1e-12)


# -- invariance, determinism, bookkeeping ----------------------------------------------------------
def _scene_model(scale=1.0, rotation=None, translation=(0, 0, 0)):
    scene = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((2.5, 0, 0), (1, 1.5, 1), 2))
    scene = S.transform(scene, scale=scale, rotation=rotation, translation=translation)
    mesh = from_arrays(scene.vertices, scene.faces)
    c = np.asarray(scene.parts[0].center) + 0.02 * scale * (np.eye(3)[0] if rotation is None else rotation[:, 0])
    sphere = Sphere(c, 1.01 * scale, faces=scene.faces_of(0))
    return mesh, simplify(mesh, [sphere])


def test_relative_numbers_do_not_change_under_translation_and_scale():
    base = hausdorff(*_scene_model(), samples=8000, rng=3)
    moved = hausdorff(*_scene_model(3.5, None, (10.0, -4.0, 2.0)), samples=8000, rng=3)
    for key, value in base.relative.items():
        assert moved.relative[key] == pytest.approx(value, rel=1e-9)
    assert moved.hausdorff == pytest.approx(3.5 * base.hausdorff, rel=1e-9)
    assert moved.primitives[0].hausdorff == pytest.approx(3.5 * base.primitives[0].hausdorff, rel=1e-9)


def test_absolute_numbers_do_not_change_under_rotation():
    base = hausdorff(*_scene_model(), samples=8000, rng=3)
    turned = hausdorff(*_scene_model(1.0, S.random_rotation(1), (1.0, 2.0, 3.0)), samples=8000, rng=3)
    for key in ("hausdorff", "mean", "rms"):
        assert getattr(turned, key) == pytest.approx(getattr(base, key), rel=1e-9)


def test_same_seed_same_report_other_seed_close():
    mesh, simp = _scene_model()
    a, b, c = (hausdorff(mesh, simp, samples=20_000, rng=s) for s in (7, 7, 8))
    assert a.as_dict() == b.as_dict()
    assert a.seed == 7 and c.seed == 8
    assert c.as_dict() != a.as_dict()
    assert c.hausdorff == pytest.approx(a.hausdorff, rel=0.02)
    assert c.mean == pytest.approx(a.mean, rel=0.03)


def test_kept_faces_count_as_zero_error_by_their_area():
    mesh, simp = _scene_model()
    rep = hausdorff(mesh, simp, samples=10_000)
    (prim,) = rep.primitives
    sphere_area = prim.faces_to_primitive.area
    # the box is far from the sphere's faces, so their distance to the model is the sphere's
    assert rep.original_to_model.mean == pytest.approx(
        prim.faces_to_primitive.mean * sphere_area / mesh_area(mesh), rel=1e-12
    )
    assert rep.original_to_model.area == pytest.approx(mesh_area(mesh), rel=1e-12)
    assert rep.original_to_model.max == prim.faces_to_primitive.max
    assert prim.n_faces == len(simp.primitives[0].faces)
    text = json.dumps(rep.as_dict(), allow_nan=False)
    assert json.loads(text)["primitives"][0]["kind"] == "sphere"


def test_a_face_neither_kept_nor_replaced_is_a_hole_measured_to_the_kept_mesh():
    v, f = _grid(4, 4.0)  # right triangles, legs 1
    mesh = from_arrays(v, f)
    hole = 5  # an inner triangle
    simp = replace(simplify(mesh, [Sphere((0, 0, 9), 1.0, faces=[hole])]), primitives=())
    rep = hausdorff(mesh, simp, samples=20_000)
    inradius = (2 - math.sqrt(2)) / 2  # farthest from its rim
    assert inradius * 0.95 <= rep.original_to_model.max <= inradius + 1e-12
    assert rep.original_to_model.area == pytest.approx(mesh_area(mesh), rel=1e-12)
    assert rep.model_to_original.max == 0.0 and rep.primitives == ()


def test_model_distance_is_the_nearest_of_kept_mesh_and_primitives():
    mesh, simp = _scene_model()
    sphere = simp.primitives[0]
    on_sphere = sphere.center + sphere.radius * np.eye(3)
    on_box = simp.vertices[simp.faces[:5]].mean(axis=1)
    between = np.array([[1.9, 0.0, 0.0]])  # box face at x = 2.0
    d = model_distance(np.concatenate([on_sphere, on_box, between]), simp)
    np.testing.assert_allclose(d[:3], 0, atol=1e-12)
    np.testing.assert_allclose(d[3:8], 0, atol=1e-12)
    assert d[8] == pytest.approx(min(0.1, abs(np.linalg.norm(between - sphere.center) - sphere.radius)))


def test_sample_primitive_points_lie_on_the_sphere_and_weigh_its_area():
    mesh, sphere = _icosphere(3)
    p, w = sample_primitive(sphere, mesh, 20_000, rng=0)
    np.testing.assert_allclose(np.linalg.norm(p - sphere.center, axis=1), sphere.radius, rtol=1e-13)
    assert w.sum() == pytest.approx(4 * math.pi * sphere.radius**2, rel=0.005)
    p2, w2 = sample_primitive(sphere, mesh, 500, rng=0, region="full")
    assert len(p2) == 500 and w2.sum() == pytest.approx(4 * math.pi * sphere.radius**2, rel=1e-12)


def test_surface_samples_are_area_uniform_on_the_faces_and_seeded():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 5], [3, 0, 5], [0, 2, 5]], float)  # areas 0.5, 3
    f = np.array([[0, 1, 2], [3, 4, 5]])
    p, face = surface_samples(v, f, 40_000, rng=9)
    share = 0.5 / 3.5
    assert abs((face == 0).mean() - share) <= 5 * math.sqrt(share * (1 - share) / 40_000)
    assert point_to_mesh_distance(p[face == 0], v, f[[0]]).max() <= 1e-15
    assert point_to_mesh_distance(p[face == 1], v, f[[1]]).max() <= 1e-15
    np.testing.assert_array_equal(surface_samples(v, f, 100, rng=9)[0], surface_samples(v, f, 100, rng=9)[0])


def test_bad_input_raises_value_error_naming_it():
    mesh, simp = _scene_model()
    other, _ = _icosphere(2)
    with pytest.raises(ValueError, match="samples"):
        hausdorff(mesh, simp, samples=0)
    with pytest.raises(ValueError, match="region"):
        hausdorff(mesh, simp, region="cap")
    with pytest.raises(ValueError, match="not made from this mesh"):
        hausdorff(other, simp)
    with pytest.raises(ValueError, match="points"):
        point_to_mesh_distance(np.zeros((3, 2)), mesh.vertices, mesh.faces)
    with pytest.raises(ValueError, match="zero area"):
        surface_samples(np.zeros((3, 3)), [[0, 1, 2]], 10)

    class Wedge(Sphere):
        kind = "wedge"  # a kind without an error model

    with pytest.raises(ValueError, match="wedge"):
        hausdorff(mesh, simplify(mesh, [Wedge((0, 0, 0), 1.0, faces=[0])]))


def test_primitive_without_faces_has_no_patch():
    mesh, simp = _scene_model()
    bare = Sphere((0, 0, 0), 1.0)  # as read back from an OBJ line
    rep = hausdorff(mesh, simplify(mesh, [bare]))
    assert rep.primitives[0].n_faces == 0 and math.isnan(rep.primitives[0].hausdorff)
    assert rep.hausdorff == 0.0
    assert json.loads(json.dumps(rep.as_dict(), allow_nan=False))["primitives"][0]["hausdorff"] is None


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_brute_force_agrees_on_a_real_shape(shared_models):
    from houghcore.io.load import load_mesh

    cow = load_mesh(shared_models / "cow.obj")
    lo, hi = cow.bounds
    rng = np.random.default_rng(0)
    pts = np.concatenate(
        [
            lo + rng.random((200, 3)) * (hi - lo),
            surface_samples(cow.vertices, cow.faces, 100, 1)[0] + rng.normal(scale=1e-3 * cow.diagonal, size=(100, 3)),
        ]
    )
    d = point_to_mesh_distance(pts, cow.vertices, cow.faces)
    np.testing.assert_allclose(d, _brute(pts, cow.vertices, cow.faces), rtol=0, atol=1e-12)

"""Torus detection (houghcore.detectors.torus.detector) and the torus primitive.

The synthetic tori's vertices lie exactly on their tori, so a clean torus, a fillet band or
a groove is recovered to fit precision (centre within 1e-6 of r, axis within 1e-4 degrees,
radii within 1e-6 relative); with vertex noise of 1 % of r the centre is within 2 % of r, the
axis within 1 degree, R within 1 % and r within 3 %.
"""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors._curvature import principal_curvatures
from houghcore.detectors.engine import run
from houghcore.detectors.torus.detector import TorusOptions, find_tori
from houghcore.detectors.torus.fit import fit_torus_points
from houghcore.io.load import from_arrays, load_mesh
from houghcore.kinds import Torus
from houghcore.model.patches import sample_primitive
from houghcore.model.text import parse_primitive_line
from houghcore.parameters import Parameters, all_kinds
from houghcore.vote.normals import face_frames

AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
C0 = np.array([0.1, 0.2, 0.3])


def _find(scene, **kw):
    return find_tori(scene.vertices, scene.faces, face_frames(scene.vertices, scene.faces), **kw)


def _errors(t, center, axis, big, small):
    """(centre offset / r, axis degrees, |dR| / R, |dr| / r)."""
    ang = np.degrees(np.arccos(min(1.0, abs(t.axis @ axis))))
    return (
        np.linalg.norm(t.center - center) / small,
        ang,
        abs(t.major_radius - big) / big,
        abs(t.minor_radius - small) / small,
    )


@pytest.mark.parametrize(
    "big, small, tube_range, inward",
    [
        (1.0, 0.3, (0, 360), False),  # a whole torus (an O-ring)
        (1.0, 0.3, (0, 90), False),  # the fillet of a boss's top edge
        (1.0, 0.2, (90, 270), True),  # a groove
        (0.6, 0.4, (0, 360), False),  # a fat ring
    ],
    ids=["torus", "fillet", "groove", "fat"],
)
def test_a_clean_torus_is_recovered_exactly(big, small, tube_range, inward):
    tube = 24 if tube_range == (0, 360) else 8
    scene = S.combine(S.torus(C0, big, small, 64, tube, AXIS, tube_range=tube_range, inward=inward))
    fits = _find(scene)
    assert len(fits) == 1
    t = fits[0].torus
    errs = _errors(t, C0, AXIS, big, small)
    assert max(errs) < 1e-4 and errs[0] < 1e-6 and errs[2] < 1e-6 and errs[3] < 1e-6, errs
    assert len(t.faces) == len(scene.faces)


def test_a_noisy_torus_is_recovered_within_the_noise():
    scene = S.add_noise(S.combine(S.torus(C0, 1.0, 0.3, 64, 24, AXIS)), 0.01 * 0.3, rng=2)
    fits = _find(scene)
    assert fits
    t = max(fits, key=lambda f: len(f.faces)).torus
    d_c, d_a, d_big, d_small = _errors(t, C0, AXIS, 1.0, 0.3)
    assert d_c < 0.02 and d_a < 1.0 and d_big < 0.01 and d_small < 0.03, (d_c, d_a, d_big, d_small)
    assert len(t.faces) >= 0.9 * len(scene.faces)


def test_a_moved_torus_moves_its_fit():
    scene = S.combine(S.torus(C0, 1.0, 0.3, 64, 24, AXIS))
    R = S.random_rotation(5)
    s, shift = 0.01, np.array([-300.0, 40.0, 1000.0])
    moved = S.transform(scene, scale=s, rotation=R, translation=shift)
    t = _find(moved)[0].torus
    errs = _errors(t, s * R @ C0 + shift, R @ AXIS, s * 1.0, s * 0.3)
    assert max(errs) < 1e-4 and errs[0] < 1e-5, errs
    assert len(t.faces) == len(scene.faces)


def test_the_torus_is_found_among_boxes_cylinders_spheres_and_cones_and_nothing_else():
    scene = S.combine(
        S.torus((0, 3, 0), 1.0, 0.3, 64, 24),
        S.box((0, 0, 0), (1, 1, 1), 3),
        S.icosphere((-3, 0, 0), 1.0, 3),
        S.cone((3, 0, 0), 30.0, 0.5, 2.0, 48, 8, AXIS),
        *S.closed_cylinder((0, -3, 0), 0.5, 2.0, 48, 8),
    )
    fits = _find(scene)
    assert len(fits) == 1
    assert set(scene.labels[fits[0].faces].tolist()) == {0} and len(fits[0].faces) == len(scene.faces_of(0))


@pytest.mark.parametrize(
    "scene",
    [
        S.combine(S.icosphere((0, 0, 0), 1.0, 4)),
        S.combine(S.uv_sphere((0, 0, 0), 1.0)),
        S.combine(S.sphere_cap((0, 0, 0), 1.0, 4, min_z=0.3)),
        S.weld(S.combine(*S.closed_cylinder((0, 0, 0), 0.5, 2.0, 48, 8, AXIS))),
        S.weld(S.combine(*S.capsule((0, 0, 0), 0.5, 2.0, 48, 8, 8, AXIS))),
        S.combine(S.cone((0, 0, 0), 30.0, 0.5, 2.0, 48, 8, AXIS)),
        S.combine(S.box((0, 0, 0), (1, 2, 1), 3)),
    ],
    ids=["icosphere", "uv-sphere", "cap", "cylinder", "capsule", "cone", "box"],
)
def test_no_torus_on_spheres_cylinders_cones_or_planes(scene):
    assert _find(scene) == []


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_takes_the_torus_whole_within_the_budget():
    scene = S.combine(S.torus(C0, 1.0, 0.3, 64, 24, AXIS))
    result = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=all_kinds()))
    assert [p.kind for p in result.primitives] == ["torus"]
    assert len(result.primitives[0].faces) == len(scene.faces)
    assert result.steps[0].error <= result.budget


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_real_torus_part_is_one_torus(shared_models):
    """shared/models/cad/torus.STL: a triangle soup of 8,700 faces, 3 x 3 x 1 (R = 1, r = 0.5)."""
    mesh = load_mesh(shared_models / "cad" / "torus.STL")
    result = run(mesh, Parameters(kinds=all_kinds()))
    assert [p.kind for p in result.primitives] == ["torus"]
    t = result.primitives[0]
    assert len(t.faces) == mesh.n_faces
    lo, hi = np.asarray(mesh.vertices).min(axis=0), np.asarray(mesh.vertices).max(axis=0)
    assert np.allclose(t.center, 0.5 * (lo + hi), atol=1e-3)
    assert t.major_radius == pytest.approx(1.0, abs=5e-3) and t.minor_radius == pytest.approx(0.5, abs=5e-3)
    assert abs(t.axis @ np.array([0.0, 0.0, 1.0])) > np.cos(np.radians(0.5))
    assert result.steps[0].error <= result.budget


def test_the_obj_line_round_trips_and_the_dict_has_the_parameters():
    t = Torus(C0, 3 * AXIS, 1.25, 0.25, [5, 4], info={"rms": 0.0})
    assert np.allclose(t.axis, AXIS)
    back = parse_primitive_line(t.obj_line("%.17g"))
    assert isinstance(back, Torus)
    assert np.allclose(back.center, C0) and np.allclose(back.axis, AXIS)
    assert (back.major_radius, back.minor_radius) == pytest.approx((1.25, 0.25))
    assert t.obj_line().startswith("#torus ") and len(t.obj_line().split()) == 9
    assert t.bytes == len(t.obj_line())
    d = t.as_dict()
    assert d["kind"] == "torus" and d["center"] == pytest.approx(list(C0)) and d["faces"] == [4, 5]
    assert d["axis_direction"] == pytest.approx(list(AXIS))
    assert (d["major_radius"], d["minor_radius"]) == (1.25, 0.25) and d["rms"] == 0.0
    assert parse_primitive_line("#torus 0 0 0 0 0 1 1") is None
    assert parse_primitive_line("#torus 0 0 0 0 0 1 1 -1") is None


@pytest.mark.parametrize(
    "bad", [dict(major_radius=0.0), dict(minor_radius=-1.0), dict(axis=(0, 0, 0)), dict(center=(0, np.inf, 0))]
)
def test_invalid_tori_are_refused(bad):
    with pytest.raises(ValueError):
        Torus(**(dict(center=(0, 0, 0), axis=(0, 0, 1), major_radius=1.0, minor_radius=0.2) | bad))


def test_distance_tessellation_and_error_model_agree():
    t = Torus(C0, AXIS, 1.0, 0.3, np.arange(3))
    v, _ = t.tessellate()
    assert t.distance(v).max() < 1e-12
    assert t.distance(C0[None])[0] == pytest.approx(np.hypot(1.0, 0.0) - 0.3)
    pts, w = sample_primitive(t, None, 20000, 0, region="full")
    assert t.distance(pts).max() < 1e-12 and w.sum() == pytest.approx(4 * np.pi**2 * 0.3)
    scene = S.combine(S.torus(C0, 1.0, 0.3, 128, 48, AXIS))
    patch = Torus(C0, AXIS, 1.0, 0.3, np.arange(len(scene.faces)))
    pts, w = sample_primitive(patch, from_arrays(scene.vertices, scene.faces), 20000, 0)
    assert patch.distance(pts).max() < 1e-9
    assert w.sum() == pytest.approx(4 * np.pi**2 * 0.3, rel=0.01)


def test_principal_curvatures_of_a_torus():
    """The tube's curvature 1 / r everywhere (outward normals), within 10 % (the estimate
    from face centroids and normals is biased low on a faceted tube: a seed only)."""
    part = S.torus((0, 0, 0), 1.0, 0.3, 128, 48)
    fr = face_frames(part.vertices, part.faces)
    kap, _ = principal_curvatures(fr.centroids, fr.normals)
    tube = kap[np.arange(len(kap)), np.argmax(np.abs(kap - 1 / 0.3) < 0.1 / 0.3, axis=1)]
    assert np.median(np.abs(tube - 1 / 0.3)) < 0.1 / 0.3


def test_fit_torus_points_is_exact_on_exact_points():
    v = S.torus(C0, 1.0, 0.3, 32, 12, AXIS).vertices
    c, a, big, small, rms = fit_torus_points(v, init=(C0 + 0.03, AXIS + 0.05, 0.95, 0.33))
    assert np.allclose(c, C0, atol=1e-8) and abs(a @ AXIS) > 1 - 1e-12
    assert (big, small) == pytest.approx((1.0, 0.3), abs=1e-9) and rms < 1e-9


def test_options_are_checked():
    with pytest.raises(ValueError):
        TorusOptions(neighbours=0)
    with pytest.raises(ValueError):
        TorusOptions(min_major=-1.0)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_takes_a_fillet_as_a_torus():
    """A cylinder whose top edge is rounded: wall, quarter-torus fillet, two caps. The fillet's
    first ring (15 degrees off the wall) lies within the budget of the cylinder, which pays
    more and takes it; the torus takes the rest of the fillet."""
    scene = S.weld(S.combine(*S.filleted_cylinder((0, 0, 0), 0.5, 2.0, 0.15, 48, 8, 6, AXIS)))
    result = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=all_kinds()))
    assert sorted(p.kind for p in result.primitives) == ["cylinder", "plane", "plane", "torus"]
    t = next(p for p in result.primitives if p.kind == "torus")
    cyl = next(p for p in result.primitives if p.kind == "cylinder")
    fillet = set(scene.faces_of(1).tolist())
    assert set(t.faces.tolist()) <= fillet and len(t.faces) >= 0.8 * len(fillet)
    assert fillet <= set(t.faces.tolist()) | set(cyl.faces.tolist())
    errs = _errors(t, AXIS * (1.0 - 0.15), AXIS, 0.5 - 0.15, 0.15)
    assert max(errs) < 1e-4, errs


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_an_o_ring_beside_a_chamfered_part_round_trips_through_the_obj(tmp_path):
    """Coaxial in direction but apart in space: the small chamfer is read apart from the big
    torus; every primitive line is read back from the written OBJ."""
    from houghcore.io.export import read_obj_primitives, write_obj
    from houghcore.pipeline import simplify

    scene = S.weld(
        S.combine(
            S.torus((0, 0, 0), 1.0, 0.3, 64, 24, AXIS), *S.chamfered_cylinder((3, 0, 0), 0.5, 2.0, 0.1, 48, 8, AXIS)
        )
    )
    mesh = from_arrays(scene.vertices, scene.faces)
    result = run(mesh, Parameters(kinds=all_kinds()))
    assert sorted(p.kind for p in result.primitives) == ["cone", "cylinder", "plane", "plane", "torus"]
    for kind, label in (("torus", 0), ("cone", 2)):
        p = next(q for q in result.primitives if q.kind == kind)
        assert set(scene.labels[p.faces].tolist()) == {label} and len(p.faces) == len(scene.faces_of(label))
    simp = simplify(mesh, result.primitives)
    write_obj(tmp_path / "out.obj", simp.vertices, simp.faces, primitives=simp.primitives)
    back = read_obj_primitives(tmp_path / "out.obj")
    assert [p.kind for p in back] == [p.kind for p in result.primitives]
    t = next(p for p in back if p.kind == "torus")
    assert (t.major_radius, t.minor_radius) == pytest.approx((1.0, 0.3), abs=1e-6)


def _corner_tori(parts):
    """The rounded plate's corner tori: (faces, centre) of each (its last four parts)."""
    scene = S.weld(S.combine(*parts))
    return scene, [
        (set(scene.faces_of(i).tolist()), np.asarray(parts[i].center)) for i in range(len(parts) - 4, len(parts))
    ]


@pytest.mark.parametrize("sections, tube", [(6, 4), (8, 6)])
def test_the_rounded_corners_of_a_plate_are_tori_beside_straight_fillets_of_their_tube(sections, tube):
    """Four quarter tori round the corners of a plate's filleted bottom edge, joined by straight
    fillets of the same tube radius, each one long strip across (as a CAD export writes them):
    the strips' curvatures and lines weigh no more than a face's, so every corner comes out,
    exactly (its vertices lie on it), and no torus takes a face of another surface."""
    parts = S.rounded_plate(sections=sections, tube=tube)
    scene, corners = _corner_tori(parts)
    fits = _find(scene)
    assert len(fits) == 4
    for faces, center in corners:
        t = next(f.torus for f in fits if np.linalg.norm(f.torus.center - center) < 0.06)
        errs = _errors(t, center, np.array([0.0, 0.0, 1.0]), 0.19, 0.06)
        assert max(errs) < 1e-4, errs
        assert set(t.faces.tolist()) <= faces and len(t.faces) >= 0.8 * len(faces)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_replaces_a_plates_rounded_corners_by_tori():
    """At a budget the corners' facets meet (0.05 % of the diagonal: their sagitta is below it),
    the engine takes the four corner tori under both objectives."""
    scene, corners = _corner_tori(S.rounded_plate(sections=6, tube=4))
    mesh = from_arrays(scene.vertices, scene.faces)
    for objective in ("bytes", "coverage"):
        result = run(mesh, Parameters(kinds=all_kinds(), max_error=5e-4, objective=objective))
        tori = [p for p in result.primitives if p.kind == "torus"]
        assert len(tori) == 4, objective
        for faces, center in corners:
            t = next(t for t in tori if np.linalg.norm(t.center - center) < 0.06)
            assert set(t.faces.tolist()) <= faces
            assert abs(t.major_radius - 0.19) < 1e-6 and abs(t.minor_radius - 0.06) < 1e-6

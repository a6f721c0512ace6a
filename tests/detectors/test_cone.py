"""Cone detection (houghcore.detectors.cone.detector) and the cone primitive.

The synthetic cones' vertices lie exactly on their cones, so a clean cone is recovered to
fit precision (apex within 1e-6 of the radius, axis within 1e-4 degrees, half-angle within
1e-6 rad); with vertex noise of 0.5 % of the mean radius the apex is within 3 % of it, the
axis within 1 degree and the half-angle within 0.5 degrees.
"""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.cone.detector import ConeOptions, find_cones
from houghcore.detectors.cone.fit import fit_cone_points
from houghcore.detectors.engine import run
from houghcore.io.load import from_arrays
from houghcore.kinds import Cone
from houghcore.model.patches import sample_primitive
from houghcore.model.text import parse_primitive_line
from houghcore.parameters import Parameters, all_kinds
from houghcore.vote.normals import face_frames

AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
APEX = np.array([0.1, 0.2, 0.3])


def _find(scene, **kw):
    return find_cones(scene.vertices, scene.faces, face_frames(scene.vertices, scene.faces), **kw)


def _errors(cone, apex, axis, alpha, size):
    """(apex offset / size, axis degrees, half-angle degrees)."""
    ang = np.degrees(np.arccos(min(1.0, cone.axis @ axis)))
    return np.linalg.norm(cone.apex - apex) / size, ang, abs(np.degrees(cone.half_angle - alpha))


def _best(fits, faces):
    truth = set(np.asarray(faces).tolist())
    return max(fits, key=lambda f: len(truth & set(f.faces.tolist())), default=None)


@pytest.mark.parametrize(
    "half_angle, t0, t1, inward",
    [(30.0, 0.5, 2.0, False), (45.0, 0.2, 0.6, True), (12.0, 1.0, 3.0, False), (75.0, 0.1, 0.4, False)],
)
def test_a_clean_cone_is_recovered_exactly(half_angle, t0, t1, inward):
    part = S.cone(APEX, half_angle, t0, t1, 48, 8, AXIS, inward=inward)
    scene = S.combine(part)
    fits = _find(scene)
    assert len(fits) == 1
    c = fits[0].cone
    size = t1 * np.tan(np.radians(half_angle))
    d_apex, d_axis, d_alpha = _errors(c, APEX, AXIS, np.radians(half_angle), size)
    assert d_apex < 1e-6 and d_axis < 1e-4 and d_alpha < 1e-6, (d_apex, d_axis, d_alpha)
    assert c.t0 == pytest.approx(t0, abs=1e-6 * t1) and c.t1 == pytest.approx(t1, abs=1e-6 * t1)
    assert len(c.faces) == len(scene.faces)
    assert c.info["rms"] < 1e-9 and c.info["arc"] > 350


def test_a_noisy_cone_is_recovered_within_the_noise():
    part = S.cone(APEX, 30.0, 0.5, 2.0, 48, 8, AXIS)
    mean_r = 1.25 * np.tan(np.radians(30.0))
    scene = S.add_noise(S.combine(part), 0.005 * mean_r, rng=1)
    fits = _find(scene)
    best = _best(fits, scene.faces_of(0))
    d_apex, d_axis, d_alpha = _errors(best.cone, APEX, AXIS, np.radians(30.0), mean_r)
    assert d_apex < 0.03 and d_axis < 1.0 and d_alpha < 0.5, (d_apex, d_axis, d_alpha)
    assert len(best.faces) >= 0.9 * len(scene.faces)


def test_a_moved_cone_moves_its_fit():
    """Rotated, scaled and translated far from the origin: the fit follows the motion."""
    scene = S.combine(S.cone(APEX, 30.0, 0.5, 2.0, 48, 8, AXIS))
    R = S.random_rotation(3)
    s, t = 7.0, np.array([120.0, -40.0, 15.0])
    moved = S.transform(scene, scale=s, rotation=R, translation=t)
    c = _find(moved)[0].cone
    d_apex, d_axis, d_alpha = _errors(c, s * R @ APEX + t, R @ AXIS, np.radians(30.0), s * 2 * np.tan(np.radians(30)))
    assert d_apex < 1e-6 and d_axis < 1e-4 and d_alpha < 1e-6, (d_apex, d_axis, d_alpha)
    base = _find(scene)[0].cone
    assert c.t1 == pytest.approx(s * base.t1, rel=1e-6) and len(c.faces) == len(base.faces)


def test_the_cone_is_found_among_boxes_cylinders_and_spheres_and_nothing_else():
    scene = S.combine(
        S.cone((3, 0, 0), 30.0, 0.5, 2.0, 48, 8, AXIS),
        S.box((0, 0, 0), (1, 2, 1), 3),
        S.icosphere((-3, 0, 0), 1.0, 3),
        *S.closed_cylinder((0, -3, 0), 0.5, 2.0, 48, 8, AXIS),
    )
    fits = _find(scene)
    assert len(fits) == 1
    assert set(scene.labels[fits[0].faces].tolist()) == {0}
    assert len(fits[0].faces) == len(scene.faces_of(0))


@pytest.mark.parametrize(
    "scene",
    [
        S.combine(S.icosphere((0, 0, 0), 1.0, 4)),
        S.combine(S.uv_sphere((0, 0, 0), 1.0)),
        S.weld(S.combine(*S.closed_cylinder((0, 0, 0), 0.5, 2.0, 48, 8, AXIS))),
        S.combine(S.box((0, 0, 0), (1, 2, 1), 3), S.box((2, 0, 0), (1, 1, 1), 2)),
        S.combine(S.plane_sheet((0, 0, 0), (2, 2), (12, 12), AXIS)),
    ],
    ids=["icosphere", "uv-sphere", "closed-cylinder", "boxes", "plane"],
)
def test_no_cone_on_spheres_cylinders_or_planes(scene):
    assert _find(scene) == []


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_takes_no_cone_on_a_capsule():
    """One ring of a latitude-longitude hemisphere is exactly a frustum (the detector may see
    it), but the sphere that holds every ring pays more: the engine takes spheres."""
    scene = S.weld(S.combine(*S.capsule((0, 0, 0), 0.5, 2.0, 48, 8, 8, AXIS)))
    result = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=all_kinds()))
    assert sorted(p.kind for p in result.primitives) == ["cylinder", "sphere", "sphere"]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_takes_the_cone_whole_within_the_budget():
    scene = S.combine(S.cone(APEX, 30.0, 0.5, 2.0, 48, 8, AXIS))
    result = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=all_kinds()))
    assert [p.kind for p in result.primitives] == ["cone"]
    assert len(result.primitives[0].faces) == len(scene.faces)
    assert result.steps[0].error <= result.budget


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_engine_takes_a_chamfer_as_a_cone():
    scene = S.weld(S.combine(*S.chamfered_cylinder((0, 0, 0), 0.5, 2.0, 0.1, 48, 8, AXIS)))
    result = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=all_kinds()))
    kinds = sorted(p.kind for p in result.primitives)
    assert kinds == ["cone", "cylinder", "plane", "plane"]
    cone = next(p for p in result.primitives if p.kind == "cone")
    assert set(scene.labels[cone.faces].tolist()) == {1} and len(cone.faces) == len(scene.faces_of(1))
    assert np.degrees(cone.half_angle) == pytest.approx(45.0, abs=1e-6)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("radius", [0.06, 0.015])
def test_every_countersink_of_a_plate_is_a_cone(radius):
    """Eight countersinks (one ring of 32 facets each, 45 degrees) on the bores of a plate,
    all about axes along z, the apex histogram's bin coarser than a countersink is tall
    (the smaller, the coarser). The cone step alone, on the countersinks' faces, finds
    every one; the engine on the whole plate takes each whole, with its apex and angle, the
    bores as cylinders."""
    holes = [(-0.6 + 0.4 * i, -0.3 + 0.6 * j, radius) for j in range(2) for i in range(4)]
    parts, truths = S.countersunk_plate(holes)
    scene = S.weld(S.combine(*parts))
    sinks = np.isin(scene.labels, [i for i, p in enumerate(scene.parts) if p.kind == "cone"])
    assert len(find_cones(scene.vertices, scene.faces, face_frames(scene.vertices, scene.faces), active=sinks)) == len(
        truths
    )
    result = run(
        from_arrays(scene.vertices, scene.faces, number_format="%.9g"),
        Parameters(kinds=("plane", "cylinder", "cone"), max_error=0.001),
    )
    cones = [p for p in result.primitives if p.kind == "cone"]
    assert sorted(p.kind for p in result.primitives).count("cylinder") == len(holes)
    assert len(cones) == len(truths)
    for apex, alpha in truths:
        near = [c for c in cones if np.linalg.norm(c.apex - apex) < 1e-3 * radius]
        assert len(near) == 1, apex
        assert near[0].half_angle == pytest.approx(alpha, abs=1e-6) and len(near[0].faces) == 64


def test_a_narrow_taper_is_one_cone():
    """A taper of 9 degrees: its normals lie inside the cylinder band (10 degrees), and
    strips of it fit cylinders about tilted axes; the engine takes it whole, as one cone."""
    taper = S.weld(S.combine(S.cone(half_angle=9.0, t0=4.0, t1=6.0, sections=48, rings=4)))
    result = run(from_arrays(taper.vertices, taper.faces), Parameters(kinds=all_kinds()))
    assert [p.kind for p in result.primitives] == ["cone"] and len(result.primitives[0].faces) == len(taper.faces)


def test_the_obj_line_round_trips_and_the_dict_has_the_parameters():
    cone = Cone(APEX, -AXIS * 2, np.radians(25.0), 0.25, 1.5, [3, 1, 2], info={"votes": 1.0})
    assert np.allclose(cone.axis, -AXIS)
    back = parse_primitive_line(cone.obj_line("%.17g"))
    assert isinstance(back, Cone)
    assert np.allclose(back.apex, cone.apex) and np.allclose(back.axis, cone.axis)
    assert (back.half_angle, back.t0, back.t1) == pytest.approx((cone.half_angle, cone.t0, cone.t1))
    assert cone.obj_line().startswith("#cone ") and len(cone.obj_line().split()) == 10
    assert cone.bytes == len(cone.obj_line())
    d = cone.as_dict()
    assert d["kind"] == "cone" and d["apex"] == pytest.approx(list(APEX)) and d["faces"] == [1, 2, 3]
    assert d["axis_direction"] == pytest.approx(list(-AXIS)) and d["half_angle"] == pytest.approx(np.radians(25.0))
    assert d["votes"] == 1.0
    assert parse_primitive_line("#cone 1 2 3") is None


@pytest.mark.parametrize(
    "bad",
    [
        dict(half_angle=0.0),
        dict(half_angle=np.pi / 2),
        dict(t0=-0.1),
        dict(t0=2.0, t1=1.0),
        dict(axis=(0, 0, 0)),
        dict(apex=(np.nan, 0, 0)),
    ],
)
def test_invalid_cones_are_refused(bad):
    kw = dict(apex=(0, 0, 0), axis=(0, 0, 1), half_angle=0.3, t0=0.0, t1=1.0) | bad
    with pytest.raises(ValueError):
        Cone(**kw)


def test_distance_tessellation_and_error_model_agree():
    cone = Cone(APEX, AXIS, np.radians(30.0), 0.5, 2.0, np.arange(10))
    v, f = cone.tessellate(64, 4)
    assert cone.distance(v).max() < 1e-12
    # a point on the axis beyond the rim: the nearest point is on the top rim
    top = APEX + 2.0 * AXIS
    assert cone.distance(APEX + 3.0 * AXIS) == pytest.approx(np.hypot(1.0, 2.0 * np.tan(np.radians(30))))
    assert cone.distance(top) == pytest.approx(2.0 * np.tan(np.radians(30)) * np.cos(np.radians(30)))
    pts, w = sample_primitive(cone, None, 20000, 0, region="full")
    assert cone.distance(pts).max() < 1e-12
    area = np.pi * np.sin(np.radians(30)) * ((2.0 / np.cos(np.radians(30))) ** 2 - (0.5 / np.cos(np.radians(30))) ** 2)
    assert w.sum() == pytest.approx(area)
    scene = S.combine(S.cone(APEX, 30.0, 0.5, 2.0, 96, 16, AXIS))
    mesh = from_arrays(scene.vertices, scene.faces)
    patch = Cone(APEX, AXIS, np.radians(30.0), 0.5, 2.0, np.arange(len(scene.faces)))
    pts, w = sample_primitive(patch, mesh, 20000, 0)
    assert patch.distance(pts).max() < 1e-9
    assert w.sum() == pytest.approx(area, rel=0.01)


def test_fit_cone_points_is_exact_on_exact_points():
    v = S.cone(APEX, 20.0, 1.0, 2.0, 24, 4, AXIS).vertices
    apex, axis, alpha, rms = fit_cone_points(v, init=(APEX + 0.05, AXIS + 0.05, np.radians(22.0)))
    assert np.allclose(apex, APEX, atol=1e-8) and axis @ AXIS > 1 - 1e-12
    assert alpha == pytest.approx(np.radians(20.0), abs=1e-9) and rms < 1e-9


def test_options_are_checked():
    with pytest.raises(ValueError):
        ConeOptions(min_angle=50.0, max_angle=40.0)
    with pytest.raises(ValueError):
        ConeOptions(band=-1.0)


def test_countersinks_are_found_among_coarse_frusta_of_their_angle():
    """Two countersinks beside four coarse frusta (six big facets each) whose normals make the
    same angle with the axis: the facets' long lines cross everywhere in the Hough across the
    axis, but each line weighs at most a median face, so both countersinks come out, exactly
    (their vertices lie on them), and no facet is taken."""
    parts, cones = S.countersunk_plate([(-0.5, 0.0, 0.1), (0.5, 0.0, 0.1)])
    sinks = [p for p in parts if p.kind == "cone"]
    clutter = [
        S.cone(apex=(x, y, -1.0), half_angle=45.0, t0=0.6, t1=1.0, sections=6, rings=1)
        for x, y in [(-1.6, 1.2), (1.6, 1.2), (0.0, -1.4), (1.6, -1.2)]
    ]
    scene = S.combine(*sinks, *clutter)
    fits = _find(scene)
    assert len(fits) == 2
    for i, (apex, alpha) in enumerate(cones):
        c = next(f.cone for f in fits if np.linalg.norm(f.cone.apex - apex) < 0.05)
        assert np.linalg.norm(c.apex - apex) < 1e-6 and abs(c.half_angle - alpha) < 1e-6
        assert set(c.faces.tolist()) == set(scene.faces_of(i).tolist())

"""The B-rep parts: every triangle's recorded surface is the true one, each part has the
surfaces it was built with, and the welded mesh is a closed solid of the part's genus."""

import math
import subprocess
import sys
from collections import Counter

import numpy as np
import pytest

from houghcore.assess.segmentation import score_labelled
from houghcore.synthetic import brep

#: Every test makes parts in the kernel: importing build123d and OpenCascade takes 2 s alone.
pytestmark = pytest.mark.slow

#: The Euler characteristic of each part's surface, V - E + F: 2 - 2 g for a body of genus g
#: (its through holes: the plate's 3, the bracket's bore and slot, the flange's bore and 8 bolt
#: holes), summed over its bodies (the bearing's 2 rings, each of genus 1, and 8 balls).
EULER = {
    "plate_holes": -4,
    "bracket": -2,
    "bushing": 0,
    "filleted_block": 2,
    "boss_block": 0,
    "turned_shaft": 2,
    "pocket_plate": 2,
    "grip": 0,
    "pipe_elbow": 0,
    "hex_nut": 0,
    "hex_bolt": 2,
    "flange": -16,
    "washer": 0,
    "ball_bearing": 16,
}
TESSELLATIONS = {"fine": brep.FINE, "coarse": brep.COARSE}
_MADE: dict = {}


def _part(name, tess):
    if (name, tess) not in _MADE:
        solid = brep.build(name)
        _MADE[name, tess] = (solid, brep.tessellate(solid, *TESSELLATIONS[tess], name=name))
    return _MADE[name, tess]


CASES = [(n, t) for n in brep.PARTS for t in TESSELLATIONS]


@pytest.mark.parametrize("name,tess", CASES)
def test_every_triangle_lies_on_its_recorded_surface(name, tess):
    solid, part = _part(name, tess)
    tri = part.vertices[part.faces]
    for j, surface in enumerate(part.surfaces):
        on = tri[part.face_surface == j]
        assert len(on) > 0
        # the mesher's nodes are points of the surface; a triangle's centroid is off it by its
        # chord, which the linear deflection bounds
        if surface.kind != "other":
            assert brep.distance(surface, on.reshape(-1, 3)).max() < 1e-9 * part.diagonal
            assert brep.distance(surface, on.mean(axis=1)).max() <= part.deflection
            continue
        # an ``other`` surface, as the kernel projects (400 triangles of it): BRepMesh controls
        # the chord of a freeform face approximately (the grip's, fine: 1.4 deflections)
        (face,) = surface.faces
        on = on[np.random.default_rng(0).choice(len(on), min(len(on), 400), replace=False)]
        assert brep.face_distance(solid, face, on.reshape(-1, 3)).max() < 1e-9 * part.diagonal
        assert brep.face_distance(solid, face, on.mean(axis=1)).max() <= 2 * part.deflection


@pytest.mark.parametrize("name", list(brep.PARTS))
def test_the_recorded_parameters_measure_distance_as_the_kernel_does(name):
    """Points 1 % of the diagonal off each face: the distance by the recorded parameters is the
    kernel's projection onto the face's surface (the parameters are its exact ones)."""
    solid, part = _part(name, "coarse")
    rng = np.random.default_rng(0)
    for surface in part.surfaces:
        if surface.kind == "other":
            continue
        for face in surface.faces:
            corners = part.vertices[part.faces[part.face_id == face]].reshape(-1, 3)
            q = corners[rng.choice(len(corners), 8)] + rng.normal(size=(8, 3)) * 0.01 * part.diagonal / math.sqrt(3)
            assert brep.distance(surface, q) == pytest.approx(
                brep.face_distance(solid, face, q), abs=1e-9 * part.diagonal
            )


@pytest.mark.parametrize("name,tess", CASES)
def test_each_part_has_the_surfaces_it_was_built_with(name, tess):
    _, part = _part(name, tess)
    assert Counter(part.kinds) == Counter(brep.PARTS[name][1])
    assert part.face_surface.shape == part.face_id.shape == (len(part.faces),)
    for t in np.unique(part.face_id):  # each B-rep face is on one surface, which lists it
        (j,) = np.unique(part.face_surface[part.face_id == t])
        assert t in part.surfaces[j].faces


@pytest.mark.parametrize("name,tess", CASES)
def test_the_welded_mesh_is_a_closed_oriented_solid_of_the_parts_topology(name, tess):
    solid, part = _part(name, tess)
    f = part.faces
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    # every edge once in each direction: closed, manifold along its edges, consistently wound
    keys, counts = np.unique(directed, axis=0, return_counts=True)
    assert counts.max() == 1
    flipped = {tuple(e) for e in keys[:, ::-1].tolist()}
    assert flipped == {tuple(e) for e in keys.tolist()}
    v, e = len(np.unique(f)), len(keys) // 2
    assert v == len(part.vertices)
    assert v - e + len(f) == EULER[name]
    # outward: the signed volume is the solid's, within the deflection over the surface
    tri = part.vertices[f]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6
    area = sum(s.area for s in part.surfaces)
    assert abs(volume - solid.volume) <= part.deflection * area


def test_the_faces_of_one_geometric_surface_are_one_surface():
    _, part = _part("turned_shaft", "coarse")
    (body,) = [s for s in part.surfaces if s.kind == "cylinder" and math.isclose(s.parameters["radius"], 10)]
    assert len(body.faces) == 2  # the groove cuts the body in two faces
    assert len(part.surfaces) == len(np.unique(part.face_id)) - 1
    # the surface's area is the kernel's: the body's 40 long, less the groove's width 4 and the
    # chamfer's 1
    assert body.area == pytest.approx(2 * math.pi * 10 * (40 - 4 - 1), rel=1e-9)


def test_the_true_parameters_are_those_the_part_was_built_with():
    _, part = _part("boss_block", "coarse")
    (torus,) = [s.parameters for s in part.surfaces if s.kind == "torus"]
    assert torus["major_radius"] == pytest.approx(13) and torus["minor_radius"] == pytest.approx(3)
    assert torus["center"] == pytest.approx([0, 0, 13]) and torus["axis"] == pytest.approx([0, 0, 1])
    (cone,) = [s.parameters for s in part.surfaces if s.kind == "cone"]
    assert cone["half_angle"] == pytest.approx(math.pi / 4)
    assert cone["axis"] == pytest.approx([0, 0, -1])  # from the apex (above the boss) into the cone
    assert cone["apex"] == pytest.approx([0, 0, 25 + 8.5])  # the top's rim: r 8.5 at z 25
    radii = sorted(s.parameters["radius"] for s in part.surfaces if s.kind == "cylinder")
    assert radii == pytest.approx([4, 5, 5, 5, 5, 10])


def test_a_bspline_grip_is_other_and_left_out_of_type_accuracy():
    _, part = _part("grip", "coarse")
    (grip,) = [s for s in part.surfaces if s.kind == "other"]
    assert grip.parameters == {"type": "GeomAbs_SurfaceOfRevolution"}
    from types import SimpleNamespace

    analytic = [
        SimpleNamespace(kind=s.kind, faces=np.flatnonzero(part.face_surface == j))
        for j, s in enumerate(part.surfaces)
        if s.kind != "other"
    ]
    s = score_labelled(part, analytic)
    assert s.type_accuracy == 1.0  # every analytic surface under its kind; the grip counts for none
    assert s.surface_miou == pytest.approx(3 / 4)  # the grip unmatched


def test_the_truth_scores_one_against_itself():
    _, part = _part("filleted_block", "coarse")
    from types import SimpleNamespace

    truth = [
        SimpleNamespace(kind=s.kind, faces=np.flatnonzero(part.face_surface == j), **s.parameters)
        for j, s in enumerate(part.surfaces)
    ]
    s = score_labelled(part, truth)
    assert (s.surfaces, s.primitives) == (26, 26)
    assert s.surface_miou == s.abc_miou == s.type_accuracy == s.primitives_per_surface == 1.0
    assert s.radius_error == 0.0 and s.radius_pairs == 20  # 12 cylinders and 8 spheres


def test_the_chord_deviation_of_a_bore_is_its_sagitta():
    _, part = _part("bushing", "coarse")
    (j,) = [j for j, s in enumerate(part.surfaces) if s.kind == "cylinder" and math.isclose(s.parameters["radius"], 10)]
    on = np.unique(part.faces[part.face_surface == j])
    n = len(np.unique(np.round(np.arctan2(*part.vertices[on, :2].T), 9)))  # segments round the bore
    assert brep.chord_deviation(part)[j] == pytest.approx(10 * (1 - math.cos(math.pi / n)), rel=1e-9)
    assert np.nanmax(brep.chord_deviation(part)) <= part.deflection


def test_importing_the_module_needs_no_kernel():
    code = "import sys, houghcore.synthetic.brep\nprint(sorted(m for m in ('build123d', 'OCP') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stderr


#: Coarse parts of bores, bosses, half rounds, slot ends and chamfers (one row of long facets
#: each, cut deeper than the budget by their chords): issue 18's coarse facets.
COARSE_ROUND = ["bracket", "bushing"]


@pytest.mark.parametrize("name", COARSE_ROUND)
def test_a_coarse_export_gives_each_true_surface_as_one_primitive_under_coverage(name):
    """Under ``coverage`` at 0.1 % each true surface of a coarse export is one primitive of
    its kind taking all its triangles, its radius the true one within the budget; a
    cylinder's or a cone's facets are exact samples of its normals and its vertices lie on it,
    whatever the chord."""
    import houghcore as hc

    _, part = _part(name, "coarse")
    mesh = hc.from_arrays(part.vertices, part.faces)
    tol = 1e-3 * mesh.diagonal
    assert (brep.chord_deviation(part) > tol).any()  # some surface's chords leave it by more than the budget
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=1e-3)
    for j, surface in enumerate(part.surfaces):
        mine = np.flatnonzero(part.face_surface == j)
        holders = [p for p in res.primitives if np.isin(p.faces, mine).any()]
        assert [p.kind for p in holders] == [surface.kind], (j, surface.kind, [p.kind for p in holders])
        (p,) = holders
        assert set(np.asarray(p.faces).tolist()) == set(mine.tolist()), (j, surface.kind)
        if surface.kind == "cylinder":
            assert abs(p.radius - surface.parameters["radius"]) <= tol


#: Standard parts, as a parts library holds them, each at both tessellations: a pipe elbow's
#: bend (two tori wrapping round the tube, between concentric stubs), a nut's and a bolt's
#: chamfer cones (narrow where the hexagon cuts them), a flange's raised face (2 high on r 54)
#: and a washer's rims (short bands a sphere through their rims fits as well); and a coarse
#: ball bearing: balls whose widest triangles turn 33 to 48 degrees from the sphere at their
#: corners, and ring bores cut in two by the raceway groove (the fine one takes a minute).
STANDARD = [(n, t) for n in ("pipe_elbow", "hex_nut", "hex_bolt", "flange", "washer") for t in TESSELLATIONS] + [
    ("ball_bearing", "coarse")
]


@pytest.mark.parametrize("name,tess", STANDARD)
def test_a_standard_part_gives_each_true_surface_as_one_primitive_of_its_kind(name, tess):
    """Under ``coverage`` at 0.1 % each true surface is one primitive of its kind holding all
    its triangles, and no primitive holds triangles of two surfaces."""
    import houghcore as hc

    _, part = _part(name, tess)
    res = hc.detect(hc.from_arrays(part.vertices, part.faces), kinds="all", objective="coverage", max_error=1e-3)
    for j, surface in enumerate(part.surfaces):
        mine = np.flatnonzero(part.face_surface == j)
        holders = [p for p in res.primitives if np.isin(p.faces, mine).any()]
        assert [p.kind for p in holders] == [surface.kind], (j, surface.kind, [p.kind for p in holders])
        assert np.isin(mine, holders[0].faces).all()
    assert len(res.primitives) == len(part.surfaces)

"""The engine on machined parts made by mesh booleans, as a CAD program makes them
(:mod:`houghcore.synthetic._csg`): under the objective ``coverage`` every face is a primitive,
every bore, counterbore, drill point, countersink, chamfer and fillet is found as its own kind
on its own true surface, and the decoded model is within the issue's bounds (0.2 % of the
diagonal, 1 % of the area), wherever the part lies (turned, and 10 m from the origin) and
however finely it was exported (0.01 mm of chord, and a coarse 0.05 mm: a 1.5 mm chamfer is
then one band of facets, which a sphere fits as well as its cone)."""

import numpy as np
import pytest
import trimesh

from houghcore import synthetic as S
from houghcore.assess.error import compare_meshes
from houghcore.detectors.engine import run
from houghcore.io.decoded import decoded_model
from houghcore.io.load import from_arrays
from houghcore.kinds import Cone, Cylinder, Torus
from houghcore.parameters import Parameters, all_kinds
from houghcore.pipeline import simplify
from houghcore.vote.normals import face_frames

# mesh booleans (manifold3d) and the engine at the finest chord: 5-25 s a test
pytestmark = pytest.mark.slow

BUDGET = 1e-3
BUILDERS = {"bored_block": S.bored_block, "bearing_holder": S.bearing_holder, "sensor_housing": S.sensor_housing}
PLACEMENTS = {"as_made": (np.eye(3), np.zeros(3)), "turned_far": (S.random_rotation(7), np.array([1e4, -2e4, 5e3]))}
EXPORTS = {"fine": {}, "coarse": {"chord": 0.05}}


def _truth(feature, rotation, shift):
    """The feature as a primitive (its surface only: no faces) in the part's placement."""
    k, turn = feature["kind"], (lambda x: rotation @ np.asarray(x, float))
    none = np.zeros(0, np.int64)
    if k == "cylinder":
        return Cylinder(turn(feature["point"]) + shift, turn(feature["axis"]), feature["radius"], -1e9, 1e9, none)
    if k == "cone":
        return Cone(turn(feature["apex"]) + shift, turn(feature["axis"]), feature["half_angle"], 0.0, 1e9, none)
    return Torus(
        turn(feature["center"]) + shift, turn(feature["axis"]), feature["major_radius"], feature["minor_radius"], none
    )


def _faces_on(surface, mesh, frames, tol):
    """The faces on a true surface: every vertex on it and the normal along its own (either way)."""
    from houghcore.kinds import KINDS

    geometry = KINDS[surface.kind]
    on = (geometry.distance(surface, mesh.vertices) <= tol)[mesh.faces].all(axis=1)
    normal = geometry.normal(surface, frames.centroids)
    along = np.abs(np.einsum("ij,ij->i", normal, frames.normals)) >= np.cos(np.radians(30))
    return np.flatnonzero(on & along)


def _owners(part, mesh, result, rotation, shift):
    """Per ground-truth feature: the largest share of its faces' area one primitive holds,
    that primitive (None when the faces left hold it) and its largest distance to the
    feature's vertices (inf without one)."""
    frames = face_frames(mesh.vertices, mesh.faces)
    owner = np.full(mesh.n_faces, -1)
    for i, p in enumerate(result.primitives):
        owner[np.asarray(p.faces)] = i
    out = []
    for feature in part.features:
        faces = _faces_on(_truth(feature, rotation, shift), mesh, frames, 1e-6 * mesh.diagonal)
        assert len(faces), f"no face on {feature}"
        ids, area = np.unique(owner[faces], return_inverse=True)
        share = np.bincount(area, weights=frames.areas[faces]) / frames.areas[faces].sum()
        best = int(ids[np.argmax(share)])
        if best < 0:
            out.append((0.0, None, np.inf))
            continue
        prim = result.primitives[best]
        out.append((float(share.max()), prim, float(prim.distance(mesh.vertices[np.unique(mesh.faces[faces])]).max())))
    return out


@pytest.fixture(scope="module")
def made():
    cache = {}

    def get(name, placement, **kw):
        key = (name, placement, tuple(sorted(kw.items())))
        if key not in cache:
            part = BUILDERS[name](**kw)
            rotation, shift = PLACEMENTS[placement]
            mesh = from_arrays(part.part.vertices @ rotation.T + shift, part.part.faces)
            result = run(mesh, Parameters(kinds=all_kinds(), max_error=BUDGET, objective="coverage"))
            cache[key] = (part, mesh, result, rotation, shift)
        return cache[key]

    return get


@pytest.mark.parametrize("export", EXPORTS)
@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("name", BUILDERS)
def test_every_face_of_a_machined_part_is_a_primitive(made, name, placement, export):
    part, mesh, result, _, _ = made(name, placement, **EXPORTS[export])
    assert trimesh.Trimesh(part.part.vertices, part.part.faces, process=False).is_watertight
    assert not result.state.active.any(), f"{int(result.state.active.sum())} of {mesh.n_faces} faces left"


@pytest.mark.parametrize("export", EXPORTS)
@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("name", BUILDERS)
def test_every_curved_feature_is_one_primitive_of_its_kind_on_its_true_surface(made, name, placement, export):
    part, mesh, result, rotation, shift = made(name, placement, **EXPORTS[export])
    for feature, (share, prim, off) in zip(part.features, _owners(part, mesh, result, rotation, shift)):
        assert share >= 0.9, f"{feature}: {share:.2f} of it in one primitive"
        assert prim.kind == feature["kind"], f"{feature} found as a {prim.kind}"
        assert off <= BUDGET * mesh.diagonal, f"{feature}: its primitive is off its surface"


@pytest.mark.parametrize(
    "name, kw",
    [
        ("bored_block", {}),
        ("bearing_holder", {}),
        ("sensor_housing", {}),
        ("bearing_holder", {"creases": True}),
        ("sensor_housing", {"chord": 0.05}),
    ],
    ids=["bored_block", "bearing_holder", "sensor_housing", "bearing_holder_creases", "sensor_housing_coarse"],
)
def test_the_decoded_part_is_within_the_bounds(made, name, kw):
    """Creases: a mesh boolean of a fillet ring and a boss tessellated two ways leaves slits far
    thinner than the budget, each with two walls facing opposite ways. Counted by faces, the
    walls facing in made the boss's cylinder "mixed", so it took both walls, which cancel in its
    decoded patch: a hole 4 mm deep in the model (0.8 % of the diagonal)."""
    _, mesh, result, _, _ = made(name, "as_made", **kw)
    v, f = decoded_model(mesh, simplify(mesh, result.primitives))
    error = compare_meshes(mesh, v, f, rng=0).relative["hausdorff"]
    assert error <= 2 * BUDGET
    area = trimesh.Trimesh(v, f, process=False).area / trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).area
    assert abs(area - 1) <= 0.01


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_the_fillets_of_pockets_in_rows_are_cylinders(placement):
    """24 pockets in rows, 96 corner fillets (r 1.5 mm, 1.3 % of the plate's length). The
    pockets' coplanar walls put their normal lines on common lines, whose crossings outvoted
    every fillet's centre in the circle Hough: none was found, and under bytes half the
    faces stayed triangles. Now lines that coincide across patches vote as one. At least 95
    of the 96 are cylinders on their true surfaces (turned, one is not: its facets are flat
    patches, planes of two triangles each, and a sphere), and under coverage at most two faces
    are left: a plane takes no facet of the curved surface beside it (12.9 degrees off, issue
    18), so the turned fillet's two lone triangles stay faces."""
    part = S.pocketed_plate()
    rotation, shift = PLACEMENTS[placement]
    mesh = from_arrays(part.part.vertices @ rotation.T + shift, part.part.faces)
    result = run(mesh, Parameters(kinds=all_kinds(), max_error=BUDGET, objective="coverage"))
    found = sum(
        share >= 0.9 and prim.kind == "cylinder" and off <= BUDGET * mesh.diagonal
        for share, prim, off in _owners(part, mesh, result, rotation, shift)
    )
    assert len(part.features) == 96 and found >= 95
    assert result.state.active.sum() <= 2


def test_under_bytes_no_flat_patch_that_would_pay_is_left():
    """Twenty octagonal pockets, each turned 7 degrees from the last: each wall is a plane of
    its own (two triangles), each floor an octagon of six. Under bytes the flat patches no
    Hough found (the plane detector's ``rest``) were proposed only under coverage, so a run
    ended with twenty floors that would each still save 24 to 29 bytes; now no flat patch
    left would pay."""
    from houghcore.detectors.flat import flat_patches

    part = S.polygon_pockets()
    mesh = from_arrays(part.part.vertices, part.part.faces)
    state = run(mesh, Parameters(kinds=all_kinds(), max_error=BUDGET, objective="bytes")).state
    ctx = state.context
    patches = flat_patches(ctx.frames, ctx.adjacency, np.array(state.active), min_faces=ctx.min_faces)
    paying = [ctx.decide(p, state.active, ~state.active, state.written, state.size) for p in patches]
    assert all(c is None for c in paying), [(len(c.faces), c.bytes_saved) for c in paying if c is not None]

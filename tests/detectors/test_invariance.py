"""Tessellation invariance (issue 18): a real machined part cut 4, 16 and 64 times by
midpoints (the same surface: no vertex moves) gives the primitives of the part as exported,
their surfaces within 0.1 % of the diagonal."""

import numpy as np
import pytest

import houghcore as hc
from houghcore.io.load import from_arrays
from houghcore.io.objsize import working_parts
from houghcore.kinds import KINDS

#: Two primitives are one surface when each lies within this share of the diagonal of the
#: other over the faces it replaced (the issue's 0.1 %).
SAME = 1e-3


def _same_surface(a, b, mesh_a, mesh_b, tol: float) -> bool:
    """``a`` (a primitive of ``mesh_a``) and ``b`` (of ``mesh_b``) are one surface: of one kind,
    each one's faces' corners within ``tol`` of the other's surface."""
    if a.kind != b.kind:
        return False
    corners_a = np.asarray(mesh_a.vertices)[np.asarray(mesh_a.faces)[np.asarray(a.faces)]].reshape(-1, 3)
    corners_b = np.asarray(mesh_b.vertices)[np.asarray(mesh_b.faces)[np.asarray(b.faces)]].reshape(-1, 3)
    geom = KINDS[a.kind]
    return bool(geom.distance(b, corners_a).max() <= tol and geom.distance(a, corners_b).max() <= tol)


@pytest.mark.slow
@pytest.mark.parametrize("times", [1, 2, 3])
def test_a_cad_part_cut_finer_gives_the_primitives_of_the_part(times, shared_models):
    import trimesh

    v, f = working_parts(hc.load_mesh(shared_models / "cad" / "cylinder.stl"))
    part = from_arrays(v, f)
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    cut = from_arrays(v, f)
    assert cut.n_faces == 4**times * part.n_faces
    kw = {"kinds": "all", "max_error": SAME}
    first = hc.detect(part, **kw).primitives
    again = hc.detect(cut, **kw).primitives
    tol = SAME * float(part.diagonal)
    assert len(first) == len(again) == 3  # a bar: its side and two ends
    for p in first:
        assert sum(_same_surface(p, q, part, cut, tol) for q in again) == 1, p.kind
    replaced = sum(len(q.faces) for q in again)
    assert replaced == cut.n_faces  # every face, cut or not


# --------------------------------------------------------------------------- organic meshes
def _cut(vertices, faces, times: int):
    """``times`` midpoint subdivisions (each face cut in four, no vertex moved) as a mesh."""
    import trimesh

    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    return from_arrays(v, f)


def _blobs():
    """An organic-like scene: two bumpy, noisy half spheres (no face of it exactly on a sphere)."""
    from houghcore import synthetic as S

    a = S.half_bumpy_sphere((0, 0, 0), 1.0, 3, noise=3e-3, rng=1)
    b = S.half_bumpy_sphere((2.6, 0.3, 0.2), 0.7, 3, noise=3e-3, rng=2)
    scene = S.add_noise(S.combine(a, b), 2e-3, rng=3)
    return np.asarray(scene.vertices), np.asarray(scene.faces)


def _first_fits(mesh):
    """Every sphere the first round of votes fits (one per peak and scale): (kind, centre and
    radius over the diagonal, the area of its faces), keyed by the peak's scale and cube."""
    from houghcore.detectors.engine import Context
    from houghcore.detectors.registry import sphere_grids
    from houghcore.detectors.sphere import propose_spheres
    from houghcore.parameters import Parameters

    ctx = Context(mesh, Parameters())
    fits = propose_spheres(ctx, np.ones(mesh.n_faces, bool), {}, sphere_grids(mesh, ctx.params))
    d = float(mesh.diagonal)
    return {
        (s.info["scale"], tuple(s.info["cell"])): (np.r_[s.center, s.radius] / d, ctx.frames.areas[s.faces].sum())
        for s in fits
    }


@pytest.mark.parametrize("times", [1, 2])
def test_an_organic_mesh_cut_finer_fits_the_spheres_of_the_uncut_one(times):
    # the votes of a cut mesh are the uncut one's (test_facet_lines); its fits read the uncut
    # triangles too (facets.Coarse: their corners, rings and residuals, not the midpoints on
    # their chords), so every peak's sphere is the uncut mesh's, to rounding, and takes the
    # same surface (the area of its faces). Before, the midpoints moved them by up to 0.8 %
    # of the diagonal.
    v, f = _blobs()
    first, again = _first_fits(from_arrays(v, f)), _first_fits(_cut(v, f, times))
    assert len(first) >= 5 and first.keys() == again.keys()
    for key, (sphere, area) in first.items():
        assert np.abs(again[key][0] - sphere).max() <= 1e-9, key
        assert again[key][1] == pytest.approx(area, rel=1e-9), key


@pytest.mark.parametrize("times", [1, 2])
def test_an_organic_mesh_cut_finer_has_the_candidates_of_the_uncut_one(times):
    # the regions the budget decides and their checks read the uncut triangles too, each taken
    # whole (regions.region with coarse): the first round's candidates are the uncut mesh's
    # spheres on the same surface, their faces the cuts of the uncut candidate's
    from houghcore.detectors.engine import start
    from houghcore.vote.normals import face_frames

    def candidates(mesh):
        areas = face_frames(mesh.vertices, mesh.faces).areas
        d = float(mesh.diagonal)
        return [(np.r_[c.primitive.center, c.primitive.radius] / d, c.faces) for c in start(mesh).ranking()], areas

    v, f = _blobs()
    (first, a0), (again, a1) = candidates(from_arrays(v, f)), candidates(_cut(v, f, times))
    assert len(first) >= 5 and len(again) == len(first)
    for sphere, faces in first:
        match = [j for j, (s, _) in enumerate(again) if np.abs(s - sphere).max() <= 1e-9]
        assert len(match) == 1
        cut = again[match[0]][1]
        assert len(cut) == 4**times * len(faces)  # whole uncut triangles
        assert a1[cut].sum() == pytest.approx(a0[faces].sum(), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("times", [1, 2])
def test_a_shared_organic_mesh_cut_finer_fits_the_spheres_of_the_uncut_one(times, shared_models):
    # spot: its first round's spheres, every peak's, at 4 and 16 times the faces within the
    # issue's 0.1 % of the diagonal (they agree to 1e-16: its 16 uncut quads are no pieces of
    # the uncut mesh, fanned on the cut one; before, up to 0.8 % apart)
    v, f = working_parts(hc.load_mesh(shared_models / "spot.obj"))
    first, again = _first_fits(from_arrays(v, f)), _first_fits(_cut(v, f, times))
    assert len(first) >= 10 and first.keys() == again.keys()
    for key, (sphere, _) in first.items():
        assert np.abs(again[key][0] - sphere).max() <= SAME, key

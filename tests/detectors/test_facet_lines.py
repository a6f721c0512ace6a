"""The sphere's votes read each facet once, at its line (issue 18: a finer cut of the same surface
gives the same sphere): :class:`houghcore.detectors.facets.FacetLines`."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.engine import run, sphere_lines, start
from houghcore.detectors.facets import facet_lines
from houghcore.detectors.regions import face_adjacency
from houghcore.detectors.registry import sphere_grids
from houghcore.detectors.sphere import propose_spheres
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters
from houghcore.vote.normals import face_frames
from houghcore.vote.votes import cast_votes


def _midpoints(vertices, faces, times=1):
    """Each face cut in four at its edges' midpoints (the same surface: no vertex moves),
    ``times`` times, the midpoints shared by the faces either side."""
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    for _ in range(times):
        edges = np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + inverse.reshape(-1, 3)  # the midpoints of (a b), (b c), (c a)
        v = np.vstack([v, 0.5 * (v[unique[:, 0]] + v[unique[:, 1]])])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate([np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]])
    return v, f


def _scene():
    """A sphere on a box: the sphere's faces turn (each its own facet), the box's sides are
    facets of many triangles."""
    return S.combine(S.icosphere((0.2, -0.1, 0.9), 0.6, 3), S.box((0, 0, 0), (2.5, 2.0, 0.6), 3))


def _lines(v, f):
    frames = face_frames(v, f)
    return frames, facet_lines(frames, face_adjacency(v, f))


def test_a_fine_mesh_is_its_own_facets():
    # no two neighbouring faces of an icosphere lie in one plane: the paper's vote, unchanged
    part = S.icosphere((0, 0, 0), 1.0, 3)
    frames, lines = _lines(part.vertices, part.faces)
    assert lines.single and lines.frames is frames
    active = np.ones(len(part.faces), bool)
    active[::3] = False
    assert np.array_equal(lines.voters(active), active & frames.valid)


def test_a_facet_votes_once_while_any_of_its_faces_is_left():
    scene = _scene()
    frames, lines = _lines(scene.vertices, scene.faces)
    side = np.flatnonzero(lines.labels == lines.labels[-1])  # a side of the box
    assert len(side) > 2
    all_faces = np.ones(len(scene.faces), bool)
    voters = lines.voters(all_faces)
    assert voters[side].sum() == 1 and voters[side[0]]
    assert voters.sum() == len(np.unique(lines.labels[frames.valid]))
    # the facet's first face taken: the next one stands for the facet, on the same line
    active = all_faces.copy()
    active[side[0]] = False
    now = lines.voters(active)
    assert now[side].sum() == 1 and now[side[1]]
    assert np.allclose(lines.frames.centroids[side[1]], lines.frames.centroids[side[0]], atol=1e-12)
    assert np.allclose(lines.frames.areas[side], frames.areas[side].sum())
    active[side] = False
    assert not lines.voters(active)[side].any()
    assert np.array_equal(lines.faces_of(side[:1], all_faces), side)


@pytest.mark.parametrize("times", [1, 2])
def test_a_surface_cut_finer_casts_the_votes_of_the_uncut_one(times):
    # every face cut into 4 or 16 in its own plane: each facet's line is its uncut face's
    # (its area-weighted centroid is the face's), so the votes are the uncut mesh's, cube for cube
    scene = _scene()
    mesh = from_arrays(scene.vertices, scene.faces)
    grid = sphere_grids(mesh, Parameters(resolution=48))[0]
    frames, lines = _lines(scene.vertices, scene.faces)
    uncut = cast_votes(lines.frames, grid, active=lines.voters(frames.valid)).data
    v, f = _midpoints(scene.vertices, scene.faces, times)
    frames_cut, lines_cut = _lines(v, f)
    cut = cast_votes(lines_cut.frames, grid, active=lines_cut.voters(frames_cut.valid)).data
    assert uncut.max() > 50
    assert np.array_equal(cut, uncut)


@pytest.mark.parametrize("times", [0, 1, 2])
def test_a_sphere_cut_finer_is_the_same_sphere(times):
    # the multi-scale defaults, sphere.obj's case: cut 16 times, no sphere was found
    part = S.icosphere((0.3, -0.2, 0.1), 1.0, 3)
    v, f = _midpoints(part.vertices, part.faces, times)
    got = run(from_arrays(v, f), Parameters(spheres=1)).primitives
    assert len(got) == 1
    s = got[0]
    # the vertices lie on the unit sphere; the faces' middles are inside it by at most the
    # uncut faces' chord depth (the same surface at every cut): a fit to them lies between
    depth = 1.0 - np.linalg.norm(part.vertices[part.faces].mean(axis=1) - (0.3, -0.2, 0.1), axis=1).min()
    assert 1.0 - depth <= s.radius <= 1.0 + 1e-9
    assert np.linalg.norm(s.center - (0.3, -0.2, 0.1)) <= depth
    assert len(s.faces) == len(f)


def test_votes_taken_away_are_the_votes_cast_afresh():
    # after each accept the dense votes are updated by the lines that stopped voting, and a
    # facet's line is added back where another face now stands for it; the result is the cast
    # of the facets left, cube for cube
    scene = _scene()
    v, f = _midpoints(scene.vertices, scene.faces, 1)
    mesh = from_arrays(v, f)
    ctx = start(mesh, Parameters(kinds=("sphere",))).context
    grids = sphere_grids(mesh, ctx.params)
    lines = sphere_lines(mesh, ctx.frames)
    side = np.flatnonzero(lines.labels == lines.labels[-1])  # a side of the box, its first face voting
    first = np.ones(len(f), bool)
    later = first.copy()
    later[side[:3]] = False  # its voter taken: another face of it votes on the same line
    later[: len(f) // 3] = False
    mem: dict = {}
    propose_spheres(ctx, first, mem, grids)
    propose_spheres(ctx, later, mem, grids)
    for gi, grid in enumerate(grids):
        assert not mem["cast"][gi][1].is_sparse
        fresh = cast_votes(lines.frames, grid, active=lines.voters(later)).data
        assert np.array_equal(mem["cast"][gi][1].data, fresh)


def _as_set(vertices, triangles):
    """Triangles by their corners' positions, whatever their order or numbering."""
    return {tuple(sorted(map(tuple, np.round(np.asarray(vertices)[t], 12)))) for t in np.asarray(triangles)}


def _coarse(v, f):
    frames = face_frames(v, f)
    return frames, facet_lines(frames, face_adjacency(v, f), v, f)


def test_an_uncut_mesh_reads_its_own_faces():
    # every vertex of an icosphere, and of a quad of two triangles, is a corner of each of its
    # facets: nothing to make whole again (the fit, regions and checks read the faces as before)
    part = S.icosphere((0, 0, 0), 1.0, 3)
    assert _coarse(part.vertices, part.faces)[1].coarse is None
    quad = np.array([[0.0, 0, 0], [1, 0, 0], [1.2, 1, 0], [0, 1, 0], [0.5, 0.5, 1]])
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    lines = _coarse(quad, faces)[1]
    assert not lines.single and lines.coarse is None


@pytest.mark.parametrize("times", [1, 2])
def test_a_mesh_cut_finer_has_the_uncut_triangles(times):
    # a midpoint subdivision's facets are the uncut triangles: their corners are the uncut
    # mesh's faces, each cut face lies in its own, and the pieces' areas are the uncut faces'
    part = S.icosphere((0.3, -0.2, 0.1), 1.0, 2)
    v, f = _midpoints(part.vertices, part.faces, times)
    frames, lines = _coarse(v, f)
    coarse = lines.coarse
    assert coarse is not None and len(coarse.faces) == len(part.faces)
    assert _as_set(v, coarse.faces) == _as_set(part.vertices, part.faces)
    assert np.allclose(np.bincount(coarse.owner, weights=frames.areas), coarse.frames.areas, rtol=1e-9, atol=0)
    assert np.bincount(coarse.group).max() == np.bincount(coarse.group).min() == 4**times
    # oriented as its faces
    assert (np.einsum("ij,ij->i", coarse.frames.normals[coarse.owner], frames.normals) > 1 - 1e-9).all()
    # more than half of a piece's area left: it is alive, and gives back its faces still active
    active = np.ones(len(f), bool)
    one = np.flatnonzero(coarse.group == coarse.group[0])
    active[one[: len(one) // 2 - 1]] = False
    alive = coarse.alive(active)
    assert alive[coarse.owner[one[-1]]] and alive.all()
    active[one[: len(one) // 2 + 1]] = False
    assert not coarse.alive(active)[coarse.owner[one[-1]]]
    assert np.array_equal(coarse.fine(coarse.of(one[:1]), np.ones(len(f), bool)), one)


def test_a_cut_quad_is_fanned_from_its_first_corner():
    # a flat quad of two triangles cut finer: its two triangles again, from its corner first in
    # x, then y, then z, whichever diagonal the uncut quad had (the choice reads the positions
    # alone); each cut face in the fan triangle its centroid lies in
    quad = np.array([[0.0, 0, 0], [2, 0, 0], [2.2, 1, 0], [0, 1.1, 0]])
    top = np.array([1.0, 0.5, 1.0])
    for diagonal in ([[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]):
        faces = np.array(diagonal + [[0, 4, 1], [1, 4, 2], [2, 4, 3], [3, 4, 0]])
        v, f = _midpoints(np.vstack([quad, top]), faces, 1)
        frames, lines = _coarse(v, f)
        coarse = lines.coarse
        flat = np.flatnonzero(np.abs(frames.centroids[:, 2]) < 1e-12)  # the quad's 8 cut faces
        assert len(flat) == 8 and len(np.unique(coarse.group[flat])) == 1
        fan = coarse.faces[np.unique(coarse.owner[flat])]
        assert _as_set(v, fan) == _as_set(quad, [[0, 1, 2], [0, 2, 3]])
        for face in flat:
            a, b, c = v[coarse.faces[coarse.owner[face]]][:, :2]
            x = frames.centroids[face, :2]
            w = np.linalg.solve(np.c_[b - a, c - a], x - a)
            assert w.min() >= -1e-12 and w.sum() <= 1 + 1e-12

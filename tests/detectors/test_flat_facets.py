"""A sphere takes no flat facet it crosses at an angle (regions.planar_seed): a flat annulus as
thin as the budget lies within the budget of the sphere through its rims, 45 degrees from it,
and is a plane; a coarse sphere's facets, cut finer or not, are the sphere's."""

import numpy as np
import pytest

import houghcore as hc
from houghcore import synthetic as S
from houghcore.detectors.facets import facet_labels, facet_lines
from houghcore.detectors.regions import MAX_ANGLE, face_adjacency, region
from houghcore.io.load import from_arrays
from houghcore.kinds import KINDS, Sphere
from houghcore.vote.normals import face_frames

OUTER, HEIGHT = 1.0, 2.0
#: The default budget's share of the diagonal (the tube's wall is as thick as it).
BUDGET = 0.005


def _tube(rings: int):
    """The tube of tests/model/test_sound_file.py (its wall the budget thick, its caps flat
    annuli of two rings each), its walls cut in ``rings`` rings: ``(scene, budget, inner)``."""
    diagonal = np.sqrt(2 * (2 * OUTER) ** 2 + HEIGHT**2)
    inner = OUTER - BUDGET * diagonal
    scene = S.combine(*S.tube(inner_radius=inner, outer_radius=OUTER, height=HEIGHT, sections=96, rings=rings))
    return scene, BUDGET * diagonal, inner


def _rim_sphere(inner: float) -> Sphere:
    """The sphere about the tube's centre through the middle of its caps' rims (the one taken
    for both caps before): radius between the inner rims' and the outer ones'."""
    mid = 0.5 * (inner + OUTER)
    return Sphere(np.zeros(3), float(np.hypot(mid, HEIGHT / 2)))


def test_a_flat_annulus_within_the_budget_of_a_sphere_is_no_region_of_it() -> None:
    from houghcore.detectors.regions import flat_facets

    scene, tol, inner = _tube(rings=1)
    v, f = np.asarray(scene.vertices), np.asarray(scene.faces)
    frames = face_frames(v, f)
    adjacency = face_adjacency(v, f)
    caps = np.flatnonzero(scene.labels >= 2)
    ball = _rim_sphere(inner)
    # the caps lie within the budget of the sphere (their corners within half the wall's
    # thickness of it, and it bows between them by less than that) and cross it at about
    # 45 degrees: each rim's angle atan(radius / half the height)
    corners = v[f[caps]].reshape(-1, 3)
    assert KINDS["sphere"].distance(ball, corners).max() <= 0.5 * tol
    cos = np.abs(np.einsum("ij,ij->i", frames.normals[caps], KINDS["sphere"].normal(ball, frames.centroids[caps])))
    assert np.degrees(np.arccos(cos)).min() >= np.degrees(np.arctan2(inner, HEIGHT / 2)) - 1.0 > MAX_ANGLE
    proposed = Sphere(ball.center, ball.radius, caps)
    active = np.ones(len(f), bool)
    # as before: the budget alone takes both annuli
    got = region(proposed, v, f, frames, adjacency, active, tol)
    assert got is not None and np.array_equal(np.sort(got.faces), caps)
    # each annulus is one flat facet of many triangles, a plane: the sphere takes none of it
    flats = flat_facets(facet_labels(frames, adjacency), np.arange(len(f)))
    assert len(np.unique(flats[caps])) == 2 and (flats[caps] >= 0).all()
    assert region(proposed, v, f, frames, adjacency, active, tol, flats=flats) is None
    # a third of one annulus (a region's edge within the budget, a flat face's rim) is no
    # plane taken for a sphere: the gate drops a facet only when most of its area is proposed
    top = caps[scene.labels[caps] == 3]
    angle = np.arctan2(frames.centroids[top, 1], frames.centroids[top, 0])
    third = top[angle < -np.pi / 3]
    share = frames.areas[third].sum() / frames.areas[top].sum()
    assert 0.25 < share < 0.5
    got = region(Sphere(ball.center, ball.radius, third), v, f, frames, adjacency, active, tol, flats=flats)
    assert got is not None and np.array_equal(np.sort(got.faces), third)


@pytest.mark.parametrize("times", [0, 1, 2])
def test_a_coarse_sphere_cut_finer_keeps_its_facets(times) -> None:
    # an icosphere of 80 triangles (each 20 degrees across): each is a facet of one uncut
    # triangle, cut 4 or 16 times or not, and the sphere's own; the gate leaves its region
    # as it is without it; read as cut (each cut triangle a flat facet of several), the
    # sphere's normal crosses each inside it, and the gate keeps them too
    import trimesh

    from houghcore.detectors.regions import flat_facets

    ball = S.icosphere(radius=1.0, subdivisions=1)
    v, f = np.asarray(ball.vertices, float), np.asarray(ball.faces, np.int64)
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    mesh = from_arrays(v, f)
    frames = face_frames(v, f)
    adjacency = face_adjacency(v, f)
    lines = facet_lines(frames, adjacency, v, f)
    units = lines.coarse.owner if lines.coarse is not None else np.arange(len(f))
    flats = flat_facets(lines.labels, units)
    assert (flats == -1).all()  # one uncut triangle each
    tol = 0.05 * float(mesh.diagonal)  # the icosphere's chords' depth, about 0.04 of its radius
    proposed = Sphere(np.zeros(3), 1.0, np.arange(len(f)))
    active = np.ones(len(f), bool)
    plain = region(proposed, v, f, frames, adjacency, active, tol, coarse=lines.coarse)
    gated = region(proposed, v, f, frames, adjacency, active, tol, coarse=lines.coarse, flats=flats)
    assert plain is not None and gated is not None and len(plain.faces) == len(f)
    assert np.array_equal(gated.faces, plain.faces)
    cut = flat_facets(lines.labels, np.arange(len(f)))
    assert (cut >= 0).all() if times else (cut == -1).all()
    gated = region(proposed, v, f, frames, adjacency, active, tol, coarse=lines.coarse, flats=cut)
    assert gated is not None and np.array_equal(gated.faces, plain.faces)


def test_a_uv_sphere_of_flat_quads_keeps_them() -> None:
    # an exporter's sphere: quads of two coplanar triangles between its parallels, each a flat
    # facet of several triangles, all crossed by the sphere's normal inside them
    from houghcore.detectors.regions import flat_facets

    ball = S.uv_sphere(radius=1.0, count=(12, 24))
    v, f = np.asarray(ball.vertices, float), np.asarray(ball.faces, np.int64)
    frames = face_frames(v, f)
    adjacency = face_adjacency(v, f)
    flats = flat_facets(facet_labels(frames, adjacency), np.arange(len(f)))
    assert (flats >= 0).sum() >= len(f) // 2  # the quads
    proposed = Sphere(np.zeros(3), 1.0, np.arange(len(f)))
    active = np.ones(len(f), bool)
    got = region(proposed, v, f, frames, adjacency, active, 0.05, flats=flats)
    assert got is not None and len(got.faces) == len(f)


@pytest.mark.parametrize("rings", [1, 8])
def test_a_tube_s_flat_caps_are_planes_not_one_sphere(rings) -> None:
    # the tube of test_sound_file's walls test, its walls one ring (each column a quad: its
    # corners on the rims, through which one sphere runs) or cut in 8 (the same quads cut,
    # read uncut, facets.Coarse): both caps were taken as one sphere of r 1.408, since it saves
    # more than their two planes; each is its own plane
    scene, tol, inner = _tube(rings)
    mesh = hc.from_arrays(scene.vertices, scene.faces)
    result = hc.detect(mesh, kinds="all")
    assert not [p for p in result.primitives if p.kind == "sphere"]
    v, f = np.asarray(scene.vertices), np.asarray(scene.faces)
    for label in (2, 3):
        cap = np.flatnonzero(scene.labels == label)
        (owner,) = [p for p in result.primitives if np.isin(cap, p.faces).any()]
        assert owner.kind == "plane" and np.isin(cap, owner.faces).all()
        assert KINDS["plane"].distance(owner, v[f[cap]].reshape(-1, 3)).max() <= tol

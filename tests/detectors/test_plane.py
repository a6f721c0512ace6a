"""Plane detection and the direction sphere on synthetic meshes with known planes.

A box gives its six sides with exact normals, offsets and rectangular outlines; planes never
take the faces of a sphere beside or on them; a tilted plane far from the origin in
millimetres is exact; noise moves normals by less than a degree. A plane takes no facet row
of the fillet beside it (whose vertices lie within the budget of the plane): its faces agree
with it within their own spread, and it is fitted on them, exactly.
"""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.directions import direction_grid, direction_peaks, fold
from houghcore.detectors.plane import PlaneOptions, find_planes, fit_plane_points, plane_flatness, plane_outline
from houghcore.kinds import Plane
from houghcore.model.text import parse_primitive_line
from houghcore.vote.normals import face_frames


def _find(scene, **kw):
    return find_planes(scene.vertices, scene.faces, face_frames(scene.vertices, scene.faces), **kw)


def _sides(center, extents):
    """The six (normal, offset) of an axis-aligned box."""
    c, e = np.asarray(center, float), np.asarray(extents, float)
    out = []
    for k in range(3):
        for s in (-1.0, 1.0):
            n = np.zeros(3)
            n[k] = s
            out.append((n, float(n @ c + 0.5 * e[k])))
    return out


def _match(fits, normal, offset):
    return min(fits, key=lambda f: np.linalg.norm(f.plane.normal - normal) + abs(f.plane.offset - offset))


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_box_gives_six_exact_sides():
    center, extents = (0.3, -0.2, 0.1), (1.0, 2.0, 3.0)
    scene = S.combine(S.box(center, extents, 2))
    fits = _find(scene)
    assert len(fits) == 6
    frames = face_frames(scene.vertices, scene.faces)
    for n, d in _sides(center, extents):
        f = _match(fits, n, d)
        assert np.allclose(f.plane.normal, n, atol=1e-12) and f.plane.offset == pytest.approx(d, abs=1e-12)
        truth = np.flatnonzero(np.all(np.abs(frames.normals - n) < 1e-9, axis=1))
        assert np.array_equal(f.faces, truth)
        # the outline is the side's rectangle
        assert len(f.plane.outline) == 4
        corners = scene.vertices[np.unique(scene.faces[truth])]
        assert np.allclose(f.plane.distance(corners), 0.0, atol=1e-12)
        o = f.plane.outline
        assert np.linalg.norm(np.cross(o[1] - o[0], o[2] - o[0])) == pytest.approx(frames.areas[truth].sum(), rel=1e-9)
        assert np.cross(o[1] - o[0], o[2] - o[1]) @ n > 0  # counter-clockwise about n
    taken = np.concatenate([f.faces for f in fits])
    assert len(taken) == len(scene.faces) == len(np.unique(taken))


def test_sphere_resting_on_and_beside_a_plane_keeps_its_faces():
    sheet = S.plane_sheet((0, 0, 0), (6.0, 4.0), (12, 8))
    scene = S.weld(
        S.combine(
            sheet,
            S.icosphere((0, 0, 1.0), 1.0, 4),  # resting on it
            S.icosphere((2.0, 0.5, 0.6), 0.5, 3),
        )
    )  # beside it, cut by it
    fits = _find(scene)
    sheet_faces = scene.faces_of(0)
    plane = _match(fits, np.array([0, 0, 1.0]), 0.0)
    assert np.array_equal(plane.faces, sheet_faces)
    assert np.allclose(plane.plane.normal, [0, 0, 1], atol=1e-12) and abs(plane.plane.offset) < 1e-12
    # the spheres give no plane at all: their patches are curved (a quadric fits them far better)
    for f in fits:
        assert not np.isin(f.faces, scene.faces_of(1)).any() and not np.isin(f.faces, scene.faces_of(2)).any()


def test_dome_on_box_top_is_not_taken_by_the_top():
    scene = S.combine(S.sphere_cap((0, 0, 0.5), 1.0, 4, min_z=0.05), S.box((0, 0, 0), (3, 3, 1), 3))
    fits = _find(scene)
    top = _match(fits, np.array([0, 0, 1.0]), 0.5)
    assert top.plane.offset == pytest.approx(0.5, abs=1e-12)
    assert set(scene.labels[top.faces].tolist()) == {1}
    assert all(set(scene.labels[f.faces].tolist()) == {1} for f in fits)


def test_tilted_plane_far_from_origin_in_millimetres():
    n = np.array([0.3, -0.4, 0.866])
    n /= np.linalg.norm(n)
    centre = np.array([3e6, -1e6, 2e6])
    scene = S.combine(S.plane_sheet(centre, (2000.0, 1000.0), (20, 10), n))
    (fit,) = _find(scene)
    assert abs(fit.plane.normal @ n) == pytest.approx(1.0, abs=1e-12)
    assert fit.plane.normal @ n > 0  # faces the way its faces face
    assert fit.plane.offset == pytest.approx(n @ centre, abs=1e-6)
    assert len(fit.faces) == len(scene.faces) and len(fit.plane.outline) == 4
    assert np.allclose(fit.plane.distance(scene.vertices), 0.0, atol=1e-6)


def test_noisy_box():
    center, extents = (0.0, 0.0, 0.0), (1.0, 1.5, 2.0)
    sigma = 0.005
    scene = S.add_noise(S.combine(S.box(center, extents, 3)), sigma, rng=3)
    fits = _find(scene)
    frames = face_frames(S.combine(S.box(center, extents, 3)).vertices, scene.faces)
    for n, d in _sides(center, extents):
        f = _match(fits, n, d)
        assert np.degrees(np.arccos(f.plane.normal @ n)) < 1.0
        assert abs(f.plane.offset - d) < sigma
        truth = set(np.flatnonzero(np.all(np.abs(frames.normals - n) < 1e-9, axis=1)).tolist())
        got = set(f.faces.tolist())
        assert len(truth & got) / len(truth) >= 0.9 and len(truth & got) / len(got) >= 0.95


def test_two_coplanar_patches_are_two_planes():
    scene = S.combine(S.box((0, 0, 0), (1, 1, 1), 2), S.box((3, 0, 0), (1, 1, 1), 2))
    tops = [f for f in _find(scene) if np.allclose(f.plane.normal, [0, 0, 1])]
    assert len(tops) == 2 and sorted(set(scene.labels[f.faces].tolist()).pop() for f in tops) == [0, 1]


def test_active_mask_and_max_count():
    scene = S.combine(S.box((0, 0, 0), (1, 2, 3), 2))
    first = _find(scene, max_count=2)
    assert len(first) == 2
    active = np.ones(len(scene.faces), bool)
    for f in first:
        active[f.faces] = False
    rest = _find(scene, active=active)
    assert len(rest) == 4 and not np.isin(np.concatenate([f.faces for f in rest]), ~active.nonzero()[0]).any()


def test_bad_inputs_raise():
    scene = S.combine(S.box((0, 0, 0), (1, 1, 1), 1))
    fr = face_frames(scene.vertices, scene.faces)
    with pytest.raises(ValueError, match="frames"):
        find_planes(scene.vertices, scene.faces[:-1], fr)
    with pytest.raises(ValueError, match="vertices"):
        find_planes(np.full_like(scene.vertices, np.nan), scene.faces, fr)
    assert find_planes(scene.vertices, scene.faces, fr, max_count=0) == []
    with pytest.raises(ValueError, match="offset_bin"):
        PlaneOptions(offset_bin=0.0)


# --------------------------------------------------------------------------- steps
def test_direction_grid_is_even_and_folds_opposites():
    grid = direction_grid(2048)
    d = grid.directions
    assert d.shape == (2048, 3) and np.allclose(np.linalg.norm(d, axis=1), 1) and np.all(d[:, 2] > 0)
    assert np.array_equal(grid.nearest(d), np.arange(2048))
    assert np.array_equal(grid.nearest(-d), np.arange(2048))
    rng = np.random.default_rng(0)
    x = rng.normal(size=(5000, 3))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    worst = np.degrees(np.arccos(np.min(np.abs(np.einsum("ij,ij->i", d[grid.nearest(x)], x)))))
    assert worst < np.degrees(grid.spacing)  # every direction has a close bin
    assert np.all(fold(x)[:, 2] >= 0)


def test_direction_peaks_non_maximum_suppression():
    grid = direction_grid(4096)
    votes = np.zeros(len(grid))
    a, b = grid.nearest([[0, 0, 1.0]])[0], grid.nearest([[1.0, 0, 0.01]])[0]
    votes[a], votes[b] = 5.0, 3.0
    near_a = grid.nearest([[0.07, 0, 1.0]])[0]  # 4 degrees away
    votes[near_a] = 4.0  # within the separation of a
    peaks = direction_peaks(votes, grid, min_separation=6.0)
    assert peaks.indices.tolist() == [a, b] and peaks.votes.tolist() == [5.0, 3.0]
    with pytest.raises(ValueError):
        direction_peaks(votes[:-1], grid)


def test_fit_plane_flatness_and_outline():
    rng = np.random.default_rng(1)
    xy = rng.uniform(-1, 1, (400, 2))
    flat = np.c_[xy, np.zeros(400)] + [0, 0, 5.0]
    n, d, rms = fit_plane_points(flat)
    assert abs(n[2]) == pytest.approx(1.0) and d * n[2] == pytest.approx(5.0) and rms < 1e-12
    noisy = flat + rng.normal(scale=1e-3, size=flat.shape)
    assert plane_flatness(noisy, *fit_plane_points(noisy)[:2]) < 1.3
    bowl = np.c_[xy, 0.1 * (xy**2).sum(1)]
    assert plane_flatness(bowl, *fit_plane_points(bowl)[:2]) > 10
    hull = plane_outline(flat, np.array([0, 0, 1.0]), 5.0)
    assert np.allclose(hull[:, 2], 5.0) and 4 <= len(hull) <= 40


# --------------------------------------------------------------------------- primitive
def test_plane_primitive_text_distance_and_tessellation():
    square = np.array([[0, 0, 1.0], [2, 0, 1], [2, 2, 1], [0, 2, 1]])
    p = Plane([0, 0, 2.0], 2.0, square, faces=[5, 4])
    assert np.allclose(p.normal, [0, 0, 1]) and p.offset == 1.0 and p.faces.tolist() == [4, 5]
    assert p.distance([[1, 1, 3.0]])[0] == pytest.approx(2.0)  # above the patch
    assert p.distance([[3, 1, 1.0]])[0] == pytest.approx(1.0)  # beside it, in plane
    assert p.distance([[3, 3, 2.0]])[0] == pytest.approx(np.sqrt(3.0))  # off a corner
    back = parse_primitive_line(p.obj_line("%.17g"))
    assert isinstance(back, Plane) and np.allclose(back.outline, square) and back.offset == 1.0
    assert p.bytes == len(p.obj_line())
    v, f = p.tessellate()
    assert f.shape == (2, 3) and np.allclose(p.distance(v), 0)
    infinite = parse_primitive_line("#plane 0 0 1 -3")
    assert not infinite.bounded and infinite.distance([[100, -50, 0.0]])[0] == pytest.approx(3.0)
    assert parse_primitive_line("#plane 0 0 1 0 2 1 1 1 2 2 2") is None  # 2-point outline
    assert parse_primitive_line("#plane 0 0 1 0 3 1 1 1") is None  # truncated
    with pytest.raises(ValueError):
        Plane([0, 0, 0], 1.0)


def test_connected_patches_label_as_scipy():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from houghcore.detectors._common.assign import connected_patches

    rng = np.random.default_rng(2)
    faces = 9 * rng.integers(0, 100, size=(600, 1)) + rng.integers(0, 9, size=(600, 3))  # ~100 blocks
    m, n = len(faces), 900
    graph = coo_matrix((np.ones(3 * m), (np.repeat(np.arange(m), 3), m + faces.reshape(-1))), shape=(m + n,) * 2)
    want = connected_components(graph, directed=False)[1][:m]
    got = connected_patches(faces, n)
    np.testing.assert_array_equal(got, want)
    assert len(np.unique(got)) > 10  # several patches, numbered by first face


def test_follow_patch_kernel_equals_assign_plane_faces():
    from houghcore.detectors._kernels import follow_patch
    from houghcore.detectors.plane import assign_plane_faces

    rng = np.random.default_rng(4)
    scene = S.add_noise(S.combine(S.box((0, 0, 0), (2, 2, 1), 6), S.box((3, 0, 0), (2, 2, 1), 6)), 0.002, rng=1)
    fr = face_frames(scene.vertices, scene.faces)
    n = np.array([0.0, 0.0, 1.0])
    res, cos = scene.vertices @ n - 0.5, fr.normals @ n
    allowed = rng.random(len(scene.faces)) < 0.9
    patches = assign_plane_faces(
        res, scene.faces, fr, cos, tolerance=0.006, max_angle=5.0, allowed=allowed, min_faces=8
    )
    assert len(patches) >= 2
    for current in (patches[1][:5], np.concatenate([patches[0][:3], patches[1][:3]]), np.zeros(0, np.int64)):
        mask = np.zeros(len(scene.faces), bool)
        mask[current] = True
        overlap = [np.isin(p, current).sum() for p in patches]
        got = follow_patch(
            res,
            scene.faces,
            fr.valid,
            cos,
            tolerance=0.006,
            cmin=np.cos(np.radians(5.0)),
            allowed=allowed,
            current=mask,
            min_faces=8,
        )
        np.testing.assert_array_equal(got, patches[int(np.argmax(overlap))])
    none = follow_patch(
        res,
        scene.faces,
        fr.valid,
        cos,
        tolerance=0.006,
        cmin=np.cos(np.radians(5.0)),
        allowed=allowed,
        current=mask,
        min_faces=10**6,
    )
    assert len(none) == 0


def test_quantile_equals_numpy_bit_for_bit():
    from houghcore.detectors._common.assign import quantile

    rng = np.random.default_rng(6)
    for n in list(range(1, 12)) + [97, 1000]:
        for x in (rng.random(n) * 90, np.round(rng.random(n) * 9, 0)):
            for q in (0.0, 0.1, 0.5, 0.9, 1.0):
                assert quantile(x, q) == float(np.quantile(x, q))


# --------------------------------------------------------------------------- agreement
def _filleted_corner(radius=0.1, rows=12, floor=30, length=1.0, height=0.3, along=4):
    """A floor (``z = 0``, ``x`` in [0, 1], ``floor`` columns) rising into a wall (``x = 1 + r``,
    up to ``height``) through a concave quarter-cylinder fillet of ``radius`` in ``rows`` facet
    rows (a CAD export's: each row turned 90 / rows degrees from the last), extruded along
    ``y``; and each face's surface, ``floor``, ``fillet`` or ``wall``."""
    theta = np.radians(np.linspace(0.0, 90.0, rows + 1))
    prof = np.array(
        [(x, 0.0) for x in np.linspace(0.0, 1.0, floor + 1)[:-1]]
        + [(1 + radius * np.sin(t), radius - radius * np.cos(t)) for t in theta[:-1]]
        + [(1 + radius, z) for z in np.linspace(radius, height, 3)]
    )
    surface = ["floor"] * floor + ["fillet"] * rows + ["wall"] * 2
    k = len(prof)
    ys = np.linspace(0.0, length, along + 1)
    vertices = np.array([(x, y, z) for y in ys for x, z in prof])
    faces, labels = [], []
    for j in range(along):
        for i in range(k - 1):
            a, b, c, d = j * k + i, j * k + i + 1, (j + 1) * k + i + 1, (j + 1) * k + i
            faces += [(a, b, c), (a, c, d)]
            labels += [surface[i]] * 2
    return vertices, np.array(faces, np.int64), np.array(labels)


def _first_row(v, f, surface):
    """The fillet's first facet row (beside the floor), its two faces per step along ``y``."""
    fillet = np.flatnonzero(surface == "fillet")
    low = v[f[fillet]][..., 2].max(axis=1)
    first = fillet[low == low.min()]
    assert len(first) == 8
    return first


def test_a_plane_takes_no_facet_row_of_the_fillet_beside_it():
    """The fillet's first row (7.5 degrees, its far vertices 0.06 % of the diagonal above the
    floor) lies within the budget (0.1 %) of the floor; the floor's faces agree with it to
    rounding, so the row is left to the fillet: the cylinder gets its whole surface, the floor
    and the wall their exact planes."""
    from houghcore.detectors.engine import run
    from houghcore.io.load import from_arrays
    from houghcore.parameters import Parameters

    v, f, surface = _filleted_corner()
    mesh = from_arrays(v, f)
    row = v[f[surface == "fillet"]][..., 2].max(axis=1).min()  # the first row's far vertices
    assert row < 0.001 * mesh.diagonal  # within the budget of the floor: what the region grew on
    res = run(mesh, Parameters(kinds=("plane", "cylinder"), max_error=0.001))
    by = {}
    for p in res.primitives:
        by.setdefault(p.kind, []).append(p)
    floor, wall = sorted(by["plane"], key=lambda p: -len(p.faces))
    np.testing.assert_array_equal(floor.faces, np.flatnonzero(surface == "floor"))
    np.testing.assert_array_equal(wall.faces, np.flatnonzero(surface == "wall"))
    assert np.abs(floor.normal - [0, 0, 1]).max() <= 1e-12 and abs(floor.offset) <= 1e-12
    assert np.abs(wall.normal - [-1, 0, 0]).max() <= 1e-12 and wall.offset == pytest.approx(-1.1, abs=1e-12)
    (cyl,) = by["cylinder"]
    np.testing.assert_array_equal(cyl.faces, np.flatnonzero(surface == "fillet"))
    assert cyl.radius == pytest.approx(0.1, rel=1e-9)


def test_a_face_and_its_fillets_first_row_merge_into_the_faces_plane():
    """Two candidates of the floor, one holding the fillet's first row, merge (refit on the
    union) into the floor's plane on the floor's faces: a least-squares fit on the union would
    lean the plane towards the row (its faces 7.5 degrees off)."""
    from houghcore.kinds import KINDS

    v, f, surface = _filleted_corner()
    floor = np.flatnonzero(surface == "floor")
    first = _first_row(v, f, surface)
    union = np.union1d(floor, first)
    plane = Plane([0, 0, 1.0], 0.3, faces=union)
    got = KINDS["plane"].refit(plane, union, v, f)
    np.testing.assert_array_equal(got.faces, floor)
    assert np.abs(got.normal - [0, 0, 1]).max() <= 1e-12 and abs(got.offset) <= 1e-12


def test_a_plane_proposed_on_a_fillets_first_row_becomes_the_face_beside_it():
    """A plane proposed on the first row alone with the floor's direction (the offset Hough's
    peak of the rows round a plate's rounded edge) has the row's spread (7.5 degrees): it grows
    onto the floor, whose area then sets the bound; the region is the floor's, on the floor's
    exact plane, and the row stays the fillet's."""
    from houghcore.detectors.engine import Context, _mesh_parts
    from houghcore.detectors.regions import region
    from houghcore.io.load import from_arrays
    from houghcore.parameters import Parameters

    v, f, surface = _filleted_corner()
    mesh = from_arrays(v, f)
    ctx = Context(mesh, Parameters(kinds=("plane",), max_error=0.001))
    verts, faces, adjacency = _mesh_parts(mesh)
    first = _first_row(v, f, surface)
    # the floor's direction at the row's mean height (a ring of rows round a plate has the
    # floor's normal for its mean; here one straight row, so the direction is given)
    proposed = Plane([0, 0, 1.0], float(v[np.unique(f[first]), 2].mean()), faces=first)
    assert proposed.offset > 1e-4  # halfway up the row, off the floor
    got = region(proposed, verts, faces, ctx.frames, adjacency, np.ones(len(f), bool), ctx.tolerance)
    np.testing.assert_array_equal(got.faces, np.flatnonzero(surface == "floor"))
    assert np.abs(got.normal - [0, 0, 1]).max() <= 1e-12 and abs(got.offset) <= 1e-12


def test_the_agreement_is_rounding_on_a_cad_face_and_the_noise_on_a_scan():
    """An exact face's bound is :data:`MIN_AGREEMENT` for every face; a noisy face's is at least
    the tilt its noise gives each face and four times its spread, so the region of every side
    of a noisy box keeps all its faces."""
    from houghcore.detectors.engine import run
    from houghcore.detectors.plane import MIN_AGREEMENT, SPREAD_FACTOR, plane_agreement
    from houghcore.io.load import from_arrays
    from houghcore.parameters import Parameters

    v, f, surface = _filleted_corner()
    fr = face_frames(v, f)
    floor = np.flatnonzero(surface == "floor")
    exact = plane_agreement(v, f, fr, floor, np.array([0, 0, 1.0]), 0.0, max_angle=30.0)
    assert exact.spread <= 1e-6 and exact.sigma <= 1e-12
    assert np.all(exact(np.arange(len(f))) == MIN_AGREEMENT)

    clean = S.combine(S.box((0, 0, 0), (1.0, 1.5, 2.0), 3))
    scene = S.add_noise(clean, 0.005, rng=3)
    fr = face_frames(scene.vertices, scene.faces)
    truth = face_frames(clean.vertices, clean.faces).normals
    res = run(from_arrays(scene.vertices, scene.faces), Parameters(kinds=("plane",), max_error=0.01))
    assert len(res.primitives) == 6
    for p in res.primitives:
        side = np.flatnonzero(truth @ p.normal > 0.999)
        np.testing.assert_array_equal(p.faces, side)
        bound = plane_agreement(scene.vertices, scene.faces, fr, side, p.normal, p.offset, max_angle=30.0)
        assert bound.spread > 1.0 and bound.sigma == pytest.approx(0.005, rel=0.3)
        assert np.all(bound(side) >= SPREAD_FACTOR * bound.spread)

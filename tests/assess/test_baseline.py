"""Quadric decimation to a byte budget, the baseline the primitives are compared with."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.baseline import baseline_error, decimate_to_bytes
from houghcore.io.load import from_arrays, load_mesh
from houghcore.io.objtext import obj_text


@pytest.fixture(scope="module")
def ico4():
    part = S.icosphere((0.5, -1.0, 2.0), 1.5, 4)  # 2562 V, 5120 F
    return from_arrays(part.vertices, part.faces, number_format="%.6f")


def _bytes(v, f, fmt="%.6f"):
    return len(obj_text(v, f, number_format=fmt).encode())


@pytest.mark.parametrize("fraction", [0.8, 0.3, 0.05])
def test_decimated_obj_fits_the_target_within_five_percent(ico4, fraction):
    target = int(fraction * _bytes(ico4.vertices, ico4.faces))
    d = decimate_to_bytes(ico4, target)
    assert d.fits and d.decimated
    assert d.bytes == _bytes(d.vertices, d.faces) <= target
    assert d.bytes >= 0.95 * target
    v, f, b = d  # unpacks as a tuple
    assert b == d.bytes and len(np.unique(f)) == len(v)  # no unused vertices


def test_a_target_the_mesh_already_meets_returns_it_unchanged_with_zero_error(ico4):
    own = _bytes(ico4.vertices, ico4.faces)
    d = decimate_to_bytes(ico4, own)
    assert not d.decimated and d.fits and d.bytes == own
    np.testing.assert_array_equal(d.vertices, ico4.vertices)
    np.testing.assert_array_equal(d.faces, ico4.faces)
    out = baseline_error(ico4, own + 1000, samples=5000)
    assert out["faces"] == ico4.n_faces and out["bytes"] == own
    assert out["error"]["hausdorff"] <= 1e-12 * ico4.diagonal


def test_error_grows_as_the_target_shrinks(ico4):
    own = _bytes(ico4.vertices, ico4.faces)
    runs = [baseline_error(ico4, int(k * own), samples=20_000) for k in (0.6, 0.2, 0.05)]
    faces = [r["faces"] for r in runs]
    h = [r["error"]["hausdorff"] for r in runs]
    mean = [r["error"]["mean"] for r in runs]
    assert faces[0] > faces[1] > faces[2]
    assert 0 < h[0] < h[1] < h[2]
    assert 0 < mean[0] < mean[1] < mean[2]
    # a decimated sphere stays near it: well under its radius, and it shrinks inward
    assert h[2] < 0.1 * 1.5
    assert runs[0]["edges"] == 3 * runs[0]["faces"] // 2  # still a closed surface


def test_a_target_too_small_gives_the_smallest_mesh_and_says_so(ico4):
    d = decimate_to_bytes(ico4, 10)
    assert not d.fits and d.decimated
    assert 0 < len(d.faces) <= 8 and d.bytes > 10


def test_deterministic(ico4):
    target = int(0.25 * _bytes(ico4.vertices, ico4.faces))
    a, b = decimate_to_bytes(ico4, target), decimate_to_bytes(ico4, target)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    assert baseline_error(ico4, target, samples=3000) == baseline_error(ico4, target, samples=3000)


def test_unshared_corners_are_merged_so_the_mesh_can_be_decimated(ico4):
    soup = from_arrays(
        ico4.vertices[ico4.faces].reshape(-1, 3), np.arange(3 * ico4.n_faces).reshape(-1, 3), number_format="%.6f"
    )  # an STL-style triangle soup
    target = int(0.3 * _bytes(ico4.vertices, ico4.faces))
    d = decimate_to_bytes(soup, target)
    assert d.fits and 0.95 * target <= d.bytes <= target


def test_number_format_sets_the_bytes(ico4):
    target = int(0.3 * _bytes(ico4.vertices, ico4.faces))
    d = decimate_to_bytes(ico4, target, number_format="%.3f")
    assert d.bytes == _bytes(d.vertices, d.faces, "%.3f") <= target
    assert len(d.faces) > len(decimate_to_bytes(ico4, target).faces)  # shorter numbers, more faces


def test_bad_target_raises(ico4):
    for bad in (0, -5, 1.5, True):
        with pytest.raises(ValueError, match="target_bytes"):
            decimate_to_bytes(ico4, bad)


def test_cow_at_the_bytes_of_a_small_budget(shared_models):
    cow = load_mesh(shared_models / "cow.obj")
    target = 60_000
    out = baseline_error(cow, target, samples=10_000)
    assert out["fits"] and 0.95 * target <= out["bytes"] <= target
    assert out["error"]["relative"]["hausdorff"] < 0.05  # still a cow


def _soup(mesh_v, mesh_f, noise, rng=0):
    """The mesh as an STL holds it: three corners per facet, each off by up to ``noise`` (a CAD
    exporter's 1e-15 where corners meet)."""
    v = mesh_v[mesh_f.reshape(-1)]
    v = v + np.random.default_rng(rng).uniform(-noise, noise, v.shape)
    return v, np.arange(len(v)).reshape(-1, 3)


def _welded_copy(mesh):
    from houghcore.io.objsize import working_parts

    return from_arrays(*working_parts(mesh), number_format=mesh.number_format)


def _same_error(soup, welded, target):
    """The baseline's error on the soup and on its welded copy, at the same target bytes."""
    a = baseline_error(soup, target, samples=20_000)
    b = baseline_error(welded, target, samples=20_000)
    assert a["faces"] == b["faces"] and a["bytes"] == b["bytes"]
    return a["error"]["relative"]["hausdorff"], b["error"]["relative"]["hausdorff"]


def test_a_soup_is_decimated_as_its_welded_copy():
    """A sphere and a box as an STL soup with 1e-15 noise at the corners: the decimation
    merged exact positions only, so the soup's corners stayed apart and could not collapse."""
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 3))
    soup = from_arrays(*_soup(sc.vertices, sc.faces, 1e-15), number_format="%.9g")
    assert soup.is_soup
    welded = _welded_copy(soup)
    assert welded.n_vertices == len(sc.vertices) and not welded.is_soup
    target = int(0.3 * _bytes(welded.vertices, welded.faces, "%.9g"))
    hs, hw = _same_error(soup, welded, target)
    # the same decimation; the 1e-15 noise and the sampling (same seed) move it by far less
    # than one edge of the coarse sphere (about 0.3 of its unit radius)
    assert hs == pytest.approx(hw, rel=1e-6, abs=1e-9) and hw < 0.05


def test_angle_block_is_decimated_as_its_welded_copy(shared_models):
    """angle_block.STL at the bytes of its simplified file at 0.1 %: the baseline reported
    19.85 % on the soup as read, 0.100 % on the same part written as a welded PLY."""
    path = shared_models / "cad" / "angle_block.STL"
    if not path.is_file():
        pytest.skip(f"{path} not available")
    soup = load_mesh(path)
    assert soup.is_soup
    welded = _welded_copy(soup)
    target = 17_000  # about the simplified file's size at --kinds all --max-error 0.001
    hs, hw = _same_error(soup, welded, target)
    assert hs == pytest.approx(hw, rel=1e-6, abs=1e-9) and hw < 0.01, (hs, hw)


def test_the_peer_is_taken_at_its_best_of_the_hybrids_aggressiveness(ico4):
    """The baseline decimates at every aggressiveness the hybrid's own rest decimation tries
    and keeps the most accurate at the bytes: the hybrid is never compared with a setting it
    does not use itself."""
    from houghcore.assess.baseline import best_decimation
    from houghcore.assess.error import compare_meshes
    from houghcore.model.hybrid import AGGRESSIVENESS

    noisy = from_arrays(S.add_noise(S.combine(S.icosphere((0, 0, 0), 1.0, 4)), 0.01, rng=4).vertices, ico4.faces)
    target = int(0.1 * _bytes(noisy.vertices, noisy.faces))
    each = []
    for agg in AGGRESSIVENESS:
        d = decimate_to_bytes(noisy, target, aggressiveness=agg)
        each.append(compare_meshes(noisy, d.vertices, d.faces, samples=4000, rng=0).hausdorff)
    assert len(set(each)) == len(AGGRESSIVENESS)  # the settings decimate differently
    got, report = best_decimation(noisy, target, samples=4000, rng=0)
    assert got.bytes <= target and report.hausdorff == min(each)
    assert baseline_error(noisy, target, samples=4000)["error"]["hausdorff"] == pytest.approx(min(each))

"""Hausdorff distance to convergence (houghcore.assess.converged.converged_compare / converged_hausdorff):
against brute-force dense sampling and MeshLab's."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.baseline import merged_vertices
from houghcore.assess.converged import CONVERGED_RTOL, converged_compare, converged_hausdorff
from houghcore.assess.error import compare_meshes, hausdorff
from houghcore.io.load import from_arrays
from houghcore.kinds import Sphere
from houghcore.pipeline import simplify


@pytest.fixture(scope="module")
def blob_and_decimation():
    """A bumpy sphere (its peaks of error lie inside faces) and a coarse quadric decimation."""
    part = S.icosphere((0, 0, 0), 1.0, 3)
    v = np.asarray(part.vertices, float)
    v *= 1 + 0.08 * np.sin(5 * v[:, :1]) * np.cos(4 * v[:, 1:2])
    mesh = from_arrays(v, part.faces, number_format="%.6f")
    import fast_simplification

    dv, df = fast_simplification.simplify(*merged_vertices(mesh.vertices, mesh.faces), target_count=60)
    return mesh, np.asarray(dv, float), np.asarray(df, np.int64)


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_converged_hausdorff_matches_brute_force_dense_sampling(blob_and_decimation):
    mesh, dv, df = blob_and_decimation
    dense = compare_meshes(mesh, dv, df, samples=3_000_000, rng=11).hausdorff  # ~2,500 samples per face
    conv = converged_compare(mesh, dv, df)
    assert conv.hausdorff >= (1 - 0.01) * dense  # never (much) below dense sampling ...
    assert conv.hausdorff <= (1 + 0.02) * dense  # ... and a lower bound, so not far above
    assert conv.hausdorff >= compare_meshes(mesh, dv, df).hausdorff  # at least the default sampling's
    again = converged_compare(mesh, dv, df)
    assert again.hausdorff == conv.hausdorff  # deterministic


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_converged_hausdorff_of_a_simplified_model_is_its_sagitta():
    part = S.icosphere((0.3, 0, 0), 2.0, 2)  # chords under a sphere of radius 2
    mesh = from_arrays(part.vertices, part.faces, number_format="%.6f")
    simp = simplify(mesh, [Sphere((0.3, 0, 0), 2.0, faces=np.arange(mesh.n_faces))])
    t = mesh.vertices[mesh.faces]
    c = t.mean(axis=1) - (0.3, 0, 0)
    # the deepest point of each face below the sphere is its nearest to the centre (face plane foot)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    sagitta = float((2.0 - np.abs(np.einsum("ij,ij->i", c, n))).max())
    conv = converged_hausdorff(mesh, simp)
    assert conv.hausdorff == pytest.approx(sagitta, rel=0.01)
    assert conv.hausdorff >= hausdorff(mesh, simp).hausdorff * (1 - 1e-12)


def _meshlab_hausdorff(a_v, a_f, b_v, b_f, samples: int) -> float:
    pymeshlab = pytest.importorskip("pymeshlab")
    out = 0.0
    for (sv, sf), (tv, tf) in (((a_v, a_f), (b_v, b_f)), ((b_v, b_f), (a_v, a_f))):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(np.asarray(sv, float), np.asarray(sf, np.int32)))
        ms.add_mesh(pymeshlab.Mesh(np.asarray(tv, float), np.asarray(tf, np.int32)))
        r = ms.get_hausdorff_distance(
            sampledmesh=0, targetmesh=1, samplevert=True, sampleedge=True, sampleface=True, samplenum=samples
        )
        out = max(out, float(r["max"]))
    return out


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_converged_hausdorff_agrees_with_meshlab(blob_and_decimation):
    pytest.importorskip("pymeshlab")
    mesh, dv, df = blob_and_decimation
    lab = _meshlab_hausdorff(mesh.vertices, mesh.faces, dv, df, 500_000)
    conv = converged_compare(mesh, dv, df).hausdorff
    # both are sampled lower bounds of the same distance: within MeshLab's sampling gap
    assert conv == pytest.approx(lab, rel=0.02)
    assert conv >= (1 - 0.005) * lab


def _square(z: float, dx: float = 0.0):
    v = np.array([[0, 0, z], [1, 0, z], [1, 1, z], [0, 1, z]], float) + [dx, 0, 0]
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def test_hausdorff_bounds_bracket_the_exact_distance_of_two_offset_squares():
    """Unit squares ``h`` apart and shifted ``dx`` sideways: the farthest point of either is a
    corner off the other's edge, ``sqrt(h**2 + dx**2)`` away."""
    from houghcore.assess.converged import hausdorff_bounds

    h, dx = 0.01, 0.02
    exact = np.hypot(h, dx)
    mesh = from_arrays(*_square(0.0))
    lower, upper = hausdorff_bounds(mesh, *_square(h, dx), rtol=1e-3)
    assert lower == pytest.approx(exact, rel=1e-12) and lower <= upper <= exact * (1 + 1e-3)


def test_hausdorff_bounds_tell_only_what_is_asked():
    """``above``: the search stops at the first distance past it (the upper bound unknown);
    ``below``: triangles that cannot exceed it are not refined, so the upper bound is only
    known to be under it."""
    from houghcore.assess.converged import hausdorff_bounds

    h, dx = 0.01, 0.02
    exact = np.hypot(h, dx)
    mesh = from_arrays(*_square(0.0))
    lower, upper = hausdorff_bounds(mesh, *_square(h, dx), above=0.5 * exact)
    assert 0.5 * exact < lower <= exact * (1 + 1e-12) and upper == np.inf
    lower, upper = hausdorff_bounds(mesh, *_square(h, dx), below=2 * exact)
    assert lower <= exact * (1 + 1e-12) and exact <= upper * (1 + 1e-12) and upper <= 2 * exact
    assert upper > (1 + CONVERGED_RTOL) * lower  # left unrefined: without ``below`` it is within rtol

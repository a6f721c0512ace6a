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

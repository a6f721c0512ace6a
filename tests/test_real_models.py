"""The real meshes in ../shared/models (skipped cleanly when that folder is absent)."""

import json

import numpy as np
import pytest

from houghcore.cli.main import main
from houghcore.detectors.engine import run
from houghcore.io.load import load_mesh, mesh_stats
from houghcore.parameters import Parameters, budget_of
from houghcore.pipeline import simplify, table_row


def test_cow_counts_match_table_one(shared_models):
    st = mesh_stats(load_mesh(shared_models / "cow.obj"))
    assert (st.vertices, st.edges, st.faces, st.bytes) == (2903, 8706, 5804, 180177)


def test_exact_unit_sphere_is_found_whole(shared_models):
    mesh = load_mesh(shared_models / "sphere.obj")
    (s,) = run(mesh, Parameters()).primitives
    assert np.linalg.norm(s.center) < 1e-4 and s.radius == pytest.approx(1.0, abs=1e-4)
    assert len(s.faces) == mesh.n_faces  # every face replaced
    row = table_row(mesh, simplify(mesh, [s]))
    assert row.after.faces == 0 and row.after.vertices == 0 and row.decrease("bytes") > 99


@pytest.mark.parametrize("name", ["cow", "spot", "penguin", "human_man"])
def test_one_sphere_on_real_meshes_is_consistent(shared_models, name):
    mesh = load_mesh(shared_models / f"{name}.obj")
    params = Parameters(spheres=1)
    (s,) = run(mesh, params).primitives
    # the sphere's centre lies inside the mesh's bounding box and its faces lie on it
    lo, hi = mesh.bounds
    assert np.all(s.center > lo) and np.all(s.center < hi)
    d = np.abs(np.linalg.norm(mesh.vertices[mesh.faces[s.faces]] - s.center, axis=2) - s.radius)
    assert d.max() <= budget_of(params) * mesh.diagonal * (1 + 1e-9)  # within the budget
    row = table_row(mesh, simplify(mesh, [s]))
    assert row.after.faces == mesh.n_faces - len(s.faces)
    assert 0 < row.decrease("bytes") < 100 and row.after.vertices < row.before.vertices


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_simplified_spot_keeps_its_texture_coordinates(shared_models, tmp_path):
    """Table I compares like with like: the textured input against a textured output."""
    import io

    src, out = shared_models / "spot.obj", tmp_path / "spot.obj"
    mesh = load_mesh(src)
    printed = io.StringIO()
    assert main(["simplify", str(src), "-o", str(out), "--json"], out=printed) == 0
    d = json.loads(printed.getvalue())
    after = d["table"]["after"]
    assert after["bytes"] == out.stat().st_size
    replaced = sorted(
        f for p in json.loads((tmp_path / "spot.primitives.json").read_text())["primitives"] for f in p["faces"]
    )
    kept = np.setdiff1d(np.arange(mesh.n_faces), replaced)
    back = load_mesh(out)
    assert back.n_faces == after["faces"] == len(kept) and back.texcoord_format == mesh.texcoord_format
    np.testing.assert_array_equal(back.vertices[back.faces], mesh.vertices[mesh.faces[kept]])
    np.testing.assert_array_equal(back.texcoords[back.face_texcoords], mesh.texcoords[mesh.face_texcoords[kept]])
    # the bytes shrink about as much as the faces (they shrank 46 % when the vt lines were dropped)
    faces_less = 1 - len(kept) / mesh.n_faces
    bytes_less = 1 - after["bytes"] / mesh.file_bytes
    assert 0 < bytes_less < faces_less + 0.02

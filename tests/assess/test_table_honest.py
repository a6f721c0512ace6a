"""Table I compares like with like: before and after are both the OBJ this tool writes (same
writer, number formats, header), a triangle soup is counted and written welded by position,
and the input file as read is reported beside (File #V, File size)."""

import json

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.metrics import HEADER, format_table
from houghcore.cli.batch import table_row_from_dict
from houghcore.io.export import output_parts, simplified_obj_text, write_obj, write_simplified
from houghcore.io.load import WELD_TOLERANCE, from_arrays, load_mesh, weld_by_position
from houghcore.kinds import Sphere
from houghcore.pipeline import simplify, table_row

HEADER_LINES = ["####", "# made by a test", "#", "# Vertices: many"]


@pytest.fixture(scope="module")
def scene():
    """An icosphere (faces 0..319) and a box: an indexed mesh with shared vertices."""
    return S.combine(S.icosphere((0.5, 0.2, 0.1), 1.0, 2), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 2))


def _write(path, scene, kind):
    import trimesh

    if kind == "obj":
        write_obj(path, scene.vertices, scene.faces, number_format="%.6f", header_lines=HEADER_LINES)
    else:
        data = trimesh.Trimesh(scene.vertices, scene.faces, process=False).export(
            file_type={"ply": "ply", "stl": "stl", "stl_ascii": "stl_ascii"}[kind]
        )
        path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


@pytest.mark.parametrize("kind, suffix", [("obj", ".obj"), ("ply", ".ply"), ("stl", ".stl"), ("stl_ascii", ".stl")])
def test_no_substitution_is_exactly_zero_percent_in_every_format(tmp_path, scene, kind, suffix):
    path = _write(tmp_path / f"m{suffix}", scene, kind)
    mesh = load_mesh(path)
    row = table_row(mesh, simplify(mesh, []))
    assert row.before == row.after and row.decrease("bytes") == 0.0
    assert "| 0.00 % |" in format_table([row], "md")
    assert row.file_bytes == path.stat().st_size and row.file_vertices == mesh.n_vertices
    # counted on what is written: the indexed scene itself, a soup welded back to it
    assert (row.before.vertices, row.before.faces) == (len(scene.vertices), len(scene.faces))
    assert row.before.bytes == len(simplified_obj_text(mesh, simplify(mesh, [])).encode())
    if kind.startswith("stl"):
        assert mesh.is_soup and row.file_vertices == 3 * len(scene.faces)


def test_obj_header_is_counted_on_both_sides(tmp_path, scene):
    path = _write(tmp_path / "m.obj", scene, "obj")
    mesh = load_mesh(path)
    assert mesh.header_lines == tuple(HEADER_LINES)
    row = table_row(mesh, simplify(mesh, []))
    assert row.before.bytes == row.file_bytes  # our own file: reproduced byte for byte
    plain = from_arrays(scene.vertices, scene.faces, number_format="%.6f")
    assert row.before.bytes == table_row(plain, simplify(plain, [])).before.bytes + sum(
        len(h) + 1 for h in HEADER_LINES
    )


def test_header_survives_a_simplify_round_trip(tmp_path, scene):
    src = _write(tmp_path / "in.obj", scene, "obj")
    mesh = load_mesh(src)
    simp = simplify(mesh, [Sphere(np.array([0.5, 0.2, 0.1]), 1.0, faces=np.arange(320))])
    written = write_simplified(tmp_path / "out.obj", mesh, simp, parameters={})
    text = (tmp_path / "out.obj").read_text()
    assert text.splitlines()[: len(HEADER_LINES)] == HEADER_LINES and text.splitlines()[len(HEADER_LINES)][:2] == "v "
    back = load_mesh(tmp_path / "out.obj")
    assert back.header_lines == tuple(HEADER_LINES)  # the #sphere line is not header
    assert written["bytes"] == table_row(mesh, simp).after.bytes
    again = tmp_path / "again.obj"
    write_simplified(again, back, simplify(back, []), parameters={})
    assert load_mesh(again).header_lines == tuple(HEADER_LINES)  # not doubled
    assert table_row(back, simplify(back, [])).decrease("bytes") == 0.0


def test_obj_header_is_the_comments_before_the_first_record(tmp_path):
    path = tmp_path / "h.obj"
    path.write_text(
        "# one\n\n#two  \n  # indented\n#sphere 0 0 0 1\nv 0 0 0\n# not header\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    )
    assert load_mesh(path).header_lines == ("# one", "#two  ", "# indented")
    path.write_text("v 0 0 0\n# late\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert load_mesh(path).header_lines == ()


def _cube_soup():
    import trimesh

    box = trimesh.creation.box((2.0, 2.0, 2.0))
    return np.asarray(box.vertices)[np.asarray(box.faces)].reshape(-1, 3), np.arange(36).reshape(-1, 3)


def test_stl_soup_of_a_cube_counts_8_vertices_and_18_edges(tmp_path):
    import trimesh

    v, f = _cube_soup()
    path = tmp_path / "cube.stl"
    path.write_bytes(trimesh.Trimesh(v, f, process=False).export(file_type="stl"))
    mesh = load_mesh(path)
    assert mesh.n_vertices == 36 and mesh.is_soup
    row = table_row(mesh, simplify(mesh, []))
    assert (row.before.vertices, row.before.edges, row.before.faces) == (8, 18, 12)
    assert (row.file_vertices, row.file_bytes) == (36, 84 + 50 * 12) and row.decrease("bytes") == 0.0


def test_weld_rule_merges_noise_not_distinct_corners():
    v, f = _cube_soup()
    v = v + 1.0  # corners at 0 and 2
    noisy = v.copy()
    zero = noisy == 0
    noisy[zero & (np.arange(36) % 3 == 0)[:, None]] = 1e-17  # exporter noise around zero
    noisy[zero & (np.arange(36) % 3 == 1)[:, None]] = -0.0
    index, welded = weld_by_position(noisy, WELD_TOLERANCE * np.sqrt(12.0))
    assert len(welded) == 8 and index.max() == 7 and index[0] == 0
    assert np.abs(welded[index] - noisy).max() <= 1e-16
    near = v.copy()
    near[0] += 1e-6  # a real, if close, corner: kept apart
    assert len(weld_by_position(near, WELD_TOLERANCE * np.sqrt(12.0))[1]) == 9
    assert len(weld_by_position(noisy)[1]) > 8  # exact equality would not weld the noise
    m = from_arrays(noisy, f)
    assert m.is_soup and table_row(m, simplify(m, [])).before.vertices == 8


def test_substituted_soup_is_written_welded_and_valid(tmp_path, scene):
    src = _write(tmp_path / "soup.stl", scene, "stl")
    mesh = load_mesh(src)
    sphere = Sphere(np.array([0.5, 0.2, 0.1]), 1.0, faces=np.arange(320))
    simp = simplify(mesh, [sphere])
    row = table_row(mesh, simp)
    written = write_simplified(tmp_path / "out.obj", mesh, simp, parameters={})
    back = load_mesh(tmp_path / "out.obj")
    assert written["bytes"] == row.after.bytes == (tmp_path / "out.obj").stat().st_size
    assert (
        (back.n_vertices, back.n_faces)
        == (row.after.vertices, row.after.faces)
        == (len(scene.vertices) - 162, len(scene.faces) - 320)
    )  # the box, welded as it was indexed
    assert row.after.edges == 3 * row.after.faces // 2  # a closed box
    # same faces in the same order, at the same positions; the primitive still names input faces
    np.testing.assert_allclose(
        back.vertices[back.faces], mesh.vertices[mesh.faces[simp.kept_faces]], rtol=1e-7, atol=1e-7
    )
    part = output_parts(mesh, simp)
    np.testing.assert_array_equal(part.kept_faces, np.arange(320, len(scene.faces)))
    side = json.loads((tmp_path / "out.primitives.json").read_text())
    assert side["primitives"][0]["faces"] == list(range(320))


def test_real_cad_soup_counts_welded(shared_models):
    """plate_holes.STL: README of shared/models/cad says V 618, E 1,878 after merging, F 1,252."""
    path = shared_models / "cad" / "plate_holes.STL"
    mesh = load_mesh(path)
    row = table_row(mesh, simplify(mesh, []))
    assert (row.before.vertices, row.before.edges, row.before.faces) == (618, 1878, 1252)
    assert (row.file_vertices, row.file_bytes) == (3756, 62684) and row.decrease("bytes") == 0.0


@pytest.mark.parametrize("name, v, e", [("angle_block.STL", 352, 1056), ("octagonal_pocket.stl", 1631, 4893)])
def test_real_cad_soups_with_noise_at_zero_weld_as_the_readme_counts(shared_models, name, v, e):
    mesh = load_mesh(shared_models / "cad" / name)
    row = table_row(mesh, simplify(mesh, []))
    assert (row.before.vertices, row.before.edges) == (v, e)


def test_file_columns_in_every_format_and_the_dict_round_trip(tmp_path, scene):
    mesh = load_mesh(_write(tmp_path / "m.stl", scene, "stl"))
    row = table_row(mesh, simplify(mesh, [Sphere(np.array([0.5, 0.2, 0.1]), 1.0, faces=np.arange(320))]))
    arrays = from_arrays(scene.vertices, scene.faces)
    no_file = table_row(arrays, simplify(arrays, []))
    assert no_file.file_bytes is None and no_file.file_vertices == len(scene.vertices)
    assert table_row_from_dict(json.loads(json.dumps(row.as_dict()))) == row
    assert table_row_from_dict(no_file.as_dict()) == no_file
    assert HEADER[-2:] == ("File #V", "File size")
    md = format_table([row, no_file], "md").splitlines()
    assert md[0].endswith("| % decrease | File #V | File size |")
    assert md[2].endswith(f"| {3 * len(scene.faces):,} | {row.file_bytes / 1000:.0f}kB |")
    assert md[3].endswith("| — |")  # no file: no size
    assert md[4].endswith(f"| {row.file_bytes / 1000:.2f}kB |")  # the average of the rows that have one
    csv = format_table([row, no_file], "csv").splitlines()
    assert csv[0].endswith(",File #V,File size") and csv[1].endswith(f",{3 * len(scene.faces)},{row.file_bytes}")
    assert csv[2].endswith(",")
    js = json.loads(format_table([row, no_file], "json"))
    assert js["rows"][0]["file_bytes"] == row.file_bytes and js["rows"][1]["file_bytes"] is None
    assert js["average"]["File size"] == row.file_bytes and js["std_dev"]["File size"] == 0.0

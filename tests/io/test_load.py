"""houghcore.io.load: exact counts and order for every format, number formats, bad inputs."""

from __future__ import annotations

import base64
import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from houghcore.io._parse import detect_number_format
from houghcore.io.errors import MeshError
from houghcore.io.load import Mesh, count_edges, from_arrays, load_mesh, mesh_stats

MODELS = Path(__file__).resolve().parents[2].parent / "shared" / "models"

# A tetrahedron, a quad and a pentagon; coordinates exact in float32.
V = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [2, 0, 0],
        [3, 0, 0],
        [3, 1, 0],
        [2, 1, 0],
        [4, 0, 0.5],
        [5, 0, 0.5],
        [5.5, 1, 0.5],
        [4.5, 1.5, 0.5],
        [3.75, 1, 0.5],
    ],
    dtype=np.float64,
)
POLYS = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2], [4, 5, 6, 7], [8, 9, 10, 11, 12], [1, 1, 2]]
# fan triangulation in place; the degenerate last triangle is kept
TRIS = np.array(
    [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2], [4, 5, 6], [4, 6, 7], [8, 9, 10], [8, 10, 11], [8, 11, 12], [1, 1, 2]]
)
SPLIT = 2


def obj_bytes(verts=V, polys=POLYS) -> bytes:
    return (
        "# test\n"
        + "".join("v %.6f %.6f %.6f\n" % tuple(v) for v in verts)
        + "".join("f " + " ".join(str(i + 1) for i in p) + "\n" for p in polys)
    ).encode()


def off_bytes() -> bytes:
    return (
        "OFF\n# comment\n%d %d 0\n" % (len(V), len(POLYS))
        + "".join("%.4f %.4f %.4f\n" % tuple(v) for v in V)
        + "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in POLYS)
    ).encode()


def ply_header(fmt, vtype="float", nv=None, nf=None) -> bytes:
    nv, nf = len(V) if nv is None else nv, len(POLYS) if nf is None else nf
    return (
        f"ply\nformat {fmt} 1.0\ncomment made by the test\nelement vertex {nv}\n"
        f"property {vtype} x\nproperty {vtype} y\nproperty {vtype} z\nproperty uchar red\n"
        f"element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()


def ply_ascii() -> bytes:
    return (
        ply_header("ascii")
        + (
            "".join("%g %g %g 255\n" % tuple(v) for v in V)
            + "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in POLYS)
        ).encode()
    )


def ply_binary(order="<", vtype="float") -> bytes:
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    dt = np.dtype([("xyz", order + ("f4" if vtype == "float" else "f8"), 3), ("red", "u1")])
    rows = np.zeros(len(V), dt)
    rows["xyz"], rows["red"] = V, 255
    faces = b"".join(struct.pack(order + "B", len(p)) + np.array(p, order + "i4").tobytes() for p in POLYS)
    return ply_header(fmt, vtype) + rows.tobytes() + faces


def stl_ascii() -> bytes:
    vertex = "   vertex %.5f %.5f %.5f\n"
    body = "".join(
        " facet normal 0 0 0\n  outer loop\n" + "".join(vertex % tuple(V[i]) for i in t) + "  endloop\n endfacet\n"
        for t in TRIS
    )
    return f"solid test\n{body}endsolid test\n".encode()


def stl_binary(header=b"binary test") -> bytes:
    dt = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rows = np.zeros(len(TRIS), dt)
    rows["v"] = V[TRIS]
    return header.ljust(80, b" ") + struct.pack("<I", len(TRIS)) + rows.tobytes()


def glb_bytes() -> tuple[bytes, np.ndarray, np.ndarray]:
    """A two-node GLB written by trimesh, and the arrays expected back (node order, transform applied)."""
    import trimesh

    tet = trimesh.Trimesh(V[:4], TRIS[:4], process=False)
    rest = trimesh.Trimesh(V[4:], TRIS[4:9] - 4, process=False)
    shift = trimesh.transformations.translation_matrix([10, 0, 0])
    scene = trimesh.Scene()
    scene.add_geometry(rest, node_name="first", geom_name="rest", transform=shift)
    scene.add_geometry(tet, node_name="second", geom_name="tet")
    verts = np.concatenate([V[4:] + [10, 0, 0], V[:4]])
    faces = np.concatenate([TRIS[4:9] - 4, TRIS[:4] + len(V) - 4])
    return scene.export(file_type="glb"), verts, faces


def write(tmp_path, name, data) -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


STL_V, STL_F = V[TRIS].reshape(-1, 3), np.arange(3 * len(TRIS)).reshape(-1, 3)
FORMAT_CASES = {
    "obj": ("m.obj", obj_bytes, V, TRIS, SPLIT, "%.6f"),
    "off": ("m.off", off_bytes, V, TRIS, SPLIT, "%.4f"),
    "ply-ascii": ("m.ply", ply_ascii, V, TRIS, SPLIT, "%.6g"),
    "ply-binary-le-float": ("m.ply", ply_binary, V, TRIS, SPLIT, "%.9g"),
    "ply-binary-be-double": ("m.ply", lambda: ply_binary(">", "double"), V, TRIS, SPLIT, "%.17g"),
    "stl-ascii": ("m.stl", stl_ascii, STL_V, STL_F, 0, "%.5f"),
    "stl-binary": ("m.stl", stl_binary, STL_V, STL_F, 0, "%.9g"),
    "stl-binary-solid-header": ("m.stl", lambda: stl_binary(b"solid but binary"), STL_V, STL_F, 0, "%.9g"),
}


@pytest.mark.parametrize("case", list(FORMAT_CASES))
def test_every_format_keeps_file_order_and_counts(tmp_path, case):
    name, make, verts, faces, split, fmt = FORMAT_CASES[case]
    m = load_mesh(write(tmp_path, name, make()))
    np.testing.assert_array_equal(m.vertices, verts)
    np.testing.assert_array_equal(m.faces, faces)
    assert m.triangulated == split
    assert m.number_format == fmt
    assert m.source_format == name.split(".")[1]
    assert m.file_bytes == (tmp_path / name).stat().st_size
    assert m.vertices.dtype == np.float64 and m.faces.dtype == np.int64
    assert not m.vertices.flags.writeable and not m.faces.flags.writeable
    assert m.texcoords is m.face_texcoords is m.file_normals is m.face_file_normals is None


def test_glb_concatenates_nodes_in_file_order_with_transforms(tmp_path):
    data, verts, faces = glb_bytes()
    m = load_mesh(write(tmp_path, "m.glb", data))
    np.testing.assert_allclose(m.vertices, verts, atol=0)
    np.testing.assert_array_equal(m.faces, faces)
    assert (m.source_format, m.number_format, m.triangulated) == ("glb", "%.9g", 0)


def _gltf(tmp_path, nodes, scene_nodes, *, mode=4) -> Path:
    """A .gltf with one embedded buffer: mesh 0 = one triangle, mesh 1 = a points primitive."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes()
    idx = np.array([0, 1, 2], "<u2").tobytes() + b"\0\0"
    buf = pos + idx
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": scene_nodes}],
        "nodes": nodes,
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": mode}]},
            {"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]},
        ],
        "buffers": [
            {"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
    }
    p = tmp_path / "m.gltf"
    p.write_text(json.dumps(doc))
    return p


def test_gltf_walks_the_node_tree_depth_first_and_composes_transforms(tmp_path):
    # root 0 (translate x+10) has children [2, 1]; node 1 scales by 2; node 2 is a points mesh;
    # root 3 has the triangle untransformed but is listed first in the scene.
    nodes = [
        {"translation": [10, 0, 0], "children": [2, 1], "mesh": 0},
        {"scale": [2, 2, 2], "mesh": 0},
        {"mesh": 1},
        {"mesh": 0, "rotation": [0, 0, 1, 0]},
    ]  # 180 degrees about z
    m = load_mesh(_gltf(tmp_path, nodes, [3, 0]))
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    expected = np.concatenate([tri * [-1, -1, 1], tri + [10, 0, 0], tri * 2 + [10, 0, 0]])
    np.testing.assert_allclose(m.vertices, expected, atol=1e-12)
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [3, 4, 5], [6, 7, 8]])


def test_gltf_triangle_strip_and_mirroring_transform(tmp_path):
    m = load_mesh(_gltf(tmp_path, [{"mesh": 0, "scale": [-1, 1, 1]}], [0], mode=5))
    np.testing.assert_array_equal(m.faces, [[2, 1, 0]])  # winding flipped by the mirror
    np.testing.assert_allclose(m.vertices[1], [-1, 0, 0])


def test_obj_relative_indices_slashes_materials_and_continuations(tmp_path):
    text = (
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nusemtl a\nf 1/1/1 2/1/1 3/1/1\n"
        "v 0 0 1\nusemtl b\nf -4//1 -3//1 -1//1\nusemtl a\nf 2 3 \\\n 4\n  f 1 3 4\n"
    )
    m = load_mesh(write(tmp_path, "m.obj", text.encode()))
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 2, 3]])
    assert m.number_format == "%.6g"
    # corners without /vt or /vn are -1
    np.testing.assert_array_equal(m.face_texcoords, [[0, 0, 0], [-1, -1, -1], [-1, -1, -1], [-1, -1, -1]])
    np.testing.assert_array_equal(m.face_file_normals, [[0, 0, 0], [0, 0, 0], [-1, -1, -1], [-1, -1, -1]])
    np.testing.assert_array_equal(m.texcoords, [[0, 0]])
    np.testing.assert_array_equal(m.file_normals, [[0, 0, 1]])


QUAD_AND_RELATIVE = (
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0.25 0.5\nvt 0.75 0.5\nvt 0.5 1\nvt 0 0\nvn 0 0 1\nvn 0 0 -1\n"
    "f 1/1/1 2/2/1 3/3/1 4/4/1\n"  # a quad: its corners are fanned like its vertices
    "f -4/-4/-2 -2/-2/-2 -1/-1/-1\n"
)  # relative to the records read so far


def test_obj_texture_coordinates_and_normals_per_corner(tmp_path):
    m = load_mesh(write(tmp_path, "m.obj", QUAD_AND_RELATIVE.encode()))
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [0, 2, 3], [0, 2, 3]])
    np.testing.assert_array_equal(m.face_texcoords, [[0, 1, 2], [0, 2, 3], [0, 2, 3]])
    np.testing.assert_array_equal(m.face_file_normals, [[0, 0, 0], [0, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(m.texcoords, [[0.25, 0.5], [0.75, 0.5], [0.5, 1], [0, 0]])
    np.testing.assert_array_equal(m.file_normals, [[0, 0, 1], [0, 0, -1]])
    assert (m.triangulated, m.texcoord_format, m.normal_format) == (1, "%.6g", "%.6g")
    assert m.texcoords.dtype == np.float64 and m.face_texcoords.dtype == np.int64
    assert not m.texcoords.flags.writeable and not m.face_file_normals.flags.writeable


@pytest.mark.parametrize(
    "records, faces, texcoords, normals",
    [
        ("vt 0.5 0.25 0.125\nvt 1 1 1\n", "f 1/1 2/2 3/1\n", [[0.5, 0.25, 0.125], [1, 1, 1]], None),  # 3 kept
        ("vt 0.5 0.25\nvt 1 1 1\n", "f 1/1 2/2 3/1\n", [[0.5, 0.25, 0], [1, 1, 1]], None),  # w = 0 default
        ("vt 0.5\n", "f 1/1 2/1 3/1\n", [[0.5]], None),  # u only
        ("vn 0 0 1\n", "f 1//1 2//1 3//1\n", None, [[0, 0, 1]]),
        ("vn nan nan nan\n", "f 1//1 2//1 3//1\n", None, [[np.nan] * 3]),  # kept as written
        ("", "f 1/1/1 2/1/1 3/1/1\n", None, None),  # indices without records: ignored
        ("vt x y\nvn 0 0\n", "f 1 2 3\n", None, None),  # records no face uses: not read
    ],
)
def test_obj_corner_attribute_variants(tmp_path, records, faces, texcoords, normals):
    m = load_mesh(write(tmp_path, "m.obj", ("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + records + faces).encode()))
    np.testing.assert_array_equal(m.faces, [[0, 1, 2]])
    for got, want in ((m.texcoords, texcoords), (m.file_normals, normals)):
        assert (got is None) == (want is None)
        if want is not None:
            np.testing.assert_array_equal(got, want)


def _obj_text_strategy():
    """Valid OBJ text whose faces all have one corner shape, in varied spacing and index style."""
    number = st.floats(-10, 10, allow_nan=False).map(lambda x: "%.6g" % x)

    @st.composite
    def build(draw):
        nv, nt, nn = draw(st.integers(3, 7)), draw(st.integers(1, 4)), draw(st.integers(1, 4))
        shape = draw(st.sampled_from(["{v}", "{v}/{t}", "{v}/{t}/{n}", "{v}//{n}"]))
        gap = draw(st.sampled_from([" ", "\t", "  ", " \t"]))
        lines = [gap.join(["v"] + draw(st.lists(number, min_size=3, max_size=3))) for _ in range(nv)]
        lines += [gap.join(["vt"] + draw(st.lists(number, min_size=2, max_size=3))) for _ in range(nt)]
        lines += [gap.join(["vn"] + draw(st.lists(number, min_size=3, max_size=3))) for _ in range(nn)]
        lines.append(draw(st.sampled_from(["# comment", "usemtl a", "g part", "s off"])))

        def index(n):
            k = draw(st.integers(1, n))
            return str(-k if draw(st.booleans()) else k)

        for _ in range(draw(st.integers(1, 6))):
            corners = [shape.format(v=index(nv), t=index(nt), n=index(nn)) for _ in range(draw(st.integers(3, 5)))]
            lines.append(gap.join(["f"] + corners) + draw(st.sampled_from(["", " "])))
        return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\r\n"]))

    return build()


def _read_both_ways(text: str):
    """``read_obj`` as is, and with the line-by-line readers only (each a dict or the error message)."""
    from unittest import mock

    from houghcore.io import obj as obj_reader
    from houghcore.io._parse import ParseError

    def attempt():
        try:
            return obj_reader.read_obj(text.encode())
        except ParseError as exc:
            return str(exc)

    fast = attempt()
    with (
        mock.patch.object(obj_reader, "_face_corners", obj_reader._face_corners_by_line),
        mock.patch.object(obj_reader, "_numbers", obj_reader._numbers_by_line),
    ):
        return fast, attempt()


def _assert_same_fields(fast, slow):
    assert type(fast) is type(slow), (fast, slow)
    if isinstance(fast, str):
        assert fast == slow
        return
    assert fast.keys() == slow.keys()
    for key in fast:
        if isinstance(fast[key], np.ndarray) or isinstance(slow[key], np.ndarray):
            np.testing.assert_array_equal(fast[key], slow[key], err_msg=key)
            assert fast[key].dtype == slow[key].dtype
        else:
            assert fast[key] == slow[key], key


@pytest.mark.parametrize(
    "faces",
    [
        "f 1/1/1 2 3/1\n",  # as many slashes as a uniform v/vt face, but mixed
        "f 1//1 2/1/1 3/1/1\n",  # v//vn among v/vt/vn
        "f 1//1 2/1/1 3//\n",  # ... with as many numbers as three v//vn corners
        "f 1//1 2/1/1 //1\n",
        "f 1//1 2/1/1 /1/\n",
        "f 1/1 2/ 3/1\n",  # an empty vt field
        "f 1/1/1 2/1/1 3/1/1\nf 1/1 2/1 3/1 1/1 2/1 3/1\n",  # 2 slashes per token on average only
        "f /1 2/1 3/1\n",  # an empty vertex field
        "f 1/1 2/1 3/1/\n",
        "f 1 2 3\nf 1/1 2/1 3/1\n",  # faces with and without texture coordinates
        "f 1/1 2\x01/1 3/1\n",  # a control byte inside a corner
        "f 1/1 2/1 3/1 # comment\n",
    ],
)
def test_obj_irregular_corners_read_like_line_by_line(faces):
    fast, slow = _read_both_ways("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n" + faces)
    _assert_same_fields(fast, slow)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@settings(max_examples=80, deadline=None, database=None)
@given(text=_obj_text_strategy())
def test_obj_vectorised_reader_equals_the_line_by_line_reader(text):
    """The fast path (one fromstring per record kind) against the reference, one line at a time."""
    from unittest import mock

    from houghcore.io import obj as obj_reader

    with (
        mock.patch.object(obj_reader, "_face_corners_by_line", wraps=obj_reader._face_corners_by_line) as f_spy,
        mock.patch.object(obj_reader, "_numbers_by_line", wraps=obj_reader._numbers_by_line) as n_spy,
    ):
        fast = obj_reader.read_obj(text.encode())
    assert not f_spy.called and all(len(c.args[1]) == 0 for c in n_spy.call_args_list)  # it was the fast path
    _assert_same_fields(fast, _read_both_ways(text)[1])


@pytest.mark.parametrize(
    "name, counts, nbytes", [("cow", (2903, 8706, 5804), 180177), ("spot", (2930, 8784, 5856), 330624)]
)
def test_shared_models_match_table_one(name, counts, nbytes):
    path = MODELS / f"{name}.obj"
    if not path.is_file():
        pytest.skip(f"{path} not available")
    m = load_mesh(path)
    st = mesh_stats(m)
    assert (st.vertices, st.edges, st.faces, st.bytes) == (*counts, nbytes)
    assert st.as_dict() == {"vertices": counts[0], "edges": counts[1], "faces": counts[2], "bytes": nbytes}
    assert m.number_format == {"cow": "%.6f", "spot": "%.6g"}[name]
    assert m.triangulated == 0
    if name == "spot":  # 3225 vt records, "f v/vt" faces
        assert m.texcoords.shape == (3225, 2) and m.face_texcoords.shape == (5856, 3)
        assert m.texcoord_format == "%.6g" and m.face_texcoords.min() == 0 and m.face_texcoords.max() == 3224
    else:
        assert m.texcoords is None
    assert m.file_normals is None
    # the first vertex as written in the file
    first = next(line for line in path.read_text().splitlines() if line.startswith("v "))
    np.testing.assert_array_equal(m.vertices[0], [float(t) for t in first.split()[1:]])


def test_count_edges_on_known_meshes():
    import trimesh

    assert count_edges(TRIS[:4]) == 6  # tetrahedron
    assert count_edges(trimesh.creation.icosahedron().faces) == 30
    assert count_edges(trimesh.creation.icosphere(2).faces) == 480
    assert count_edges(np.zeros((0, 3), int)) == 0
    assert count_edges([[0, 1, 2], [2, 1, 0], [0, 0, 1]]) == 3  # orientation and self-loops ignored
    assert count_edges([[0, 1, 2], [1, 2, 3]]) == 5  # shared edge counted once


@pytest.mark.parametrize(
    "tokens, fmt",
    [
        (["2.292449", "-0.871852", "0.000000"], "%.6f"),
        (["1.50", "-2.25", "3.00"], "%.2f"),
        (["0.348799", "-0.0832331", "0.881192", "1e-05", "0"], "%.6g"),
        (["0.10000000000000001", "0.5"], "%.17g"),
        (["0.1", "0.30000000000000004"], "%.9g"),  # Python repr style: no printf format reproduces it
        (["1", "-2", "30"], "%.6g"),  # integers: %g reproduces them, new values keep 6 digits
        (["1.5", "2.25", "1.0"], "%.9g"),  # "1.0" is neither %f-uniform nor %g
        (["+1.5", "2"], "%.9g"),
        ([], "%.9g"),
    ],
)
def test_number_format_detection(tokens, fmt):
    assert detect_number_format(tokens) == fmt


def test_mesh_properties_and_from_arrays_copies():
    v = V.copy()
    m = from_arrays(v, TRIS)
    v[0] = 99
    assert m.vertices[0].tolist() == [0, 0, 0] and isinstance(m, Mesh)
    assert (m.n_vertices, m.n_faces) == (len(V), len(TRIS))
    np.testing.assert_array_equal(m.bounds, [[0, 0, 0], [5.5, 1.5, 1]])
    assert m.diagonal == pytest.approx(np.sqrt(5.5**2 + 1.5**2 + 1))
    assert m.number_format == "%.9g" and m.path is None
    empty = from_arrays(np.zeros((0, 3)), np.zeros((0, 3), int))
    assert empty.n_faces == 0 and empty.diagonal == 0.0 and mesh_stats(empty).edges == 0


@pytest.mark.parametrize(
    "vertices, faces, problem",
    [
        (V[:, :2], TRIS, "vertices must have shape (n, 3)"),
        (V, TRIS[:, :2], "faces must have shape (m, 3)"),
        (np.where(np.arange(len(V))[:, None] == 12, np.inf, V), TRIS, "vertex 12 has a non-finite coordinate"),
        (V, TRIS + [0, 0, 1], "face 8 refers to vertex 13"),
        (V, TRIS - [1, 0, 0], "face 0 refers to vertex -1"),
    ],
)
def test_from_arrays_validates(vertices, faces, problem):
    with pytest.raises(MeshError) as info:
        from_arrays(vertices, faces, path="arrays.obj")
    assert problem in str(info.value) and str(info.value).startswith("arrays.obj: ")
    assert info.value.path == "arrays.obj" and "\n" not in str(info.value)


def test_from_arrays_corner_attributes():
    uv = np.array([[0, 0], [1, 0], [0, 1]], float)
    ft = np.array(
        [
            [0, 1, 2],
            [0, 2, -1],
            [-1, -1, -1],
            [2, 1, 0],
            [0, 0, 0],
            [1, 1, 1],
            [2, 2, 2],
            [0, 1, 2],
            [0, 1, 2],
            [0, 1, 2],
        ]
    )
    m = from_arrays(V, TRIS, texcoords=uv, face_texcoords=ft, number_format="%.4f")
    np.testing.assert_array_equal(m.face_texcoords, ft)
    assert m.texcoord_format == "%.4f" and m.file_normals is None
    cases = [
        ({"texcoords": uv}, "texcoords and face_texcoords must be given together"),
        ({"texcoords": uv[:, :1].repeat(4, 1), "face_texcoords": ft}, "texcoords must have shape (t, 1 or 2 or 3)"),
        ({"texcoords": uv, "face_texcoords": ft[:4]}, "face_texcoords must have shape (10, 3) like faces"),
        (
            {"texcoords": uv, "face_texcoords": ft + (np.arange(10) == 6)[:, None]},
            "face 6 refers to texcoords row 3, but there are 3",
        ),
        ({"file_normals": uv, "face_file_normals": ft}, "file_normals must have shape (t, 3)"),
        ({"file_normals": np.zeros((3, 3)), "face_file_normals": ft - 1}, "face 1 refers to file_normals row -2"),
    ]
    for kwargs, problem in cases:
        with pytest.raises(MeshError) as info:
            from_arrays(V, TRIS, path="a.obj", **kwargs)
        assert problem in str(info.value), (kwargs.keys(), str(info.value))


def _truncated_glb() -> bytes:
    return glb_bytes()[0][:-40]


GLTF_NO_MESH = json.dumps({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{}]}).encode()
BAD_FILES = [
    ("empty", "m.obj", b"", "the file is empty"),
    ("unknown extension", "m.xyz", b"v 0 0 0\n", "unsupported file type '.xyz'"),
    ("no extension", "mesh", b"v 0 0 0\n", "unsupported file type"),
    ("obj garbage", "m.obj", b"\x89PNG\r\n\x1a\n\x00\x00garbage", "not a valid OBJ file"),
    ("obj text without records", "m.obj", b"hello world\n", "no 'v' or 'f' records"),
    ("obj only points", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\np 1 2 3\n", "has no faces"),
    ("obj only lines", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n", "has no faces"),
    ("obj nan", "m.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "vertex 1 has a non-finite coordinate"),
    ("obj inf", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n", "vertex 2 has a non-finite coordinate"),
    (
        "obj index too big",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
        "face 1 (line 5) refers to vertex 9, but the file has 3 vertices",
    ),
    ("obj index 0", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0; OBJ indices start at 1"),
    (
        "obj relative index too far back",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\n",
        "face 0 (line 4) refers to vertex -4, but only 3 vertices come before it",
    ),
    ("obj two-corner face", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "face 0 (line 4) has 2 corners"),
    ("obj short vertex", "m.obj", b"v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: expected 3 coordinates"),
    ("obj word as index", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "line 4: face indices must be integers"),
    (
        "obj texcoord index too big",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1/1 2/2 3/1\n",
        "face 1 (line 6) refers to texture coordinate 2, but the file has 1 texture coordinates",
    ),
    (
        "obj normal index 0",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//0 3//1\n",
        "face 0 (line 5) has normal index 0; OBJ indices start at 1",
    ),
    (
        "obj relative normal too far back",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//-2 2//1 3//1\n",
        "face 0 (line 5) refers to normal -2, but only 1 normals come before it",
    ),
    (
        "obj bad texcoord",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 x\nf 1/1 2/1 3/1\n",
        "line 4: expected 1 to 3 texture coordinates, got '0 x'",
    ),
    (
        "obj short normal",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 1\nf 1//1 2//1 3//1\n",
        "line 4: expected 3 normal components",
    ),
    (
        "obj four-part corner",
        "m.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n",
        "line 4: face indices must be integers",
    ),
    ("off garbage", "m.off", b"not an off file\n1 2 3\n", "must start with 'OFF'"),
    ("off truncated", "m.off", b"OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n", "the file is truncated"),
    ("off negative index", "m.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "refers to vertex -1"),
    ("ply garbage", "m.ply", b"ply\nthis is not a header\n", "not a valid PLY file"),
    ("ply truncated ascii", "m.ply", ply_ascii()[:-12], "the file is truncated: 7 face rows declared, 6 left"),
    (
        "ply claims more faces",
        "m.ply",
        ply_header("binary_little_endian", nf=10**9) + ply_binary()[len(ply_header("binary_little_endian")) :],
        "the file is truncated",
    ),
    (
        "ply claims more vertices",
        "m.ply",
        ply_header("binary_little_endian", nv=10**12) + ply_binary()[len(ply_header("binary_little_endian")) :],
        "the file is truncated",
    ),
    (
        "ply no faces",
        "m.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        b"property float z\nend_header\n0 0 0\n",
        "has no faces",
    ),
    (
        "ply index out of range",
        "m.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        b"0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        "face 0 refers to vertex 7",
    ),
    (
        "ply nan",
        "m.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
        b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        b"0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
        "vertex 1 has a non-finite coordinate",
    ),
    ("stl truncated binary", "m.stl", stl_binary()[:-20], "the binary STL is truncated"),
    ("stl truncated binary with solid header", "m.stl", stl_binary(b"solid x")[:-20], "the binary STL is truncated"),
    ("stl truncated ascii", "m.stl", stl_ascii()[:150], "not a valid ASCII STL file"),
    ("stl tiny", "m.stl", b"abc", "not a valid STL file"),
    ("stl no facets", "m.stl", b"solid empty\nendsolid empty\n", "the file has no faces"),
    ("glb garbage", "m.glb", b"\x00\x01 not a glb at all", "no 'glTF' magic"),
    ("glb truncated", "m.glb", _truncated_glb(), "the file is truncated"),
    ("gltf garbage", "m.gltf", b"{ this is not json", "not a valid GLTF file"),
    ("gltf without mesh", "m.gltf", GLTF_NO_MESH, "contains no triangle mesh"),
    (
        "gltf missing buffer file",
        "m.gltf",
        json.dumps(
            {
                "scenes": [{"nodes": [0]}],
                "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
                "bufferViews": [{"buffer": 0, "byteLength": 36}],
                "buffers": [{"uri": "gone.bin", "byteLength": 36}],
            }
        ).encode(),
        "buffer file 'gone.bin' not found",
    ),
]


@pytest.mark.parametrize("label, name, data, problem", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_files_give_one_line_mesh_errors(tmp_path, label, name, data, problem):
    path = write(tmp_path, name, data)
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert problem in message
    assert info.value.path == str(path) and info.value.problem in message


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(MeshError, match="no such file$"):
        load_mesh(tmp_path / "absent.obj")
    (tmp_path / "folder.obj").mkdir()
    with pytest.raises(MeshError, match="folder.obj: is a directory"):
        load_mesh(tmp_path / "folder.obj")


def test_unreadable_file(tmp_path, monkeypatch):
    path = write(tmp_path, "m.obj", obj_bytes())

    def deny(self):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", deny)
    with pytest.raises(MeshError, match=r"m\.obj: cannot be read \(permission denied\)$"):
        load_mesh(path)


def _try_load(path) -> str:
    try:
        load_mesh(path)
        return "ok"
    except BaseException as exc:  # noqa: BLE001 - reported, not raised
        return f"{type(exc).__name__}: {exc}"


def _load_as_nobody(paths) -> list[str]:
    """:func:`_try_load` of each path in a forked child that has dropped root for ``nobody``.

    Root reads any file whatever its mode, so the permission check needs another user. The
    child does not exec (the interpreter may live where ``nobody`` cannot reach); it only
    switches gid and uid, loads, and writes its euid and the results to a pipe.
    """
    import pwd

    try:
        user = pwd.getpwnam("nobody")
        uid, gid = user.pw_uid, user.pw_gid
    except KeyError:
        uid = gid = 65534
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        try:
            os.close(read_end)
            os.setgroups([])
            os.setgid(gid)
            os.setuid(uid)
            os.write(write_end, json.dumps([os.geteuid()] + [_try_load(p) for p in paths]).encode())
        finally:
            os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as fh:
        report = fh.read()
    os.waitpid(pid, 0)
    euid, *results = json.loads(report)
    assert euid == uid != 0
    return results


@pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits")
def test_unreadable_file_by_mode():
    """A file of mode 000 (and, as root, one in a folder only root may search) is a one-line
    MeshError; a readable file beside it loads, so the failure is the mode's."""
    import shutil
    import tempfile

    root = os.geteuid() == 0
    folder = Path(tempfile.mkdtemp(prefix="hough-mode-"))  # not under tmp_path: its parents are 0700
    try:
        folder.chmod(0o755)
        readable, unreadable = write(folder, "ok.obj", obj_bytes()), write(folder, "m.obj", obj_bytes())
        unreadable.chmod(0)
        (folder / "locked").mkdir(mode=0o700)
        hidden = write(folder / "locked", "m.obj", obj_bytes())
        paths = [readable, unreadable] + ([hidden] if root else [])
        results = _load_as_nobody(paths) if root else [_try_load(p) for p in paths]
        assert results == ["ok"] + [f"MeshError: {p}: cannot be read (permission denied)" for p in paths[1:]]
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("case", list(FORMAT_CASES) + ["glb"])
def test_truncated_files_load_or_raise_mesh_error(tmp_path, case):
    name, make = FORMAT_CASES[case][:2] if case != "glb" else ("m.glb", lambda: glb_bytes()[0])
    data = make()
    for cut in np.unique(np.linspace(1, len(data) - 1, 41).astype(int)):
        path = write(tmp_path, name, data[:cut])
        try:
            m = load_mesh(path)
        except MeshError as exc:
            assert "\n" not in str(exc) and name in str(exc)
        else:  # a text file cut at a line end is a smaller valid mesh
            assert m.n_faces <= len(TRIS) and m.faces.max() < m.n_vertices


HEADERS = [
    b"",
    b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    b"property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n",
    b"OFF\n3 1 0\n",
    b"v 0 0 0\nf ",
    b"glTF\x02\x00\x00\x00",
    b"solid x\nfacet normal 0 0 0\n",
]


@settings(max_examples=30, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    ext=st.sampled_from([".obj", ".ply", ".stl", ".off", ".glb", ".gltf"]),
    head=st.sampled_from(HEADERS),
    body=st.binary(max_size=400),
)
def test_random_bytes_never_raise_anything_but_mesh_error(tmp_path, ext, head, body):
    path = write(tmp_path, "fuzz" + ext, head + body)
    try:
        load_mesh(path)
    except MeshError as exc:
        assert "\n" not in str(exc) and "fuzz" in str(exc)


def test_a_binary_stl_reads_as_trimesh_reads_it():
    """The binary records are read by numpy (trimesh is not imported on the way to the
    engine): the same corners, bit for bit, as ``trimesh.exchange.stl.load_stl_binary``,
    whatever the header and the attribute bytes say."""
    import io

    from trimesh.exchange import stl

    from houghcore.io.stl import read_stl

    rng = np.random.default_rng(7)
    n = 257
    corners = (rng.standard_normal((n, 3, 3)) * 10.0 ** rng.integers(-6, 7, (n, 1, 1))).astype("<f4")
    records = b"".join(
        struct.pack("<3f", *rng.standard_normal(3)) + c.tobytes() + struct.pack("<H", int(a))
        for c, a in zip(corners, rng.integers(0, 65535, n))
    )
    data = b"solid header that is binary".ljust(80, b"\0") + struct.pack("<I", n) + records
    ours = read_stl(data, "m.stl")
    theirs = stl.load_stl_binary(io.BytesIO(data))
    assert ours["vertices"].dtype == np.float64
    assert np.array_equal(ours["vertices"], np.asarray(theirs["vertices"], np.float64))
    assert np.array_equal(ours["faces"], np.asarray(theirs["faces"]))
    assert np.array_equal(ours["vertices"].reshape(n, 3, 3), corners.astype(np.float64))

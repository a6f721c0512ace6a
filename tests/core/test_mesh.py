"""houghcore.mesh: exact counts and order for every format, number formats, bad inputs."""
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

from houghcore.mesh import (Mesh, MeshError, count_edges, detect_number_format, from_arrays, load_mesh,
                            mesh_stats)

MODELS = Path(__file__).resolve().parents[2].parent / "shared" / "models"

# A tetrahedron, a quad and a pentagon; coordinates exact in float32.
V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
              [2, 0, 0], [3, 0, 0], [3, 1, 0], [2, 1, 0],
              [4, 0, 0.5], [5, 0, 0.5], [5.5, 1, 0.5], [4.5, 1.5, 0.5], [3.75, 1, 0.5]], dtype=np.float64)
POLYS = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2], [4, 5, 6, 7], [8, 9, 10, 11, 12], [1, 1, 2]]
# fan triangulation in place; the degenerate last triangle is kept
TRIS = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2], [4, 5, 6], [4, 6, 7],
                 [8, 9, 10], [8, 10, 11], [8, 11, 12], [1, 1, 2]])
SPLIT = 2


def obj_bytes(verts=V, polys=POLYS) -> bytes:
    return ("# test\n" + "".join("v %.6f %.6f %.6f\n" % tuple(v) for v in verts)
            + "".join("f " + " ".join(str(i + 1) for i in p) + "\n" for p in polys)).encode()


def off_bytes() -> bytes:
    return ("OFF\n# comment\n%d %d 0\n" % (len(V), len(POLYS)) + "".join("%.4f %.4f %.4f\n" % tuple(v) for v in V)
            + "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in POLYS)).encode()


def ply_header(fmt, vtype="float", nv=len(V), nf=len(POLYS)) -> bytes:
    return (f"ply\nformat {fmt} 1.0\ncomment made by the test\nelement vertex {nv}\n"
            f"property {vtype} x\nproperty {vtype} y\nproperty {vtype} z\nproperty uchar red\n"
            f"element face {nf}\nproperty list uchar int vertex_indices\nend_header\n").encode()


def ply_ascii() -> bytes:
    return ply_header("ascii") + ("".join("%g %g %g 255\n" % tuple(v) for v in V)
                                  + "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in POLYS)).encode()


def ply_binary(order="<", vtype="float") -> bytes:
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    dt = np.dtype([("xyz", order + ("f4" if vtype == "float" else "f8"), 3), ("red", "u1")])
    rows = np.zeros(len(V), dt)
    rows["xyz"], rows["red"] = V, 255
    faces = b"".join(struct.pack(order + "B", len(p)) + np.array(p, order + "i4").tobytes() for p in POLYS)
    return ply_header(fmt, vtype) + rows.tobytes() + faces


def stl_ascii() -> bytes:
    vertex = "   vertex %.5f %.5f %.5f\n"
    body = "".join(" facet normal 0 0 0\n  outer loop\n" + "".join(vertex % tuple(V[i]) for i in t)
                   + "  endloop\n endfacet\n" for t in TRIS)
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
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": scene_nodes}], "nodes": nodes,
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": mode}]},
                      {"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]}],
           "buffers": [{"byteLength": len(buf),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                           {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                         {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
    p = tmp_path / "m.gltf"
    p.write_text(json.dumps(doc))
    return p


def test_gltf_walks_the_node_tree_depth_first_and_composes_transforms(tmp_path):
    # root 0 (translate x+10) has children [2, 1]; node 1 scales by 2; node 2 is a points mesh;
    # root 3 has the triangle untransformed but is listed first in the scene.
    nodes = [{"translation": [10, 0, 0], "children": [2, 1], "mesh": 0},
             {"scale": [2, 2, 2], "mesh": 0},
             {"mesh": 1},
             {"mesh": 0, "rotation": [0, 0, 1, 0]}]  # 180 degrees about z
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
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nusemtl a\nf 1/1/1 2/1/1 3/1/1\n"
            "v 0 0 1\nusemtl b\nf -4//1 -3//1 -1//1\nusemtl a\nf 2 3 \\\n 4\n  f 1 3 4\n")
    m = load_mesh(write(tmp_path, "m.obj", text.encode()))
    np.testing.assert_array_equal(m.faces, [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 2, 3]])
    assert m.number_format == "%.6g"


@pytest.mark.parametrize("name, counts, nbytes", [("cow", (2903, 8706, 5804), 180177),
                                                  ("spot", (2930, 8784, 5856), 330624)])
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
    # the first vertex as written in the file
    first = next(line for line in path.read_text().splitlines() if line.startswith("v "))
    np.testing.assert_array_equal(m.vertices[0], [float(t) for t in first.split()[1:]])


def test_count_edges_on_known_meshes():
    import trimesh

    assert count_edges(TRIS[:4]) == 6                              # tetrahedron
    assert count_edges(trimesh.creation.icosahedron().faces) == 30
    assert count_edges(trimesh.creation.icosphere(2).faces) == 480
    assert count_edges(np.zeros((0, 3), int)) == 0
    assert count_edges([[0, 1, 2], [2, 1, 0], [0, 0, 1]]) == 3     # orientation and self-loops ignored
    assert count_edges([[0, 1, 2], [1, 2, 3]]) == 5                  # shared edge counted once


@pytest.mark.parametrize("tokens, fmt", [
    (["2.292449", "-0.871852", "0.000000"], "%.6f"),
    (["1.50", "-2.25", "3.00"], "%.2f"),
    (["0.348799", "-0.0832331", "0.881192", "1e-05", "0"], "%.6g"),
    (["0.10000000000000001", "0.5"], "%.17g"),
    (["0.1", "0.30000000000000004"], "%.9g"),      # Python repr style: no printf format reproduces it
    (["1", "-2", "30"], "%.6g"),                   # integers: %g reproduces them, new values keep 6 digits
    (["1.5", "2.25", "1.0"], "%.9g"),              # "1.0" is neither %f-uniform nor %g
    (["+1.5", "2"], "%.9g"),
    ([], "%.9g"),
])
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


@pytest.mark.parametrize("vertices, faces, problem", [
    (V[:, :2], TRIS, "vertices must have shape (n, 3)"),
    (V, TRIS[:, :2], "faces must have shape (m, 3)"),
    (np.where(np.arange(len(V))[:, None] == 12, np.inf, V), TRIS, "vertex 12 has a non-finite coordinate"),
    (V, TRIS + [0, 0, 1], "face 8 refers to vertex 13"),
    (V, TRIS - [1, 0, 0], "face 0 refers to vertex -1"),
])
def test_from_arrays_validates(vertices, faces, problem):
    with pytest.raises(MeshError) as info:
        from_arrays(vertices, faces, path="arrays.obj")
    assert problem in str(info.value) and str(info.value).startswith("arrays.obj: ")
    assert info.value.path == "arrays.obj" and "\n" not in str(info.value)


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
    ("obj index too big", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
     "face 1 (line 5) refers to vertex 9, but the file has 3 vertices"),
    ("obj index 0", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0; OBJ indices start at 1"),
    ("obj relative index too far back", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\n", "face 0 (line 4)"),
    ("obj two-corner face", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "face 0 (line 4) has 2 corners"),
    ("obj short vertex", "m.obj", b"v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: expected 3 coordinates"),
    ("obj word as index", "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "line 4: face indices must be integers"),
    ("off garbage", "m.off", b"not an off file\n1 2 3\n", "must start with 'OFF'"),
    ("off truncated", "m.off", b"OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n", "the file is truncated"),
    ("off negative index", "m.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "refers to vertex -1"),
    ("ply garbage", "m.ply", b"ply\nthis is not a header\n", "not a valid PLY file"),
    ("ply truncated ascii", "m.ply", ply_ascii()[:-12], "the file is truncated: 7 face rows declared, 6 left"),
    ("ply claims more faces", "m.ply", ply_header("binary_little_endian", nf=10**9)
     + ply_binary()[len(ply_header("binary_little_endian")):], "the file is truncated"),
    ("ply claims more vertices", "m.ply", ply_header("binary_little_endian", nv=10**12)
     + ply_binary()[len(ply_header("binary_little_endian")):], "the file is truncated"),
    ("ply no faces", "m.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
     b"property float z\nend_header\n0 0 0\n", "has no faces"),
    ("ply index out of range", "m.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
     b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
     b"0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "face 0 refers to vertex 7"),
    ("ply nan", "m.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
     b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
     b"0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "vertex 1 has a non-finite coordinate"),
    ("stl truncated binary", "m.stl", stl_binary()[:-20], "the binary STL is truncated"),
    ("stl truncated binary with solid header", "m.stl", stl_binary(b"solid x")[:-20], "the binary STL is truncated"),
    ("stl truncated ascii", "m.stl", stl_ascii()[:150], "not a valid ASCII STL file"),
    ("stl tiny", "m.stl", b"abc", "not a valid STL file"),
    ("stl no facets", "m.stl", b"solid empty\nendsolid empty\n", "the file has no faces"),
    ("glb garbage", "m.glb", b"\x00\x01 not a glb at all", "no 'glTF' magic"),
    ("glb truncated", "m.glb", _truncated_glb(), "the file is truncated"),
    ("gltf garbage", "m.gltf", b"{ this is not json", "not a valid GLTF file"),
    ("gltf without mesh", "m.gltf", GLTF_NO_MESH, "contains no triangle mesh"),
    ("gltf missing buffer file", "m.gltf", json.dumps({
        "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}], "buffers": [{"uri": "gone.bin", "byteLength": 36}]}).encode(),
     "buffer file 'gone.bin' not found"),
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


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs a non-root POSIX user")
def test_unreadable_file_by_mode(tmp_path):
    path = write(tmp_path, "m.obj", obj_bytes())
    path.chmod(0)
    with pytest.raises(MeshError, match="permission denied"):
        load_mesh(path)


@pytest.mark.parametrize("case", list(FORMAT_CASES) + ["glb"])
def test_truncated_files_load_or_raise_mesh_error(tmp_path, case):
    name, make = (FORMAT_CASES[case][:2] if case != "glb" else ("m.glb", lambda: glb_bytes()[0]))
    data = make()
    for cut in np.unique(np.linspace(1, len(data) - 1, 41).astype(int)):
        path = write(tmp_path, name, data[:cut])
        try:
            m = load_mesh(path)
        except MeshError as exc:
            assert "\n" not in str(exc) and name in str(exc)
        else:  # a text file cut at a line end is a smaller valid mesh
            assert m.n_faces <= len(TRIS) and m.faces.max() < m.n_vertices


HEADERS = [b"", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
           b"property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n",
           b"OFF\n3 1 0\n", b"v 0 0 0\nf ", b"glTF\x02\x00\x00\x00", b"solid x\nfacet normal 0 0 0\n"]


@settings(max_examples=30, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ext=st.sampled_from([".obj", ".ply", ".stl", ".off", ".glb", ".gltf"]),
       head=st.sampled_from(HEADERS), body=st.binary(max_size=400))
def test_random_bytes_never_raise_anything_but_mesh_error(tmp_path, ext, head, body):
    path = write(tmp_path, "fuzz" + ext, head + body)
    try:
        load_mesh(path)
    except MeshError as exc:
        assert "\n" not in str(exc) and "fuzz" in str(exc)

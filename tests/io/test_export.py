"""houghcore.io.export: atomic writes, the OBJ with primitive lines, the sidecar, the preview."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from houghcore.io.atomic import atomic_write_bytes, atomic_write_npy, atomic_write_text
from houghcore.io.export import (
    PREVIEW_FORMATS,
    ensure_not_input,
    mesh_obj_text,
    read_obj_primitives,
    simplified_obj_text,
    write_obj,
    write_preview,
    write_simplified,
)
from houghcore.io.load import from_arrays, load_mesh
from houghcore.io.objtext import obj_text
from houghcore.io.sidecar import sidecar_path, write_sidecar
from houghcore.kinds import Sphere
from houghcore.pipeline import simplify, table_row

MODELS = Path(__file__).resolve().parents[2].parent / "shared" / "models"


@pytest.fixture
def mesh():
    """A jittered octahedron: 6 vertices with up to 9 significant digits, 8 faces."""
    rng = np.random.default_rng(7)
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    v = v * 1.2345 + rng.uniform(-0.1, 0.1, v.shape)
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return v, f


@pytest.fixture
def spheres():
    return [
        Sphere(np.array([0.1, -0.2, 0.3]), 1.5, faces=[3, 1, 2], info={"votes": np.int64(42)}),
        Sphere(np.array([10.0, 20.0, 30.0]), 0.25, info={"residual": np.float64(1e-3)}),
    ]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


# -- atomic writes ------------------------------------------------------------------------
def test_atomic_write_replaces_and_leaves_no_temp_file(tmp_path):
    target = tmp_path / "out.bin"
    assert atomic_write_bytes(target, b"first") == 5
    assert atomic_write_text(target, "second\n") == 7
    assert target.read_bytes() == b"second\n"
    assert leftovers(tmp_path) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    target = tmp_path / "out.obj"
    target.write_bytes(b"old contents")

    def broken_fsync(fd):
        raise OSError(5, "disk on fire")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk on fire"):
        atomic_write_bytes(target, b"new contents")
    assert target.read_bytes() == b"old contents" and leftovers(tmp_path) == []
    with pytest.raises(TypeError):  # str is not bytes: fails inside the write
        atomic_write_bytes(target, "not bytes")
    assert target.read_bytes() == b"old contents" and leftovers(tmp_path) == []


def test_write_obj_keeps_the_old_file_when_the_formatter_raises(tmp_path, mesh, monkeypatch):
    target = tmp_path / "out.obj"
    target.write_bytes(b"old contents")

    def broken(self, number_format="%.6f"):
        raise RuntimeError("formatter failed")

    monkeypatch.setattr(Sphere, "obj_line", broken)
    with pytest.raises(RuntimeError, match="formatter failed"):
        write_obj(target, *mesh, primitives=[Sphere(np.zeros(3), 1.0)])
    assert target.read_bytes() == b"old contents" and leftovers(tmp_path) == []


def test_atomic_write_errors_name_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist") as info:
        atomic_write_bytes(tmp_path / "no" / "such" / "dir" / "out.obj", b"x")
    assert str(tmp_path / "no" / "such" / "dir") in str(info.value)
    (tmp_path / "folder").mkdir()
    with pytest.raises(IsADirectoryError, match="folder"):
        atomic_write_bytes(tmp_path / "folder", b"x")


@pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits")
def test_atomic_write_permissions(tmp_path):
    old = os.umask(0o022)
    os.umask(old)
    fresh = tmp_path / "fresh.obj"
    atomic_write_bytes(fresh, b"x")
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~old  # like open(): not mkstemp's 0600
    kept = tmp_path / "kept.obj"
    kept.write_bytes(b"x")
    kept.chmod(0o640)
    atomic_write_bytes(kept, b"y")
    assert kept.stat().st_mode & 0o777 == 0o640


def test_atomic_write_npy_writes_exactly_the_given_path(tmp_path):
    votes = np.arange(24, dtype=np.uint32).reshape(2, 3, 4)
    atomic_write_npy(tmp_path / "votes.bin", votes)
    assert not (tmp_path / "votes.bin.npy").exists()
    loaded = np.load(tmp_path / "votes.bin")
    assert loaded.dtype == np.uint32 and np.array_equal(loaded, votes)


# -- OBJ ------------------------------------------------------------------------------------
def test_obj_text_layout():
    v = np.array([[0.0, 0.5, -2.0], [1.0, 2.0, 3.0], [-0.0, 1e-7, 4.0]])
    text = obj_text(
        v,
        [[0, 1, 2]],
        primitives=[Sphere(np.array([1.0, 2.0, 3.0]), 0.5)],
        number_format="%.3f",
        header_lines=["made by a test", "# already a comment", "two\nlines"],
    )
    assert text == (
        "# made by a test\n# already a comment\n# two lines\n"
        "v 0.000 0.500 -2.000\nv 1.000 2.000 3.000\nv -0.000 0.000 4.000\n"
        "#sphere 1.000 2.000 3.000 0.500\n"
        "f 1 2 3\n"
    )
    assert obj_text(np.zeros((0, 3)), np.zeros((0, 3), int)) == ""


@pytest.mark.parametrize(
    "kwargs, vertices, faces, message",
    [
        ({"number_format": "%q"}, None, None, "number_format must be a printf format"),
        ({"number_format": "%f %f"}, None, None, "number_format must be a printf format"),
        ({}, np.zeros((3, 2)), [[0, 1, 2]], "vertices must have shape"),
        ({}, None, [[0, 1]], "faces must have shape"),
        ({}, np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]]), [[0, 1, 2]], "vertex 1 has a non-finite"),
        ({}, None, [[0, 1, 6]], "face indices must lie in 0..5"),
        ({}, None, [[-1, 1, 2]], "face indices must lie in 0..5"),
    ],
)
def test_obj_text_validates(mesh, kwargs, vertices, faces, message):
    v = mesh[0] if vertices is None else vertices
    f = mesh[1] if faces is None else faces
    with pytest.raises(ValueError, match=message):
        obj_text(v, f, **kwargs)


@pytest.mark.parametrize("number_format, tol", [("%.6f", 0.5e-6), ("%.9g", 1e-8), ("%.17g", 0.0)])
def test_obj_round_trip_within_the_format_precision(tmp_path, mesh, spheres, number_format, tol):
    v, f = mesh
    path = tmp_path / "simplified.obj"
    n = write_obj(path, v, f, primitives=spheres, number_format=number_format, header_lines=["hough-simplify"])
    assert n == path.stat().st_size
    back = load_mesh(path)
    np.testing.assert_allclose(back.vertices, v, rtol=0, atol=tol)
    np.testing.assert_array_equal(back.faces, f)
    assert back.number_format == number_format or number_format == "%.9g"
    prims = read_obj_primitives(path)
    assert len(prims) == 2 and all(isinstance(p, Sphere) for p in prims)
    for got, want in zip(prims, spheres):
        np.testing.assert_allclose(got.center, want.center, rtol=0, atol=tol)
        assert got.radius == pytest.approx(want.radius, abs=tol)


def test_read_obj_primitives_ignores_other_comments(tmp_path):
    path = tmp_path / "m.obj"
    path.write_text("# sphere 1 2 3 4\n#sphere 1 2 3\n#sphere 1 2 3 -1\n#sphere a b c d\n  #sphere 1 2 3 4\n")
    (p,) = read_obj_primitives(path)
    assert p.center.tolist() == [1, 2, 3] and p.radius == 4


def test_cow_rewrite_reproduces_the_source_lines():
    src = MODELS / "cow.obj"
    if not src.is_file():
        pytest.skip(f"{src} not available")
    mesh = load_mesh(src)
    text = obj_text(mesh.vertices, mesh.faces, number_format=mesh.number_format)
    assert abs(len(text.encode()) - mesh.file_bytes) <= 0.01 * mesh.file_bytes
    records = [line for line in src.read_text().splitlines() if line[:2] in ("v ", "f ")]
    assert text.splitlines() == records  # only the MeshLab header is dropped


def test_cow_write_obj_size_within_one_percent(tmp_path):
    src = MODELS / "cow.obj"
    if not src.is_file():
        pytest.skip(f"{src} not available")
    mesh = load_mesh(src)
    n = write_obj(tmp_path / "cow.obj", mesh.vertices, mesh.faces, number_format=mesh.number_format)
    assert n == pytest.approx(180177, rel=0.01) and n < 180177


def test_obj_text_writes_texcoords_normals_and_each_corner_shape():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    f = [[0, 1, 2], [1, 3, 2], [0, 1, 3], [0, 3, 2]]
    ft = [[0, 1, 2], [-1, -1, -1], [0, 1, -1], [2, 2, 2]]
    fn = [[0, 0, 0], [0, 0, 0], [-1, -1, -1], [-1, 0, -1]]
    text = obj_text(
        v,
        f,
        number_format="%.1f",
        texcoords=[[0, 0], [1, 0], [0.5, 1]],
        face_texcoords=ft,
        file_normals=[[0, 0, 1]],
        face_file_normals=fn,
        texcoord_format="%.2f",
        normal_format="%g",
        primitives=[Sphere(np.array([1.0, 2.0, 3.0]), 0.5)],
    )
    assert text == (
        "v 0.0 0.0 0.0\nv 1.0 0.0 0.0\nv 0.0 1.0 0.0\nv 1.0 1.0 0.0\n"
        "vt 0.00 0.00\nvt 1.00 0.00\nvt 0.50 1.00\nvn 0 0 1\n#sphere 1.0 2.0 3.0 0.5\n"
        "f 1/1/1 2/2/1 3/3/1\nf 2//1 4//1 3//1\nf 1/1 2/2 4\nf 1/3 4/3/1 3/3\n"
    )
    uniform = obj_text(v[:3], [[0, 1, 2]], number_format="%g", texcoords=[[0.0, 0.5, 1.0]], face_texcoords=[[0, 0, 0]])
    assert uniform == "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0.5 1\nf 1/1 2/1 3/1\n"
    with pytest.raises(ValueError, match="texcoords and face_texcoords must be given together"):
        obj_text(v, f, texcoords=[[0, 0]])
    with pytest.raises(ValueError, match=r"face_file_normals must lie in -1\.\.0"):
        obj_text(v, f, file_normals=[[0, 0, 1]], face_file_normals=np.ones((4, 3), int))
    with pytest.raises(ValueError, match="face_texcoords must have the shape of faces"):
        obj_text(v, f, texcoords=[[0, 0]], face_texcoords=[[0, 0, 0]])


def test_textured_obj_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    v = rng.uniform(-1, 1, (5, 3))
    f = np.array([[0, 1, 2], [0, 2, 3], [1, 3, 4]])
    uv, ft = rng.uniform(0, 1, (4, 3)), np.array([[0, 1, 2], [0, 2, 3], [3, 2, 1]])
    vn, fn = rng.normal(size=(2, 3)), np.array([[0, 0, 1], [1, 1, 1], [0, 1, 0]])
    n = write_obj(
        tmp_path / "t.obj",
        v,
        f,
        number_format="%.17g",
        texcoords=uv,
        face_texcoords=ft,
        file_normals=vn,
        face_file_normals=fn,
    )
    back = load_mesh(tmp_path / "t.obj")
    assert n == back.file_bytes
    for got, want in (
        (back.vertices, v),
        (back.faces, f),
        (back.texcoords, uv),
        (back.face_texcoords, ft),
        (back.file_normals, vn),
        (back.face_file_normals, fn),
    ):
        np.testing.assert_array_equal(got, want)
    assert (back.number_format, back.texcoord_format, back.normal_format) == ("%.17g",) * 3


def test_spot_rewrite_keeps_its_texture_coordinates(tmp_path):
    src = MODELS / "spot.obj"
    if not src.is_file():
        pytest.skip(f"{src} not available")
    mesh = load_mesh(src)
    text = mesh_obj_text(mesh)
    assert abs(len(text.encode()) - mesh.file_bytes) <= 0.01 * mesh.file_bytes
    assert text == src.read_text()  # v, vt and "f v/vt" only: reproduced byte for byte
    write_obj(
        tmp_path / "spot.obj",
        mesh.vertices,
        mesh.faces,
        number_format=mesh.number_format,
        texcoords=mesh.texcoords,
        face_texcoords=mesh.face_texcoords,
        texcoord_format=mesh.texcoord_format,
    )
    back = load_mesh(tmp_path / "spot.obj")
    np.testing.assert_array_equal(back.texcoords, mesh.texcoords)
    np.testing.assert_array_equal(back.face_texcoords, mesh.face_texcoords)
    np.testing.assert_array_equal(back.vertices, mesh.vertices)


# -- the simplified model --------------------------------------------------------------------
@pytest.fixture
def textured(tmp_path, mesh):
    """The octahedron as a file with per-corner texture coordinates, and a sphere taking 3 faces."""
    v, f = mesh
    uv = np.linspace(0, 1, 2 * len(f) * 3).reshape(-1, 2)
    ft = np.arange(len(f) * 3).reshape(-1, 3)
    src = tmp_path / "in.obj"
    write_obj(src, v, f, number_format="%.9g", texcoords=uv, face_texcoords=ft)
    return load_mesh(src), [Sphere(np.zeros(3), 1.2345, faces=[1, 4, 6], info={"votes": 9})]


def test_write_simplified_writes_obj_sidecar_preview(tmp_path, textured):
    import trimesh

    mesh, spheres = textured
    simp = simplify(mesh, spheres)
    out = tmp_path / "out"
    out.mkdir()
    got = write_simplified(out / "s.obj", mesh, simp, parameters={"cell_size": np.float64(0.1)}, preview=out / "p.glb")
    assert got == {
        "obj": str(out / "s.obj"),
        "sidecar": str(out / "s.primitives.json"),
        "preview": str(out / "p.glb"),
        "bytes": (out / "s.obj").stat().st_size,
    }
    text = (out / "s.obj").read_text()
    assert text == simplified_obj_text(mesh, simp)
    assert got["bytes"] == table_row(mesh, simp).after.bytes  # Table I counts the file written
    back = load_mesh(out / "s.obj")
    assert back.n_faces == mesh.n_faces - 3 and back.texcoords.shape == (3 * back.n_faces, 2)
    kept = [0, 2, 3, 5, 7]
    np.testing.assert_array_equal(back.vertices[back.faces], mesh.vertices[mesh.faces[kept]])
    np.testing.assert_array_equal(back.texcoords[back.face_texcoords], mesh.texcoords[mesh.face_texcoords[kept]])
    (p,) = read_obj_primitives(out / "s.obj")
    assert p.radius == pytest.approx(1.2345)
    side = json.loads((out / "s.primitives.json").read_text())
    assert side["source"] == os.path.abspath(mesh.path) and side["parameters"] == {"cell_size": 0.1}
    assert side["primitives"][0]["faces"] == [1, 4, 6]
    assert len(trimesh.load(out / "p.glb", force="mesh", process=False).faces) == 5 + 320 * 4
    no_preview = write_simplified(out / "t.obj", mesh, simp, parameters={})
    assert no_preview["preview"] is None and (out / "t.obj").read_text() == text


def test_write_simplified_of_arrays_has_no_source(tmp_path, mesh):
    m = from_arrays(*mesh)
    got = write_simplified(tmp_path / "s.obj", m, simplify(m, []), parameters={})
    assert json.loads(Path(got["sidecar"]).read_text())["source"] is None
    assert got["bytes"] == len(mesh_obj_text(m).encode()) == table_row(m, simplify(m, [])).before.bytes


@pytest.mark.parametrize(
    "target, preview, error, message",
    [
        ("in.obj", None, ValueError, "refusing to overwrite the input mesh"),
        ("s.obj", "in.obj", ValueError, "refusing to overwrite the input mesh"),
        ("s.obj", "s.obj", ValueError, "must be different files"),
        ("s.obj", "p.xyz", ValueError, "preview format must be one of"),
        ("s.obj", "missing/p.glb", FileNotFoundError, "does not exist"),
        ("missing/s.obj", None, FileNotFoundError, "does not exist"),
    ],
)
def test_write_simplified_checks_every_target_before_writing(tmp_path, textured, target, preview, error, message):
    mesh, spheres = textured
    before = sorted(p.name for p in tmp_path.iterdir())
    source = Path(mesh.path).read_bytes()
    with pytest.raises(error, match=message):
        write_simplified(
            tmp_path / target,
            mesh,
            simplify(mesh, spheres),
            parameters={},
            preview=tmp_path / preview if preview else None,
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == before and Path(mesh.path).read_bytes() == source


# -- sidecar ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "out, side",
    [
        ("OUT.obj", "OUT.primitives.json"),
        ("dir/a.b.OBJ", "dir/a.b.primitives.json"),
        ("noext", "noext.primitives.json"),
    ],
)
def test_sidecar_path(out, side):
    assert sidecar_path(out) == Path(side)


def test_sidecar_fields(tmp_path, spheres):
    params = {
        "cell_size": np.float64(0.05),
        "n_spheres": np.int64(2),
        "area_weighted": True,
        "bounds": np.array([[0.0, 0], [1, 1]]),
        "max_radius": float("inf"),
        "name": None,
        "nested": {"path": Path("/x/y.obj"), "ratio": np.float32(0.5)},
    }
    path = tmp_path / "OUT.primitives.json"
    write_sidecar(path, source=tmp_path / "in.obj", parameters=params, primitives=spheres)
    doc = json.loads(path.read_text())
    assert list(doc) == ["source", "parameters", "primitives"]
    assert doc["source"] == str(tmp_path / "in.obj")
    p = doc["parameters"]
    assert p["cell_size"] == 0.05 and isinstance(p["cell_size"], float)
    assert p["n_spheres"] == 2 and isinstance(p["n_spheres"], int)
    assert p["area_weighted"] is True and p["bounds"] == [[0, 0], [1, 1]]
    assert p["max_radius"] is None and p["name"] is None  # JSON has no inf
    assert p["nested"] == {"path": "/x/y.obj", "ratio": 0.5}
    a, b = doc["primitives"]
    assert a == {"kind": "sphere", "center": [0.1, -0.2, 0.3], "radius": 1.5, "faces": [1, 2, 3], "votes": 42}
    assert b["faces"] == [] and b["residual"] == 1e-3 and b["center"] == [10, 20, 30]
    assert leftovers(tmp_path) == []


def test_sidecar_without_primitives_and_bad_values(tmp_path):
    path = tmp_path / "s.json"
    write_sidecar(path, source="in.obj", parameters={}, primitives=[])
    assert json.loads(path.read_text()) == {"source": "in.obj", "parameters": {}, "primitives": []}
    with pytest.raises(TypeError, match="cannot write a object"):
        write_sidecar(path, source="in.obj", parameters={"x": object()}, primitives=[])
    assert json.loads(path.read_text())["primitives"] == []  # old file kept


# -- preview ----------------------------------------------------------------------------------
@pytest.mark.parametrize("ext", PREVIEW_FORMATS)
def test_preview_has_the_mesh_faces_plus_the_tessellated_faces(tmp_path, mesh, spheres, ext):
    import trimesh

    v, f = mesh
    path = tmp_path / f"preview{ext}"
    n = write_preview(path, v, f[:5], spheres, subdivisions=2)
    assert n == path.stat().st_size and leftovers(tmp_path) == []
    tess = [s.tessellate(2) for s in spheres]
    loaded = trimesh.load(path, force="mesh", process=False)
    assert len(loaded.faces) == 5 + sum(len(tf) for _, tf in tess) == 5 + 2 * 320
    # the kept faces come first, then each sphere's block, in order (float32 in binary formats)
    np.testing.assert_allclose(loaded.vertices[loaded.faces[:5]], v[f[:5]], atol=1e-6)
    for i, s in enumerate(spheres):
        block = loaded.vertices[loaded.faces[5 + 320 * i : 5 + 320 * (i + 1)]]
        d = np.abs(np.linalg.norm(block - s.center, axis=-1) - s.radius)
        assert d.max() < 1e-6 * (s.radius + np.linalg.norm(s.center))


def test_preview_colours_and_errors(tmp_path, mesh, spheres):
    import trimesh

    v, f = mesh
    path = tmp_path / "p.ply"
    write_preview(path, v, f, spheres[:1], subdivisions=1)
    loaded = trimesh.load(path, process=False)
    colors = np.asarray(loaded.visual.vertex_colors)
    assert (colors[:6] == [190, 190, 190, 255]).all() and (colors[6:] == [230, 120, 40, 255]).all()
    with pytest.raises(ValueError, match="preview format must be one of"):
        write_preview(tmp_path / "p.xyz", v, f, spheres)
    with pytest.raises(ValueError, match="nothing to preview"):
        write_preview(tmp_path / "p.glb", np.zeros((0, 3)), np.zeros((0, 3), int), [])


# -- never overwrite the input -----------------------------------------------------------------
def test_ensure_not_input(tmp_path):
    src = tmp_path / "in.obj"
    src.write_text("v 0 0 0\n")
    for same in (src, tmp_path / "." / "in.obj", str(src)):
        with pytest.raises(ValueError, match=f"refusing to overwrite the input mesh {src}"):
            ensure_not_input(same, src)
    link = tmp_path / "link.obj"
    link.symlink_to(src)
    with pytest.raises(ValueError, match="refusing to overwrite the input mesh"):
        ensure_not_input(link, src)
    with pytest.raises(ValueError, match="refusing to overwrite the input mesh"):
        ensure_not_input(src, link)
    hard = tmp_path / "hard.obj"
    os.link(src, hard)
    with pytest.raises(ValueError, match="refusing to overwrite"):
        ensure_not_input(hard, src)
    ensure_not_input(tmp_path / "out.obj", src)  # does not exist yet
    other = tmp_path / "other.obj"
    other.write_text("v 0 0 0\n")
    ensure_not_input(other, src)

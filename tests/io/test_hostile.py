"""The hostile corpus: malformed, truncated, oversized, misnamed and oddly named mesh files.

Every file is generated here (no binary fixtures). Each bad file must give ONE line naming
the file and the problem: a ``MeshError`` from ``load_mesh``, and from the CLI
(``stats`` and ``detect``) exit code 2 with exactly one stderr line and no traceback. The
valid-but-odd files (a binary STL whose header starts with ``solid``, non-ASCII paths,
legal relative OBJ indices, lines and polygons among the faces, a GLB named ``.gltf``, a
deep glTF node chain) must load with the right counts and exit 0.

The CLI runs in subprocesses so a hang is caught by the timeout: one driver subprocess runs
``houghcore.cli.main`` on every case (capturing Python-level and file-descriptor-level
stderr), and a handful of true ``python -m houghcore`` subprocesses check the real exit path.
As root the unreadable-file case runs in a forked child that dropped to ``nobody`` (root
reads any file whatever its mode), as in ``test_mesh.py``.

:func:`build_corpus` is also used by ``tests/app/test_hostile_viewer.py``.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 60

# -- payloads ----------------------------------------------------------------------------
# A tetrahedron: 4 vertices, 4 triangles, 6 edges; coordinates exact in float32.
TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)


def obj_text(v=TET_V, polys=TET_F, extra: str = "") -> bytes:
    return (
        "".join("v %.6f %.6f %.6f\n" % tuple(p) for p in v)
        + "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in polys)
        + extra
    ).encode()


def off_text(v=TET_V, polys=TET_F, *, nf=None) -> bytes:
    return (
        f"OFF\n{len(v)} {len(polys) if nf is None else nf} 0\n"
        + "".join("%g %g %g\n" % tuple(p) for p in v)
        + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in polys)
    ).encode()


def ply_header(fmt: str, nv: int, nf: int, vtype: str = "float") -> bytes:
    return (
        f"ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty {vtype} x\nproperty {vtype} y\n"
        f"property {vtype} z\nelement face {nf}\nproperty list uchar int vertex_indices\n"
        "end_header\n"
    ).encode()


def ply_ascii(v=TET_V, polys=TET_F, *, nv=None, nf=None) -> bytes:
    return (
        ply_header("ascii", len(v) if nv is None else nv, len(polys) if nf is None else nf)
        + (
            "".join("%g %g %g\n" % tuple(p) for p in v)
            + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in polys)
        ).encode()
    )


def ply_binary(v=TET_V, polys=TET_F, *, nv=None, nf=None) -> bytes:
    body = np.asarray(v, "<f4").tobytes() + b"".join(
        struct.pack("<B", len(f)) + np.asarray(f, "<i4").tobytes() for f in polys
    )
    return ply_header("binary_little_endian", len(v) if nv is None else nv, len(polys) if nf is None else nf) + body


def stl_ascii(v=TET_V, f=TET_F) -> bytes:
    facets = "".join(
        "facet normal 0 0 0\n outer loop\n"
        + "".join("  vertex %g %g %g\n" % tuple(v[i]) for i in t)
        + " endloop\nendfacet\n"
        for t in f
    )
    return f"solid tet\n{facets}endsolid tet\n".encode()


def stl_binary(v=TET_V, f=TET_F, *, header: bytes = b"binary stl", n=None) -> bytes:
    rows = np.zeros(len(f), np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
    rows["v"] = np.asarray(v)[np.asarray(f)]
    return header.ljust(80, b"\0")[:80] + struct.pack("<I", len(f) if n is None else n) + rows.tobytes()


def gltf_doc(v=TET_V, f=TET_F, *, nodes=None, scene_nodes=(0,), uri=None):
    """A glTF document (dict) of one indexed triangle mesh and its binary buffer."""
    pos = np.asarray(v, "<f4").tobytes()
    idx = np.asarray(f, "<u4").tobytes()
    buf = pos + idx
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(scene_nodes)}],
        "nodes": nodes if nodes is not None else [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(buf)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": np.size(f), "type": "SCALAR"},
        ],
    }
    if uri:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buf).decode()
    return doc, buf


def gltf_text(**kwargs) -> bytes:
    return json.dumps(gltf_doc(uri=True, **kwargs)[0]).encode()


def glb(doc: dict | None = None, buf: bytes | None = None) -> bytes:
    if doc is None:
        doc, buf = gltf_doc()
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    buf = buf + b"\0" * (-len(buf) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(buf), 0x004E4942) + buf
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def icosphere_obj() -> tuple[bytes, int, int]:
    """A unit icosphere (642 vertices, 1,280 faces) as OBJ text: a mesh detect finds a sphere
    in (its facets' chords lie within the default budget of it, and it has 0.5 % less area)."""
    import trimesh

    s = trimesh.creation.icosphere(3)
    return obj_text(s.vertices, s.faces), len(s.vertices), len(s.faces)


def random_bytes(seed: int, n: int = 512) -> bytes:
    return np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()


def nested_nodes(depth: int, scale: float = 1.0) -> list[dict]:
    """A chain of ``depth`` nodes, each the only child of the one before; the last has the mesh."""
    nodes = [{"children": [i + 1]} for i in range(depth - 1)] + [{"mesh": 0}]
    if scale != 1.0:
        for n in nodes:
            n["scale"] = [scale] * 3
    return nodes


# -- the corpus --------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One hostile input.

    ``name`` is the file's path inside the corpus folder and ``arg`` the path as given to the
    loader and the CLI (the absolute path unless the case is about spelling). A bad file's
    one-line error contains ``problem``; a file that must load has ``counts`` ``(V, F)``
    (and ``detect_problem`` when only ``detect`` must refuse it, on one line too).
    """

    id: str
    name: str
    data: bytes | None = None
    problem: str | None = None
    counts: tuple[int, int] | None = None
    kind: str = "file"  # file, dir, missing, fifo, symlink
    mode: int = 0o644
    nobody: bool = False  # as root: read by a child that dropped to nobody
    arg: str = ""
    detect_problem: str | None = None
    huge: bool = False  # must fail fast without allocating
    gui: bool = False  # also opened in the viewer (tests/app/test_hostile_viewer.py)
    skip: str = ""  # why this platform cannot make the file
    endless: bool = False  # reading it would never end: only in a subprocess with a timeout

    @property
    def ok(self) -> bool:
        return self.counts is not None

    @property
    def shown(self) -> str:
        """``arg`` as a one-line message shows it (control characters escaped)."""
        return "".join(repr(c)[1:-1] if c in "\n\r\t\x0b\x0c" else c for c in self.arg)


ICO_V, ICO_E, ICO_F = 642, 1920, 1280
EMPTY = "the file is empty"
NONFINITE = "has a non-finite coordinate"
BOM = b"\xef\xbb\xbf"


def _huge_zero_accessor() -> bytes:
    doc, _ = gltf_doc(uri=True)
    doc["accessors"][0] = {"componentType": 5126, "count": 10**12, "type": "VEC3"}  # no bufferView: zeros
    return json.dumps(doc).encode()


def _cases() -> list[Case]:
    ico, _, _ = icosphere_obj()
    tet_glb, tet_gltf = glb(), gltf_text()
    no_mode = os.name != "posix" and "POSIX permission bits"
    rel = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nf -4 -3 -1\nf 1 -2 4\n"
    mixed = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nl 1 2\nl 1 2 3 4\nf 1 2 3 4\np 5\nf 1 2 5\nl 4 5\n"
    return [
        # truncated, one per format
        Case("truncated-obj", "trunc.obj", obj_text()[:-4], "face 3 (line 8) has 1 corners", gui=True),
        Case("truncated-ply-ascii", "trunc_ascii.ply", ply_ascii()[:-12], "the file is truncated"),
        Case("truncated-ply-binary", "trunc_binary.ply", ply_binary()[:-9], "the file is truncated", gui=True),
        Case("truncated-stl-ascii", "trunc_ascii.stl", stl_ascii()[:200], "the ASCII STL is truncated"),
        Case("truncated-stl-ascii-mid-facet", "trunc_facet.stl", stl_ascii()[:150], "not a valid ASCII STL file"),
        Case("truncated-stl-binary", "trunc_binary.stl", stl_binary()[:-30], "the binary STL is truncated", gui=True),
        Case("truncated-off", "trunc.off", off_text()[:-14], "the file is truncated"),
        Case("truncated-glb-buffer", "trunc_buffer.glb", tet_glb[:-20], "the file is truncated"),
        Case("truncated-glb-json", "trunc_json.glb", tet_glb[:60], "not a valid GLB file (no JSON chunk)"),
        Case("truncated-glb-header", "trunc_header.glb", tet_glb[:10], "the GLB file is truncated"),
        Case("truncated-gltf", "trunc.gltf", tet_gltf[: len(tet_gltf) // 2], "not a valid GLTF file (JSONDecodeError"),
        # random bytes under each extension
        *[
            Case(f"random-{ext}", f"random.{ext}", random_bytes(k), problem)
            for k, (ext, problem) in enumerate(
                [
                    ("obj", "not a valid OBJ file (binary data"),
                    ("ply", "not a valid PLY file"),
                    ("stl", "the binary STL is truncated"),
                    ("off", "not a valid OFF file (binary data"),
                    ("glb", "not a valid GLB file (no 'glTF' magic)"),
                    ("gltf", "not a valid GLTF file"),
                ]
            )
        ],
        # NaN, infinity, and finite coordinates too large to compute with
        Case("nan-obj", "nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "vertex 1 " + NONFINITE),
        Case("inf-ply-ascii", "inf.ply", ply_ascii().replace(b"\n1 0 0\n", b"\n1 inf 0\n"), "vertex 1 " + NONFINITE),
        Case(
            "nan-ply-binary",
            "nan_binary.ply",
            ply_binary(np.where(TET_V == 1, np.nan, TET_V)),
            "vertex 1 " + NONFINITE,
            gui=True,
        ),
        Case("inf-stl-binary", "inf.stl", stl_binary(np.where(TET_V == 1, np.inf, TET_V)), "vertex 1 " + NONFINITE),
        Case("nan-stl-ascii", "nan_ascii.stl", stl_ascii(np.where(TET_V == 1, np.nan, TET_V)), NONFINITE),
        Case("inf-off", "inf.off", off_text(np.where(TET_V == 1, -np.inf, TET_V)), "vertex 1 " + NONFINITE),
        Case("nan-gltf", "nan.gltf", gltf_text(v=np.where(TET_V == 1, np.nan, TET_V)), "vertex 1 " + NONFINITE),
        Case(
            "obj-1e308-coordinates",
            "huge_coordinates.obj",
            b"v 1e308 0 0\nv -1e308 0 0\nv 0 1e308 0\nf 1 2 3\n",
            "vertex 0 has a coordinate too large to compute with",
        ),
        Case(
            "obj-all-vertices-coincide",
            "one_point.obj",
            b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n",
            counts=(3, 1),
            detect_problem="the mesh has no extent",
        ),
        # empty files, each extension
        *[
            Case(f"empty-{ext}", f"empty.{ext}", b"", EMPTY, gui=ext == "glb")
            for ext in ("obj", "ply", "stl", "off", "glb", "gltf")
        ],
        Case("blank-obj", "blank.obj", b"  \n\t\r\n\n", EMPTY),
        # face indices: out of range, negative (OBJ: relative, legal or reaching before the first vertex)
        Case(
            "obj-index-too-big",
            "big_index.obj",
            obj_text(extra="f 1 2 5\n"),
            "face 4 (line 9) refers to vertex 5, but the file has 4 vertices",
            gui=True,
        ),
        Case(
            "obj-relative-before-first",
            "relative_bad.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
            "face 0 (line 4) refers to vertex -4, but only 3 vertices come before it",
            gui=True,
        ),
        Case("obj-relative-legal", "relative_ok.obj", rel, counts=(4, 3)),
        Case(
            "obj-index-0",
            "zero_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
            "face 0 (line 4) has index 0; OBJ indices start at 1",
        ),
        Case(
            "obj-index-beyond-int64",
            "overflow_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n",
            "line 4: face index 99999999999999999999999 is out of range",
        ),
        Case(
            "ply-negative-index",
            "negative.ply",
            ply_ascii(TET_V, [[0, 1, -1]] + TET_F[1:].tolist()),
            "face 0 refers to vertex -1, but the file has 4 vertices",
        ),
        Case(
            "ply-index-too-big",
            "big_index.ply",
            ply_binary(TET_V, [[0, 1, 2**31 - 1]]),
            "face 0 refers to vertex 2147483647, but the file has 4 vertices",
        ),
        Case(
            "off-index-too-big",
            "big_index.off",
            off_text(TET_V, [[0, 1, 4]]),
            "face 0 (line 7) refers to vertex 4, but the file has 4 vertices",
        ),
        Case("off-negative-counts", "negative_counts.off", b"OFF\n-1 1 0\n0 0 0\n3 0 0 0\n", "negative counts"),
        Case("gltf-index-too-big", "big_index.gltf", gltf_text(f=[[0, 1, 7]]), "face index out of range (0..3)"),
        Case(
            "gltf-negative-node",
            "negative_node.gltf",
            gltf_text(nodes=[{"mesh": 0}], scene_nodes=[-1]),
            "node -1 does not exist",
        ),
        # polygons, points and lines among the faces
        Case("obj-lines-points-and-quad", "mixed.obj", mixed, counts=(5, 3)),
        Case(
            "obj-two-corner-face",
            "two_corner.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n",
            "face 1 (line 5) has 2 corners; a face needs at least 3",
        ),
        Case(
            "obj-only-lines",
            "only_lines.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n",
            "the file has no faces (only points or lines)",
        ),
        Case(
            "off-two-corner-face",
            "two_corner.off",
            off_text(TET_V, [[0, 1, 2], [0, 1]]),
            "face 1 (line 8) has 2 corners",
        ),
        Case("ply-two-corner-face", "two_corner.ply", ply_binary(TET_V, [[0, 1, 2], [0, 1]]), "face 1 has 2 corners"),
        # a binary STL whose 80-byte header starts with "solid" is binary, and loads
        Case(
            "stl-binary-solid-header",
            "solid_header.stl",
            stl_binary(header=b"solid but binary: this header starts with the ASCII keyword"),
            counts=(12, 4),
        ),
        Case(
            "stl-binary-solid-header-padded",
            "solid_padded.stl",
            stl_binary(header=b"solid" + b" " * 75),
            counts=(12, 4),
        ),
        # a UTF-8 byte order mark before a text format
        Case("obj-utf8-bom", "bom.obj", BOM + obj_text(), counts=(4, 4)),
        Case("off-utf8-bom", "bom.off", BOM + off_text(), counts=(4, 4)),
        Case("ply-utf8-bom", "bom.ply", BOM + ply_ascii(), counts=(4, 4)),
        Case("stl-utf8-bom", "bom.stl", BOM + stl_ascii(), counts=(12, 4)),
        # more faces declared than held
        Case("ply-ascii-claims-more", "more_ascii.ply", ply_ascii(nf=9), "the file is truncated: 9 face rows declared"),
        Case("ply-binary-claims-more", "more_binary.ply", ply_binary(nf=9), "the file is truncated"),
        Case(
            "off-claims-more",
            "more.off",
            off_text(nf=9),
            "the file is truncated: the header declares 4 vertices and 9 faces",
        ),
        Case(
            "stl-claims-more",
            "more.stl",
            stl_binary(n=9),
            "the binary STL is truncated: its header declares 9 facets (534 bytes) but the file has 284 bytes",
        ),
        # absurd header counts: fail fast, allocate nothing
        Case(
            "ply-binary-1e12-faces",
            "huge_faces.ply",
            ply_binary(nf=10**12),
            "the file is truncated",
            huge=True,
            gui=True,
        ),
        Case(
            "ply-ascii-1e12-faces",
            "huge_faces_ascii.ply",
            ply_ascii(nf=10**12),
            "the file is truncated: 1000000000000 face rows declared",
            huge=True,
        ),
        Case(
            "ply-binary-1e12-vertices",
            "huge_vertices.ply",
            ply_binary(nv=10**12),
            "the file is truncated: 1000000000000 rows of 12 bytes declared",
            huge=True,
        ),
        Case(
            "ply-4e9-corner-face",
            "huge_list.ply",
            ply_header("binary_little_endian", 4, 1).replace(b"list uchar", b"list uint")
            + np.asarray(TET_V, "<f4").tobytes()
            + struct.pack("<I", 4 * 10**9)
            + b"\0" * 12,
            "the file is truncated",
            huge=True,
        ),
        Case("off-1e12-faces", "huge.off", off_text(nf=10**12), "the file is truncated", huge=True),
        Case(
            "stl-4e9-facets",
            "huge.stl",
            stl_binary(n=2**32 - 1),
            "the binary STL is truncated: its header declares 4294967295 facets",
            huge=True,
        ),
        Case(
            "gltf-1e12-accessor",
            "huge_accessor.gltf",
            gltf_text().replace(b'"count": 4,', b'"count": 1000000000000,'),
            "the file is truncated: accessor 0 reads past the end of its buffer",
            huge=True,
        ),
        Case(
            "gltf-1e12-zeros-accessor",
            "huge_zeros.gltf",
            _huge_zero_accessor(),
            "accessor 0 declares 1,000,000,000,000 values but has no data",
            huge=True,
        ),
        # wrong extensions
        Case("obj-named-stl", "obj_named.stl", obj_text(), "the content looks like OBJ: is the file extension wrong?"),
        Case("ply-named-obj", "ply_named.obj", ply_ascii(), "the content looks like PLY", gui=True),
        Case("binary-ply-named-obj", "binary_ply_named.obj", ply_binary(), "the content looks like PLY"),
        Case("stl-named-ply", "stl_named.ply", stl_binary(), "the content looks like STL"),
        Case("off-named-obj", "off_named.obj", off_text(), "the content looks like OFF"),
        Case("gltf-named-glb", "gltf_named.glb", tet_gltf, "the content looks like glTF (JSON)"),
        Case("glb-named-gltf", "glb_named.gltf", tet_glb, counts=(4, 4)),  # the glTF reader reads GLB too
        Case("unknown-extension", "mesh.xyz", obj_text(), "unsupported file type '.xyz'"),
        # paths
        Case("non-ascii-path-valid", "mes hé/façade ☃.obj", ico, counts=(ICO_V, ICO_F)),
        Case("non-ascii-path-invalid", "mes hé/cassé ☃.ply", ply_binary()[:-9], "the file is truncated", gui=True),
        Case("dotted-path", "dots/empty.obj", b"", EMPTY, arg="{root}//dots/./empty.obj"),
        Case(
            "newline-in-name",
            "new\nline.obj",
            b"",
            EMPTY,
            gui=True,
            skip=os.name != "posix" and "no newline in Windows file names",
        ),
        Case("directory", "folder.obj", kind="dir", problem="is a directory, not a mesh file", gui=True),
        Case("directory-no-extension", "folder", kind="dir", problem="is a directory, not a mesh file"),
        Case("missing", "absent.obj", kind="missing", problem="no such file", gui=True),
        Case(
            "unreadable",
            "locked.obj",
            obj_text(),
            mode=0,
            nobody=True,
            problem="cannot be read (permission denied)",
            gui=True,
            skip=no_mode,
        ),
        Case("readable-beside-unreadable", "unlocked.obj", obj_text(), nobody=True, counts=(4, 4), skip=no_mode),
        Case(
            "fifo",
            "pipe.obj",
            kind="fifo",
            problem="is not a regular file",
            gui=True,
            skip=not hasattr(os, "mkfifo") and "no named pipes",
        ),
        Case(
            "symlink-to-dev-zero",
            "zero.stl",
            kind="symlink",
            problem="is not a regular file",
            endless=True,
            skip=not os.path.exists("/dev/zero") and "no /dev/zero",
        ),
        # glTF node trees
        Case("gltf-deep-chain", "deep.gltf", gltf_text(nodes=nested_nodes(5000)), counts=(4, 4)),
        Case(
            "gltf-deep-chain-overflow",
            "deep_overflow.gltf",
            gltf_text(nodes=nested_nodes(400, 10.0)),
            "vertex 0 " + NONFINITE,
        ),
        Case(
            "gltf-node-cycle",
            "cycle.gltf",
            gltf_text(nodes=[{"children": [1]}, {"children": [0], "mesh": 0}]),
            "the node hierarchy is not a tree",
        ),
        Case(
            "gltf-self-child",
            "self_child.gltf",
            gltf_text(nodes=[{"children": [0], "mesh": 0}]),
            "the node hierarchy is not a tree",
        ),
        Case(
            "gltf-missing-child",
            "missing_node.gltf",
            gltf_text(nodes=[{"children": [5], "mesh": 0}]),
            "node 5 does not exist; there are 1",
        ),
        Case(
            "gltf-deep-json",
            "deep_json.gltf",
            b'{"nodes": ' + b"[" * 100000 + b"]" * 100000 + b"}",
            "not a valid GLTF file (RecursionError",
        ),
        Case("glb-zero-bytes", "zero.glb", b"", EMPTY),
    ]


CASES = _cases()
CASE_IDS = [c.id for c in CASES]
assert len(set(CASE_IDS)) == len(CASE_IDS)


def build_corpus(folder) -> dict[str, Case]:
    """Write every case's file under ``folder`` (searchable by everyone, for ``nobody``).

    Returns the cases by id, with ``arg`` set; a case this platform cannot make keeps its
    ``skip`` reason and has no file.
    """
    folder = Path(folder)
    folder.chmod(0o755)
    out = {}
    for case in CASES:
        path = folder / case.name
        arg = case.arg.format(root=folder) if case.arg else str(path)
        out[case.id] = Case(**{**case.__dict__, "arg": arg})
        if case.skip:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.parent.chmod(0o755)
        if case.kind == "dir":
            path.mkdir()
        elif case.kind == "fifo":
            os.mkfifo(path)
        elif case.kind == "symlink":
            path.symlink_to("/dev/zero")
        elif case.kind == "file":
            path.write_bytes(case.data)
            path.chmod(case.mode)
    return out


class fifo_guard:  # noqa: N801 - named as the `with` statement reads, as contextlib.suppress
    """While inside, a reader blocked on the FIFO ``path`` is released after ``seconds`` (a
    writer opens and closes it: the reader sees an empty file), so a regression fails a test
    instead of hanging the test process. No-op for other paths."""

    def __init__(self, path, seconds: float = 5.0) -> None:
        self.path, self.seconds = path, seconds

    def __enter__(self):
        import stat
        import threading

        self._done = threading.Event()
        try:
            is_fifo = stat.S_ISFIFO(os.lstat(self.path).st_mode)
        except OSError:
            is_fifo = False
        if is_fifo:
            self._thread = threading.Thread(target=self._release, daemon=True)
            self._thread.start()
        return self

    def _release(self) -> None:
        if self._done.wait(self.seconds):
            return
        try:  # fails (ENXIO) when nobody is reading: nothing to release
            os.close(os.open(self.path, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass

    def __exit__(self, *exc) -> None:
        self._done.set()


# -- running as another user, and the CLI driver -----------------------------------------
def as_root() -> bool:
    return hasattr(os, "geteuid") and os.geteuid() == 0


def run_as_nobody(fn, *args):
    """``fn(*args)`` (JSON-serialisable) in a forked child that dropped root for ``nobody``.

    Root reads any file whatever its mode, so permission checks need another user. The
    child does not exec (the interpreter may live where ``nobody`` cannot reach): it
    switches gid and uid, calls, and writes its euid and the result to a pipe.
    """
    import pwd

    try:
        user = pwd.getpwnam("nobody")
        uid, gid = user.pw_uid, user.pw_gid
    except KeyError:
        uid = gid = 65534
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into the caller
        try:
            os.close(read_end)
            os.setgroups([])
            os.setgid(gid)
            os.setuid(uid)
            try:
                report = [os.geteuid(), fn(*args)]
            except BaseException:  # noqa: BLE001 - carried to the parent
                import traceback

                report = [os.geteuid(), None, traceback.format_exc()]
            os.write(write_end, json.dumps(report).encode())
        finally:
            os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as fh:
        report = fh.read()
    os.waitpid(pid, 0)
    euid, result, *failure = json.loads(report)
    assert not failure, failure[0]
    assert euid == uid != 0
    return result


def load_report(path) -> list:
    """``["ok", V, F]``, or ``[exception type, message]``: what ``load_mesh(path)`` did."""
    from houghcore.io.load import load_mesh

    try:
        m = load_mesh(path)
    except BaseException as exc:  # noqa: BLE001 - reported, not raised
        return [type(exc).__name__, str(exc)]
    return ["ok", m.n_vertices, m.n_faces]


def run_cli(argv) -> dict:
    """``houghcore.cli.main(argv)``: exit code, stdout, and all stderr (Python's and fd 2's),
    seconds, and the peak of traced allocations in bytes."""
    import contextlib
    import io
    import time
    import traceback
    import tracemalloc

    from houghcore.cli import main as cli

    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryFile() as raw:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(raw.fileno(), 2)
        tracemalloc.start()
        start = time.perf_counter()
        try:
            with contextlib.redirect_stderr(err):
                try:
                    code = cli.main(list(argv), out=out)
                except BaseException:  # noqa: BLE001 - an escaped exception is the finding
                    code = "escaped"
                    err.write(traceback.format_exc())
        finally:
            seconds = time.perf_counter() - start
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            os.dup2(saved, 2)
            os.close(saved)
        raw.seek(0)
        fd_err = raw.read().decode("utf-8", "backslashreplace")
    return {"code": code, "out": out.getvalue(), "err": err.getvalue() + fd_err, "seconds": seconds, "peak": peak}


def drive(jobs_file, results_file) -> None:
    """Run each job of ``jobs_file`` (JSON list of ``{"id", "argv", "nobody"}``) with
    :func:`run_cli`, appending one JSON line per job to ``results_file`` as it finishes (so a
    hang shows which job never finished)."""
    jobs = json.loads(Path(jobs_file).read_text())
    with open(results_file, "a", encoding="utf-8") as fh:
        for job in jobs:
            fh.write(json.dumps({"id": job["id"], "started": True}) + "\n")
            fh.flush()
            if job["nobody"] and as_root():
                result = run_as_nobody(run_cli, job["argv"])
            else:
                result = run_cli(job["argv"])
            fh.write(json.dumps({"id": job["id"], **result}) + "\n")
            fh.flush()


DRIVER = (
    "import importlib.util, sys\n"
    "spec = importlib.util.spec_from_file_location('hostile_corpus', sys.argv[1])\n"
    "m = sys.modules['hostile_corpus'] = importlib.util.module_from_spec(spec)\n"
    "spec.loader.exec_module(m)\n"
    "m.drive(sys.argv[2], sys.argv[3])\n"
)


# -- fixtures ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def corpus():
    root = Path(tempfile.mkdtemp(prefix="hough-hostile-"))  # not under tmp_path: its parents are 0700
    try:
        yield build_corpus(root)
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _case(corpus, case_id) -> Case:
    case = corpus[case_id]
    if case.skip:
        pytest.skip(case.skip)
    return case


@pytest.fixture(scope="module")
def cli_results(corpus):
    """Every case through ``stats --json`` and ``detect``, in ONE driver subprocess."""
    warm = corpus["obj-relative-legal"].arg  # imports, and the voting kernel loaded, before any timing
    jobs = [
        {"id": "warmup/stats", "argv": ["stats", warm], "nobody": False},
        {"id": "warmup/detect", "argv": ["detect", warm], "nobody": False},
    ]
    for case in corpus.values():
        if not case.skip:  # a forked child must not vote: numba's OpenMP layer kills a child that forked
            jobs += [
                {"id": f"{case.id}/stats", "argv": ["stats", case.arg, "--json"], "nobody": case.nobody},
                {"id": f"{case.id}/detect", "argv": ["detect", case.arg], "nobody": case.nobody and not case.ok},
            ]
    work = Path(tempfile.mkdtemp(prefix="hough-driver-"))
    try:
        (work / "jobs.json").write_text(json.dumps(jobs))
        results = work / "results.jsonl"
        try:
            proc = subprocess.run(
                [sys.executable, "-c", DRIVER, __file__, str(work / "jobs.json"), str(results)],
                cwd=REPO,
                capture_output=True,
                text=True,
                timeout=TIMEOUT,
            )
        except subprocess.TimeoutExpired:
            started = [json.loads(line)["id"] for line in results.read_text().splitlines()]
            pytest.fail(f"the CLI did not finish within {TIMEOUT} s; it hangs on {started[-1]}")
        rows = [json.loads(line) for line in results.read_text().splitlines()] if results.exists() else []
        done = {r["id"]: r for r in rows if "code" in r}
        assert proc.returncode == 0 and len(done) == len(jobs), (proc.returncode, proc.stderr[-2000:])
        return done
    finally:
        shutil.rmtree(work, ignore_errors=True)


# -- load_mesh ---------------------------------------------------------------------------
@pytest.mark.parametrize("case_id", CASE_IDS)
def test_load_mesh_gives_counts_or_one_line_naming_the_file(corpus, case_id):
    case = _case(corpus, case_id)
    if case.endless:
        pytest.skip("reading it never ends: checked in the CLI subprocess, under a timeout")
    with fifo_guard(case.arg):
        result = run_as_nobody(load_report, case.arg) if case.nobody and as_root() else load_report(case.arg)
    if case.ok:
        assert result == ["ok", *case.counts]
        return
    kind, message = result
    assert kind == "MeshError", message
    assert "\n" not in message and message.startswith(f"{case.shown}: "), message
    assert case.problem in message, message


def test_the_readable_file_beside_the_unreadable_one_is_the_same_file(corpus):
    """So the unreadable case fails for its mode, not its content or folder."""
    locked, unlocked = _case(corpus, "unreadable"), _case(corpus, "readable-beside-unreadable")
    assert Path(locked.arg).parent == Path(unlocked.arg).parent
    assert Path(locked.arg).stat().st_mode & 0o777 == 0 and Path(unlocked.arg).read_bytes() == locked.data


# -- the CLI -----------------------------------------------------------------------------
@pytest.mark.slow  # the CLI in a subprocess
@pytest.mark.parametrize("command", ["stats", "detect"])
@pytest.mark.parametrize("case_id", CASE_IDS)
def test_cli_exit_code_and_one_stderr_line(request, corpus, cli_results, case_id, command):
    case = _case(corpus, case_id)
    r = cli_results[f"{case_id}/{command}"]
    assert "Traceback" not in r["err"] and r["code"] != "escaped", r["err"]
    refused = case.problem if not case.ok else case.detect_problem if command == "detect" else None
    if refused is None:
        assert (r["code"], r["err"]) == (0, ""), r["err"]  # not even a warning
        if command == "stats":
            st = json.loads(r["out"])
            assert (st["vertices"], st["faces"]) == case.counts
        return
    lines = r["err"].splitlines()
    assert r["code"] == 2 and len(lines) == 1 and r["err"].endswith("\n"), r["err"]
    assert lines[0].startswith(f"houghcore: {case.shown}: ") and refused in lines[0], lines[0]
    assert r["out"] == ""


@pytest.mark.slow  # the CLI in a subprocess
def test_cli_detect_finds_the_sphere_behind_a_non_ascii_path(corpus, cli_results):
    import re

    out = cli_results["non-ascii-path-valid/detect"]["out"]
    radius = float(re.search(r"sphere 1: .* radius ([-+.\de]+)", out).group(1))
    assert abs(radius - 1.0) < 0.05, out  # the unit icosphere (faces slightly inside)


@pytest.mark.slow  # the CLI in a subprocess
@pytest.mark.parametrize("case_id", [c.id for c in CASES if c.huge])
def test_absurd_header_counts_fail_fast_without_allocating(corpus, cli_results, case_id):
    _case(corpus, case_id)
    for command in ("stats", "detect"):
        r = cli_results[f"{case_id}/{command}"]
        assert r["code"] == 2
        assert r["seconds"] < 2.0 and r["peak"] < 16 * 2**20, (command, r["seconds"], r["peak"])


def _cli(*argv, env=None):
    return subprocess.run(
        [sys.executable, "-m", "houghcore", *argv],
        cwd=REPO,
        capture_output=True,
        timeout=TIMEOUT,
        env={**os.environ, **(env or {})},
    )


@pytest.mark.slow  # the CLI in a subprocess
@pytest.mark.parametrize(
    "case_id, command",
    [
        ("truncated-ply-binary", "stats"),
        ("ply-binary-1e12-faces", "detect"),
        ("random-glb", "stats"),
        ("directory", "detect"),
        ("fifo", "stats"),
        ("symlink-to-dev-zero", "stats"),
        ("non-ascii-path-invalid", "detect"),
        ("unknown-extension", "stats"),
    ],
)
def test_true_cli_subprocess_exits_2_with_one_line(corpus, case_id, command):
    case = _case(corpus, case_id)
    r = _cli(command, case.arg)
    err = r.stderr.decode()
    assert r.returncode == 2 and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith(f"houghcore: {case.arg}: ") and case.problem in err, err
    assert r.stdout == b""


@pytest.mark.slow  # the CLI in a subprocess
def test_true_cli_subprocess_stats_of_a_non_ascii_path(corpus):
    case = _case(corpus, "non-ascii-path-valid")
    r = _cli("stats", case.arg)
    assert (r.returncode, r.stderr) == (0, b"")
    size = Path(case.arg).stat().st_size
    assert r.stdout.decode() == f"{case.arg}: V {ICO_V:,}  E {ICO_E:,}  F {ICO_F:,}  bytes {size:,}\n"


@pytest.mark.slow  # the CLI in a subprocess
def test_true_cli_stats_of_a_non_ascii_path_on_an_ascii_stdout(corpus):
    """A stdout that cannot encode the path (a legacy Windows console, PYTHONIOENCODING=ascii)
    gets it backslash-escaped, as stderr does; a valid file still exits 0."""
    case = _case(corpus, "non-ascii-path-valid")
    r = _cli("stats", case.arg, env={"PYTHONIOENCODING": "ascii"})
    assert (r.returncode, r.stderr) == (0, b""), r.stderr.decode()
    shown = case.arg.encode("ascii", "backslashreplace")
    assert r.stdout.startswith(shown + f": V {ICO_V:,}  E {ICO_E:,}  F {ICO_F:,}".encode()), r.stdout


@pytest.mark.slow  # the CLI in a subprocess
@pytest.mark.skipif(sys.platform in ("win32", "darwin"), reason="file names that are not valid UTF-8")
def test_true_cli_with_a_file_name_that_is_not_utf8(tmp_path):
    """A name with byte 0xff: Python decodes it with surrogateescape; it must still load, and
    its error must be one line naming it."""
    folder = os.fsencode(tmp_path)
    good, bad = folder + b"/good\xffname.obj", folder + b"/bad\xffname.obj"
    with open(good, "wb") as f:
        f.write(obj_text())
    with open(bad, "wb") as f:
        f.write(obj_text()[:-4])
    r = _cli(b"stats", good)
    assert r.returncode == 0 and r.stderr == b"" and r.stdout.startswith(good + b": V 4  E 6  F 4"), r
    r = _cli(b"stats", bad)
    err = r.stderr.decode("utf-8", "backslashreplace")
    assert r.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "bad" in err and "name.obj: face 3 (line 8) has 1 corners" in err, err

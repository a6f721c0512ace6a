"""The glTF 2.0 and GLB reader: every triangle primitive of the default scene, nodes in file order."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from houghcore.io._parse import ParseError, mesh_fields

_GL_TYPES = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}


_GL_NORM = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


_GL_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


_GL_ITEM = {
    "nodes": "node",
    "meshes": "mesh",
    "accessors": "accessor",
    "bufferViews": "buffer view",
    "buffers": "buffer",
    "scenes": "scene",
}


#: Most values an accessor without data (no ``bufferView``: all zeros) may declare.
MAX_ZERO_ACCESSOR = 2**24


def _ref(g, kind: str, i):
    """``g[kind][i]``; an index that is not a whole number in range is a ParseError (a negative
    one would silently count from the end)."""
    items = g.get(kind, [])
    if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(items):
        raise ParseError(f"not a valid glTF file ({_GL_ITEM[kind]} {i!r} does not exist; there are {len(items)})")
    return items[i]


def _gltf_accessor(g, buffers, i):
    a = _ref(g, "accessors", i)
    if "sparse" in a:
        raise ParseError("unsupported glTF feature: sparse accessor")
    dt, width, count = np.dtype("<" + _GL_TYPES[a["componentType"]]), _GL_WIDTH[a["type"]], int(a["count"])
    if count < 0:
        raise ParseError(f"not a valid glTF file (accessor {i} has a negative count {count})")
    if "bufferView" not in a:
        if count > MAX_ZERO_ACCESSOR:
            raise ParseError(f"not a valid glTF file (accessor {i} declares {count:,} values but has no data)")
        return np.zeros((count, width), dt)
    bv = _ref(g, "bufferViews", a["bufferView"])
    buf = buffers(bv["buffer"])
    start = int(bv.get("byteOffset", 0)) + int(a.get("byteOffset", 0))
    stride = int(bv.get("byteStride") or dt.itemsize * width)
    end = start + stride * (count - 1) + dt.itemsize * width if count else start
    if (
        start < 0
        or count < 0
        or stride < dt.itemsize * width
        or end > min(len(buf), int(bv.get("byteOffset", 0)) + int(bv["byteLength"]))
    ):
        raise ParseError(f"the file is truncated: accessor {i} reads past the end of its buffer")
    arr = np.ndarray((count, width), dt, buffer=buf, offset=start, strides=(stride, dt.itemsize))
    if a.get("normalized") and a["componentType"] in _GL_NORM:
        return np.maximum(arr / _GL_NORM[a["componentType"]], -1.0)
    return arr


def _node_matrix(node) -> np.ndarray:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major in glTF
    x, y, z, w = np.array(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r * np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m


def read_gltf(data: bytes, path):
    chunk = None
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise ParseError("the GLB file is truncated")
        n, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A or 20 + n > len(data):
            raise ParseError("not a valid GLB file (no JSON chunk)")
        doc, at = data[20 : 20 + n], 20 + ((n + 3) & ~3)
        if at + 8 <= len(data) and struct.unpack_from("<I", data, at + 4)[0] == 0x004E4942:
            chunk = data[at + 8 : at + 8 + struct.unpack_from("<I", data, at)[0]]
    elif Path(path).suffix.lower() == ".glb":
        raise ParseError("not a valid GLB file (no 'glTF' magic)")
    else:
        doc = data
    g = json.loads(doc.decode("utf-8"))
    if not isinstance(g, dict):
        raise ParseError("not a valid glTF file (top level is not an object)")
    unsupported = {"KHR_draco_mesh_compression", "EXT_meshopt_compression"} & set(g.get("extensionsRequired", []))
    if unsupported:
        raise ParseError(f"unsupported glTF extension {sorted(unsupported)[0]}")
    cache = {}

    def buffers(b):
        if b not in cache:
            uri = _ref(g, "buffers", b).get("uri")
            if uri is None:
                if chunk is None:
                    raise ParseError(f"buffer {b} has no data")
                cache[b] = chunk
            elif uri.startswith("data:"):
                cache[b] = base64.b64decode(uri.split(",", 1)[1])
            else:
                f = Path(path).parent / unquote(uri)
                if not f.is_file():
                    raise ParseError(f"buffer file {uri!r} not found next to the glTF")
                cache[b] = f.read_bytes()
        return cache[b]

    nodes, vs, fs, nv = g.get("nodes", []), [], [], 0
    scenes = g.get("scenes") or [
        {"nodes": sorted(set(range(len(nodes))) - {c for nd in nodes for c in nd.get("children", [])})}
    ]
    stack, seen = (
        [(i, np.eye(4)) for i in reversed(_ref(g | {"scenes": scenes}, "scenes", g.get("scene", 0)).get("nodes", []))],
        set(),
    )
    while stack:  # depth-first, children in file order
        i, parent = stack.pop()
        node = _ref(g, "nodes", i)
        if i in seen:
            raise ParseError("not a valid glTF file (the node hierarchy is not a tree)")
        seen.add(i)
        world = parent @ _node_matrix(node)
        stack.extend((c, world) for c in reversed(node.get("children", [])))
        for prim in _ref(g, "meshes", node["mesh"])["primitives"] if "mesh" in node else []:
            mode = prim.get("mode", 4)
            if mode not in (4, 5, 6):
                continue  # points and lines
            pos = _gltf_accessor(g, buffers, prim["attributes"]["POSITION"]).astype(np.float64)
            idx = (
                _gltf_accessor(g, buffers, prim["indices"]).astype(np.int64)
                if "indices" in prim
                else np.arange(len(pos))[:, None]
            )
            if pos.shape[1] != 3 or idx.shape[1] != 1:
                raise ParseError("not a valid glTF file (POSITION must be VEC3 and indices SCALAR)")
            idx = idx.ravel()
            if mode == 4:
                if len(idx) % 3:
                    raise ParseError(f"mesh {node['mesh']} has {len(idx)} triangle indices, not a multiple of 3")
                tri = idx.reshape(-1, 3)
            else:
                k = np.arange(max(len(idx) - 2, 0))
                tri = (
                    np.stack([np.zeros_like(k), k + 1, k + 2], 1)
                    if mode == 6
                    else np.stack([k, k + 1 + k % 2, k + 2 - k % 2], 1)
                )
                tri = idx[tri] if len(k) else np.zeros((0, 3), np.int64)
            if np.linalg.det(world[:3, :3]) < 0:
                tri = tri[:, ::-1]  # a mirroring transform flips the winding
            if len(tri) and (tri.min() < 0 or tri.max() >= len(pos)):
                raise ParseError(f"mesh {node['mesh']} has a face index out of range (0..{len(pos) - 1})")
            vs.append(pos @ world[:3, :3].T + world[:3, 3])
            fs.append(tri + nv)
            nv += len(pos)
    if not fs:
        raise ParseError("the glTF scene contains no triangle mesh")
    return mesh_fields(np.concatenate(vs), np.concatenate(fs), 0, "%.9g")

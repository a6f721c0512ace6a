"""Parse mesh files into arrays, in file order: PLY, OFF, STL and glTF/GLB here, OBJ in
:mod:`houghcore.io.obj` (which uses the helpers here).

Each reader maps the file's bytes to a dict of :class:`houghcore.io.load.Mesh` fields
(``vertices``, ``faces``, ``triangulated``, ``number_format``; OBJ adds texture coordinates
and normals) and raises :class:`ParseError` with a user-readable, one-line description of
what is wrong; :func:`houghcore.io.load.load_mesh` turns that into a ``MeshError`` naming the
file.

Notes
-----
Vertex order, face order and counts are exactly those of the file: nothing is merged,
reordered or removed. Binary STL is read by trimesh, once the file size has shown it is
binary (an 80-byte header may start with ``solid``). The other readers are here, because
trimesh 5.2 does not keep the file's order or counts: it regroups OBJ faces by ``usemtl``,
silently drops 2-corner OBJ faces and reads index 0, moves PLY polygons after all triangles,
rejects binary PLY with mixed polygon sizes, fails on OFF under numpy 2, logs tracebacks and
returns partial data for bad ASCII STL, and walks glTF nodes in reverse (its scene order is
not the file's).
"""
from __future__ import annotations

import base64
import json
import re
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

#: Number of coordinate tokens looked at to detect a text file's number format.
FORMAT_SAMPLE = 300


class ParseError(ValueError):
    """A reader's own, user-readable description of what is wrong with the file."""


def _fields(vertices, faces, triangulated: int, number_format: str) -> dict:
    """A reader's result: the :class:`houghcore.io.load.Mesh` fields it read."""
    return {"vertices": vertices, "faces": faces, "triangulated": triangulated, "number_format": number_format}


_FIXED = re.compile(r"-?\d+\.(\d+)")


def detect_number_format(tokens) -> str:
    """printf format reproducing coordinate strings ``tokens`` (the first few hundred).

    All with ``d`` decimals and no exponent -> ``%.{d}f``; else the smallest ``%.{p}g``
    (``p >= 6``) that reproduces every token; else ``%.9g``.
    """
    toks = list(tokens)[:FORMAT_SAMPLE]
    if not toks:
        return "%.9g"
    m = [_FIXED.fullmatch(t) for t in toks]
    if all(m) and len({len(x.group(1)) for x in m}) == 1:
        return f"%.{len(m[0].group(1))}f"
    try:
        vals = [float(t) for t in toks]
    except ValueError:
        return "%.9g"
    for p in range(6, 18):
        if all(f"%.{p}g" % x == t for x, t in zip(vals, toks)):
            return f"%.{p}g"
    return "%.9g"


def fan_corners(counts) -> tuple[np.ndarray, int]:
    """Fan triangles of polygons with ``counts`` corners, as positions in their flat corner list.

    Parameters
    ----------
    counts : (p,) int
        Corners of each polygon, all at least 3; the polygons' corners lie one after another.

    Returns
    -------
    corners : (m, 3) int64
        Positions into the flat corner list: polygon ``(a, b, c, d)`` gives ``(a, b, c), (a, c, d)``,
        in the polygon's place in the face order.
    split : int
        Number of polygons with more than 3 corners.
    """
    counts = np.asarray(counts, dtype=np.int64)
    if not len(counts) or (counts == 3).all():
        return np.arange(3 * len(counts), dtype=np.int64).reshape(-1, 3), 0
    starts = np.cumsum(counts) - counts
    ntri = counts - 2
    poly = np.repeat(np.arange(len(counts)), ntri)
    j = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
    b = starts[poly]
    return np.stack([b, b + j, b + j + 1], axis=1), int((counts > 3).sum())


def _fan(flat, counts, n_vertices: int, *, lines=None):
    """Triangles ``(m, 3)`` and the polygon count split from polygons in ``flat``.

    ``flat`` holds the 0-based corners of all polygons, ``counts`` their sizes. Index errors
    name the polygon and, if given, its line.
    """
    flat = np.asarray(flat, dtype=np.int64)
    counts = np.asarray(counts, dtype=np.int64)
    where = (lambda k: f"face {k}" + (f" (line {lines[k]})" if lines is not None else ""))
    if len(counts) and counts.min() < 3:
        k = int(np.argmax(counts < 3))
        raise ParseError(f"{where(k)} has {counts[k]} corners; a face needs at least 3")
    out = (flat < 0) | (flat >= n_vertices)
    if out.any():
        t = int(np.argmax(out))
        k = int(np.searchsorted(np.cumsum(counts), t, side="right"))
        raise ParseError(f"{where(k)} refers to vertex {flat[t]}, but the file has {n_vertices} vertices")
    corners, split = fan_corners(counts)
    return flat[corners], split


def _floats(rows, what: str, first_line=None, flat=None):
    """(n, 3) float64 from token rows (a list, or a callable making it) or their first-3 ``flat``
    tokens; a row that is not 3 numbers is named in the error."""
    try:
        if flat is None:
            rl = rows() if callable(rows) else rows
            flat = [t for r in rl for t in r[:3]] if all(len(r) >= 3 for r in rl) else None
        if flat is not None:
            return np.fromiter(map(float, flat), np.float64, len(flat)).reshape(-1, 3)
    except ValueError:
        pass
    for i, r in enumerate(rows() if callable(rows) else rows):
        try:
            if len(r) < 3:
                raise ValueError
            [float(t) for t in r[:3]]
        except ValueError:
            at = f"line {first_line[i]}" if first_line is not None else f"{what} {i}"
            got = " ".join(t.decode("latin-1") if isinstance(t, bytes) else t for t in r[:4])
            raise ParseError(f"{at}: expected 3 coordinates, got {got!r}") from None
    raise AssertionError("unreachable")


def _records(lines, key: str):
    """Tokens after ``key`` of each line: (flat tokens when every line has 3, else None; rows())."""
    toks = (b" " if isinstance(key, bytes) else " ").join(lines).split()
    rows = (lambda: [s.split()[1:] for s in lines])
    if len(toks) == 4 * len(lines) and toks[::4].count(key) == len(lines):
        del toks[::4]
        return toks, rows
    return None, rows


def read_off(data: bytes, path):
    if b"\0" in data:
        raise ParseError("not a valid OFF file (binary data in a text format)")
    rows = []
    for n, s in enumerate(data.decode("latin-1").splitlines(), 1):
        t = s.split("#", 1)[0].split()
        if t:
            rows.append((n, t))
    if not rows or not re.fullmatch(r"(ST)?C?N?OFF", rows[0][1][0]):
        raise ParseError("not a valid OFF file (it must start with 'OFF')")
    head, body = (rows[0][1][1:], rows[1:]) if len(rows[0][1]) > 1 else (
        rows[1][1] if len(rows) > 1 else [], rows[2:])
    try:
        nv, nf = int(head[0]), int(head[1])
    except (IndexError, ValueError):
        raise ParseError("not a valid OFF file (no vertex and face counts after 'OFF')") from None
    if nv < 0 or nf < 0:
        raise ParseError(f"not a valid OFF file (negative counts: {nv} vertices, {nf} faces)")
    if nv + nf > len(body):
        raise ParseError(f"the file is truncated: the header declares {nv} vertices and {nf} faces "
                         f"but the file holds {len(body)} data lines")
    vrows = [r for _, r in body[:nv]]
    v = _floats(vrows, "vertex", [n for n, _ in body[:nv]])
    frows = body[nv:nv + nf]
    try:
        counts = np.array([int(r[0]) for _, r in frows], dtype=np.int64)
        if any(len(r) < 1 + c for (_, r), c in zip(frows, counts)):
            raise ValueError
        toks = [t for (_, r), c in zip(frows, counts) for t in r[1:1 + c]]
        flat = np.fromiter(map(int, toks), np.int64, len(toks))
    except ValueError:
        raise ParseError("not a valid OFF file (a face line is not 'n i1 ... in')") from None
    tri, split = _fan(flat, counts, nv, lines=[n for n, _ in frows])
    return _fields(v, tri, split, detect_number_format(t for r in vrows[:FORMAT_SAMPLE] for t in r[:3]))


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _ply_header(data: bytes):
    end = re.search(rb"end_header[ \t]*\r?\n", data[:65536])
    if not data.startswith(b"ply") or end is None:
        raise ParseError("not a valid PLY file (no 'ply' ... 'end_header' header)")
    fmt, elements = None, []  # [(name, count, [(property, type, list count type or None)])]
    for line in data[:end.start()].decode("latin-1").splitlines()[1:]:
        t = line.split()
        if not t or t[0] in ("comment", "obj_info"):
            continue
        if t[0] == "format" and len(t) >= 2:
            fmt = t[1]
        elif t[0] == "element" and len(t) == 3 and t[2].isdigit():
            elements.append((t[1], int(t[2]), []))
        elif t[0] == "property" and elements and len(t) == 3 and t[1] in _PLY_TYPES:
            elements[-1][2].append((t[2], _PLY_TYPES[t[1]], None))
        elif (t[0] == "property" and elements and len(t) == 5 and t[1] == "list"
              and t[2] in _PLY_TYPES and t[3] in _PLY_TYPES):
            elements[-1][2].append((t[4], _PLY_TYPES[t[3]], _PLY_TYPES[t[2]]))
        else:
            raise ParseError(f"not a valid PLY file (header line {line.strip()[:60]!r})")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise ParseError(f"not a valid PLY file (format {fmt!r})")
    if "vertex" not in [e[0] for e in elements]:
        raise ParseError("not a valid PLY file (no 'vertex' element)")
    return fmt, elements, end.end()


def _ply_columns(rows, props):
    """Columns of one element from per-row values: scalar -> (n,), list -> (counts, flat)."""
    cols = {}
    for k, (name, _, ct) in enumerate(props):
        vals = [r[k] for r in rows]
        if ct is None:
            cols[name] = np.array(vals, dtype=np.float64).reshape(-1)
        else:
            cols[name] = (np.array([len(x) for x in vals], dtype=np.int64),
                          np.concatenate([np.asarray(x, np.float64).reshape(-1) for x in vals]) if vals
                          else np.zeros(0))
    return cols


def _ply_ascii_element(lines, at, name, count, props):
    if at + count > len(lines):
        raise ParseError(f"the file is truncated: {count} {name} rows declared, {len(lines) - at} left")
    rows = lines[at:at + count]
    width, j = [], 0
    for _, _, ct in props:  # row 0 decides the widths of the fast path
        width.append(1 if ct is None else 1 + int(rows[0][j]) if rows else 1)
        j += width[-1]
    if rows and all(len(r) == j for r in rows):  # one table
        table = np.array(rows)
        cols, j = {}, 0
        for (name, _, ct), w in zip(props, width):
            if ct is None:
                cols[name] = table[:, j].astype(np.float64)
            elif (table[:, j].astype(np.int64) == w - 1).all():
                cols[name] = (np.full(count, w - 1, np.int64), table[:, j + 1:j + w].astype(np.int64).ravel())
            else:
                break
            j += w
        else:
            return cols, at + count
    out = []
    for r in rows:  # general walk
        vals, j = [], 0
        for _, _, ct in props:
            n = 1 if ct is None else int(r[j])
            j += ct is not None
            if n < 0 or j + n > len(r):
                raise ParseError("the file is truncated or malformed: an element row is too short")
            vals.append([float(t) for t in r[j:j + n]] if ct else float(r[j]))
            j += n
        out.append(vals)
    return _ply_columns(out, props), at + count


def _ply_binary_element(data, pos, count, props, order):
    def row(p):
        vals = []
        for _, t, ct in props:
            n = 1
            if ct is not None:
                dt = np.dtype(order + ct)
                if p + dt.itemsize > len(data):
                    raise ParseError("the file is truncated: it ends inside an element row")
                n, p = int(np.frombuffer(data, dt, 1, p)[0]), p + dt.itemsize
            dt = np.dtype(order + t)
            if p + n * dt.itemsize > len(data):
                raise ParseError("the file is truncated: it ends inside an element row")
            vals.append(np.frombuffer(data, dt, n, p) if ct else np.frombuffer(data, dt, 1, p)[0])
            p += n * dt.itemsize
        return vals, p

    if not props:
        return {}, pos
    first = row(pos)[0] if count else []
    fields = []
    for (name, t, ct), x in zip(props, first):  # fast path: every list as long as in row 0
        fields += [(name + "#n", order + ct), (name, order + t, (len(x),))] if ct else [(name, order + t)]
    dt = np.dtype(fields) if fields else np.dtype([])
    if count * dt.itemsize > len(data) - pos and all(ct is None for _, _, ct in props):
        raise ParseError(f"the file is truncated: {count} rows of {dt.itemsize} bytes declared, "
                         f"{len(data) - pos} left")
    if count and count * dt.itemsize <= len(data) - pos:
        arr = np.frombuffer(data, dt, count, pos)
        if all((arr[n + "#n"] == arr.dtype[n].shape[0]).all() for n, _, ct in props if ct):
            cols = {n: (np.full(count, arr.dtype[n].shape[0], np.int64), arr[n].ravel())
                    if ct else arr[n] for n, _, ct in props}
            return cols, pos + count * dt.itemsize
    out = []
    for _ in range(count):  # mixed list sizes: walk row by row
        vals, pos = row(pos)
        out.append(vals)
    return _ply_columns(out, props), pos


def read_ply(data: bytes, path):
    fmt, elements, pos = _ply_header(data)
    cols, order = {}, "<" if fmt == "binary_little_endian" else ">"
    if fmt == "ascii":
        lines = [s.split() for s in data[pos:].decode("latin-1").splitlines() if s.strip()]
        pos = 0
    for name, count, props in elements:
        if fmt == "ascii":
            c, pos = _ply_ascii_element(lines, pos, name, count, props)
        else:
            c, pos = _ply_binary_element(data, pos, count, props, order)
        cols[name] = (c, props)
    (vc, vprops) = cols["vertex"]
    types = {n: t for n, t, ct in vprops if ct is None}
    if not {"x", "y", "z"} <= set(types):
        raise ParseError("not a valid PLY file (the vertex element needs scalar x, y and z)")
    v = np.stack([np.asarray(vc[a], np.float64) for a in "xyz"], axis=1).reshape(-1, 3)
    if any(ct for _, _, ct in vprops):  # tokens of x, y, z cannot be found by column
        number_format = "%.9g"
    elif fmt == "ascii":
        names = [n for n, _, _ in vprops]
        cidx = [names.index(a) for a in "xyz"]
        n_at = next(k for k, e in enumerate(elements) if e[0] == "vertex")
        skip = sum(e[1] for e in elements[:n_at])
        number_format = detect_number_format(
            lines[skip + i][j] for i in range(min(len(v), FORMAT_SAMPLE)) for j in cidx)
    else:
        number_format = "%.17g" if "f8" in (types["x"], types["y"], types["z"]) else "%.9g"
    if "face" not in cols:
        return _fields(v, np.zeros((0, 3), np.int64), 0, number_format)
    fc, fprops = cols["face"]
    lst = next((n for n, _, ct in fprops if ct and n in ("vertex_indices", "vertex_index")), None) or next(
        (n for n, _, ct in fprops if ct), None)
    if lst is None:
        raise ParseError("not a valid PLY file (the face element has no vertex index list)")
    counts, flat = fc[lst]
    if not np.array_equal(flat, np.round(flat)):
        raise ParseError("not a valid PLY file (vertex indices must be integers)")
    tri, split = _fan(flat.astype(np.int64), counts, len(v))
    return _fields(v, tri, split, number_format)


def read_stl(data: bytes, path):
    import io

    from trimesh.exchange import stl

    n = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    binary = len(data) == 84 + 50 * n  # an 80-byte header may start with "solid" and still be binary
    if binary:
        r = stl.load_stl_binary(io.BytesIO(data))
        return _fields(np.asarray(r["vertices"], np.float64), np.asarray(r["faces"], np.int64), 0, "%.9g")
    if not _CONTROL.search(data[:4096]) and data.lstrip()[:5].lower() != b"solid":
        raise ParseError("not a valid STL file (text that does not start with 'solid', and not the size a "
                         "binary STL header declares)")
    if b"\0" in data or data.lstrip()[:5].lower() != b"solid":
        if n >= 0:
            raise ParseError(f"the binary STL is truncated: its header declares {n} facets "
                             f"({84 + 50 * n} bytes) but the file has {len(data)} bytes")
        raise ParseError("not a valid STL file (too short for a binary STL, no 'solid' keyword)")
    # ASCII: parsed here (trimesh's reader logs tracebacks and returns partial data on bad files)
    n_end = data.count(b"endfacet")
    n = data.count(b"facet") - n_end
    if not (n == n_end == data.count(b"endloop") == data.count(b"outer") and 3 * n == data.count(b"vertex")):
        raise ParseError("not a valid ASCII STL file (each facet needs 'outer loop', 3 vertices, 'endloop'; "
                         "truncated?)")
    if not _ENDSOLID.search(data[-4096:]):
        raise ParseError("the ASCII STL is truncated: it does not end with 'endsolid'")
    flat, _ = _records([s for s in (ln.lstrip() for ln in data.splitlines()) if s[:6] == b"vertex"], b"vertex")
    if flat is None:  # "vertex x y z" not one per line: the slow, general way
        flat = [t for r in re.findall(rb"\bvertex\s+(\S+)\s+(\S+)\s+(\S+)", data) for t in r]
    if len(flat) != 9 * n:
        raise ParseError("not a valid ASCII STL file (a vertex line is not 'vertex x y z')")
    v = _floats(lambda: [flat[i:i + 3] for i in range(0, len(flat), 3)], "vertex", flat=flat)
    sample = [t.decode("latin-1") for t in flat[:FORMAT_SAMPLE]]
    return _fields(v, np.arange(len(v), dtype=np.int64).reshape(-1, 3), 0, detect_number_format(sample))


_ENDSOLID = re.compile(rb"endsolid[^\r\n]*\s*\Z", re.I)
_CONTROL = re.compile(rb"[\x00-\x08\x0e-\x1f\x7f]")   # bytes no text file has

_GL_TYPES = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
_GL_NORM = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_GL_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


_GL_ITEM = {"nodes": "node", "meshes": "mesh", "accessors": "accessor", "bufferViews": "buffer view",
            "buffers": "buffer", "scenes": "scene"}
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
    if start < 0 or count < 0 or stride < dt.itemsize * width or end > min(
            len(buf), int(bv.get("byteOffset", 0)) + int(bv["byteLength"])):
        raise ParseError(f"the file is truncated: accessor {i} reads past the end of its buffer")
    arr = np.ndarray((count, width), dt, buffer=buf, offset=start, strides=(stride, dt.itemsize))
    if a.get("normalized") and a["componentType"] in _GL_NORM:
        return np.maximum(arr / _GL_NORM[a["componentType"]], -1.0)
    return arr


def _node_matrix(node) -> np.ndarray:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major in glTF
    x, y, z, w = np.array(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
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
        doc, at = data[20:20 + n], 20 + ((n + 3) & ~3)
        if at + 8 <= len(data) and struct.unpack_from("<I", data, at + 4)[0] == 0x004E4942:
            chunk = data[at + 8:at + 8 + struct.unpack_from("<I", data, at)[0]]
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
    scenes = g.get("scenes") or [{"nodes": sorted(set(range(len(nodes))) - {
        c for nd in nodes for c in nd.get("children", [])})}]
    stack, seen = [(i, np.eye(4)) for i in reversed(_ref(g | {"scenes": scenes}, "scenes", g.get("scene", 0))
                                                    .get("nodes", []))], set()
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
            idx = (_gltf_accessor(g, buffers, prim["indices"]).astype(np.int64)
                   if "indices" in prim else np.arange(len(pos))[:, None])
            if pos.shape[1] != 3 or idx.shape[1] != 1:
                raise ParseError("not a valid glTF file (POSITION must be VEC3 and indices SCALAR)")
            idx = idx.ravel()
            if mode == 4:
                if len(idx) % 3:
                    raise ParseError(f"mesh {node['mesh']} has {len(idx)} triangle indices, not a multiple of 3")
                tri = idx.reshape(-1, 3)
            else:
                k = np.arange(max(len(idx) - 2, 0))
                tri = (np.stack([np.zeros_like(k), k + 1, k + 2], 1) if mode == 6 else
                       np.stack([k, k + 1 + k % 2, k + 2 - k % 2], 1))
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
    return _fields(np.concatenate(vs), np.concatenate(fs), 0, "%.9g")



#: ``source_format`` -> reader ``(data: bytes, path) -> dict``, OBJ aside (:mod:`houghcore.io.obj`).
READERS = {"off": read_off, "ply": read_ply, "stl": read_stl,
           "glb": read_gltf, "gltf": read_gltf}

__all__ = ["FORMAT_SAMPLE", "READERS", "ParseError", "detect_number_format", "fan_corners", "read_gltf",
           "read_off", "read_ply", "read_stl"]

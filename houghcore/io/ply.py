"""The PLY reader: ASCII and binary (both byte orders), any property layout, in file order."""

from __future__ import annotations

import re

import numpy as np

from houghcore.io._parse import FORMAT_SAMPLE, ParseError, detect_number_format, fan_polygons, mesh_fields
from houghcore.typed import Float, Int

# one element's property: a scalar column (n,), or a list property's (counts, flat values)
Column = Float | tuple[Int, np.ndarray]

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}


def _ply_header(data: bytes):
    end = re.search(rb"end_header[ \t]*\r?\n", data[:65536])
    if not data.startswith(b"ply") or end is None:
        raise ParseError("not a valid PLY file (no 'ply' ... 'end_header' header)")
    fmt = None
    elements: list = []  # [(name, count, [(property, type, list count type or None)])]
    for line in data[: end.start()].decode("latin-1").splitlines()[1:]:
        t = line.split()
        if not t or t[0] in ("comment", "obj_info"):
            continue
        if t[0] == "format" and len(t) >= 2:
            fmt = t[1]
        elif t[0] == "element" and len(t) == 3 and t[2].isdigit():
            elements.append((t[1], int(t[2]), []))
        elif t[0] == "property" and elements and len(t) == 3 and t[1] in _PLY_TYPES:
            elements[-1][2].append((t[2], _PLY_TYPES[t[1]], None))
        elif (
            t[0] == "property"
            and elements
            and len(t) == 5
            and t[1] == "list"
            and t[2] in _PLY_TYPES
            and t[3] in _PLY_TYPES
        ):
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
    cols: dict[str, Column] = {}
    for k, (name, _, ct) in enumerate(props):
        vals = [r[k] for r in rows]
        if ct is None:
            cols[name] = np.array(vals, dtype=np.float64).reshape(-1)
        else:
            cols[name] = (
                np.array([len(x) for x in vals], dtype=np.int64),
                np.concatenate([np.asarray(x, np.float64).reshape(-1) for x in vals]) if vals else np.zeros(0),
            )
    return cols


def _ply_ascii_element(lines, at, name, count, props):
    if at + count > len(lines):
        raise ParseError(f"the file is truncated: {count} {name} rows declared, {len(lines) - at} left")
    rows = lines[at : at + count]
    width, j = [], 0
    for _, _, ct in props:  # row 0 decides the widths of the fast path
        width.append(1 if ct is None else 1 + int(rows[0][j]) if rows else 1)
        j += width[-1]
    if rows and all(len(r) == j for r in rows):  # one table
        table = np.array(rows)
        cols: dict[str, Column] = {}
        j = 0
        for (name, _, ct), w in zip(props, width):
            if ct is None:
                cols[name] = table[:, j].astype(np.float64)
            elif (table[:, j].astype(np.int64) == w - 1).all():
                cols[name] = (np.full(count, w - 1, np.int64), table[:, j + 1 : j + w].astype(np.int64).ravel())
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
            vals.append([float(t) for t in r[j : j + n]] if ct else float(r[j]))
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
    fields: list[tuple] = []  # a structured dtype's (name, format[, shape]) entries
    for (name, t, ct), x in zip(props, first):  # fast path: every list as long as in row 0
        fields += [(name + "#n", order + ct), (name, order + t, (len(x),))] if ct else [(name, order + t)]
    dt = np.dtype(fields) if fields else np.dtype([])
    if count * dt.itemsize > len(data) - pos and all(ct is None for _, _, ct in props):
        raise ParseError(f"the file is truncated: {count} rows of {dt.itemsize} bytes declared, {len(data) - pos} left")
    if count and count * dt.itemsize <= len(data) - pos:
        arr = np.frombuffer(data, dt, count, pos)
        if all((arr[n + "#n"] == arr.dtype[n].shape[0]).all() for n, _, ct in props if ct):
            cols = {
                n: (np.full(count, arr.dtype[n].shape[0], np.int64), arr[n].ravel()) if ct else arr[n]
                for n, _, ct in props
            }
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
            lines[skip + i][j] for i in range(min(len(v), FORMAT_SAMPLE)) for j in cidx
        )
    else:
        number_format = "%.17g" if "f8" in (types["x"], types["y"], types["z"]) else "%.9g"
    if "face" not in cols:
        return mesh_fields(v, np.zeros((0, 3), np.int64), 0, number_format)
    fc, fprops = cols["face"]
    lst = next((n for n, _, ct in fprops if ct and n in ("vertex_indices", "vertex_index")), None) or next(
        (n for n, _, ct in fprops if ct), None
    )
    if lst is None:
        raise ParseError("not a valid PLY file (the face element has no vertex index list)")
    counts, flat = fc[lst]
    if not np.array_equal(flat, np.round(flat)):
        raise ParseError("not a valid PLY file (vertex indices must be integers)")
    tri, split = fan_polygons(flat.astype(np.int64), counts, len(v))
    return mesh_fields(v, tri, split, number_format)

"""The STL reader, binary or ASCII (told apart by the size a binary header declares), in file order."""

from __future__ import annotations

import re

import numpy as np

from houghcore.io._parse import FORMAT_SAMPLE, ParseError, detect_number_format, float_rows, mesh_fields, token_records

#: One binary STL facet: its normal, its three corners (little-endian float32) and the
#: attribute count; the records follow an 80-byte header and the facet count (uint32).
_FACET = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attributes", "<u2")])


def read_stl(data: bytes, path):
    n = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    binary = len(data) == 84 + 50 * n  # an 80-byte header may start with "solid" and still be binary
    if binary:  # numpy's view of the records (trimesh's reader, without importing trimesh)
        v = np.frombuffer(data, _FACET, count=n, offset=84)["corners"].reshape(-1, 3).astype(np.float64)
        return mesh_fields(v, np.arange(len(v), dtype=np.int64).reshape(-1, 3), 0, "%.9g")
    if not _CONTROL.search(data[:4096]) and data.lstrip()[:5].lower() != b"solid":
        raise ParseError(
            "not a valid STL file (text that does not start with 'solid', and not the size a "
            "binary STL header declares)"
        )
    if b"\0" in data or data.lstrip()[:5].lower() != b"solid":
        if n >= 0:
            raise ParseError(
                f"the binary STL is truncated: its header declares {n} facets "
                f"({84 + 50 * n} bytes) but the file has {len(data)} bytes"
            )
        raise ParseError("not a valid STL file (too short for a binary STL, no 'solid' keyword)")
    # ASCII: parsed here (trimesh's reader logs tracebacks and returns partial data on bad files)
    n_end = data.count(b"endfacet")
    n = data.count(b"facet") - n_end
    if not (n == n_end == data.count(b"endloop") == data.count(b"outer") and 3 * n == data.count(b"vertex")):
        raise ParseError(
            "not a valid ASCII STL file (each facet needs 'outer loop', 3 vertices, 'endloop'; truncated?)"
        )
    if not _ENDSOLID.search(data[-4096:]):
        raise ParseError("the ASCII STL is truncated: it does not end with 'endsolid'")
    flat, _ = token_records([s for s in (ln.lstrip() for ln in data.splitlines()) if s[:6] == b"vertex"], b"vertex")
    if flat is None:  # "vertex x y z" not one per line: the slow, general way
        flat = [t for r in re.findall(rb"\bvertex\s+(\S+)\s+(\S+)\s+(\S+)", data) for t in r]
    if len(flat) != 9 * n:
        raise ParseError("not a valid ASCII STL file (a vertex line is not 'vertex x y z')")
    v = float_rows(lambda: [flat[i : i + 3] for i in range(0, len(flat), 3)], "vertex", flat=flat)
    sample = [t.decode("latin-1") for t in flat[:FORMAT_SAMPLE]]
    return mesh_fields(v, np.arange(len(v), dtype=np.int64).reshape(-1, 3), 0, detect_number_format(sample))


_ENDSOLID = re.compile(rb"endsolid[^\r\n]*\s*\Z", re.I)


_CONTROL = re.compile(rb"[\x00-\x08\x0e-\x1f\x7f]")  # bytes no text file has

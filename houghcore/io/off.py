"""The OFF reader (ASCII), in file order."""

from __future__ import annotations

import re

import numpy as np

from houghcore.io._parse import FORMAT_SAMPLE, ParseError, detect_number_format, fan_polygons, float_rows, mesh_fields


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
    head, body = (rows[0][1][1:], rows[1:]) if len(rows[0][1]) > 1 else (rows[1][1] if len(rows) > 1 else [], rows[2:])
    try:
        nv, nf = int(head[0]), int(head[1])
    except (IndexError, ValueError):
        raise ParseError("not a valid OFF file (no vertex and face counts after 'OFF')") from None
    if nv < 0 or nf < 0:
        raise ParseError(f"not a valid OFF file (negative counts: {nv} vertices, {nf} faces)")
    if nv + nf > len(body):
        raise ParseError(
            f"the file is truncated: the header declares {nv} vertices and {nf} faces "
            f"but the file holds {len(body)} data lines"
        )
    vrows = [r for _, r in body[:nv]]
    v = float_rows(vrows, "vertex", [n for n, _ in body[:nv]])
    frows = body[nv : nv + nf]
    try:
        counts = np.array([int(r[0]) for _, r in frows], dtype=np.int64)
        if any(len(r) < 1 + c for (_, r), c in zip(frows, counts)):
            raise ValueError
        toks = [t for (_, r), c in zip(frows, counts) for t in r[1 : 1 + c]]
        flat = np.fromiter(map(int, toks), np.int64, len(toks))
    except ValueError:
        raise ParseError("not a valid OFF file (a face line is not 'n i1 ... in')") from None
    tri, split = fan_polygons(flat, counts, nv, lines=[n for n, _ in frows])
    return mesh_fields(v, tri, split, detect_number_format(t for r in vrows[:FORMAT_SAMPLE] for t in r[:3]))

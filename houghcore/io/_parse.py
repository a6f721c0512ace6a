"""What the text and binary readers share: the parse error, the number format of a file, polygon
fans, float rows and token records."""

from __future__ import annotations

import re

import numpy as np

#: Number of coordinate tokens looked at to detect a text file's number format.
FORMAT_SAMPLE = 300


class ParseError(ValueError):
    """A reader's own, user-readable description of what is wrong with the file."""


def mesh_fields(vertices, faces, triangulated: int, number_format: str) -> dict:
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
    found = [_FIXED.fullmatch(t) for t in toks]
    m = [x for x in found if x is not None]
    if len(m) == len(found) and len({len(x.group(1)) for x in m}) == 1:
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


def fan_polygons(flat, counts, n_vertices: int, *, lines=None):
    """Triangles ``(m, 3)`` and the polygon count split from polygons in ``flat``.

    ``flat`` holds the 0-based corners of all polygons, ``counts`` their sizes. Index errors
    name the polygon and, if given, its line.
    """
    flat = np.asarray(flat, dtype=np.int64)
    counts = np.asarray(counts, dtype=np.int64)

    def where(k):
        return f"face {k}" + (f" (line {lines[k]})" if lines is not None else "")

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


def float_rows(rows, what: str, first_line=None, flat=None):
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


def token_records(lines, key: str | bytes):
    """Tokens after ``key`` of each line: (flat tokens when every line has 3, else None; rows())."""
    toks: list = (b" " if isinstance(key, bytes) else " ").join(lines).split()

    def rows():
        return [s.split()[1:] for s in lines]

    if len(toks) == 4 * len(lines) and toks[::4].count(key) == len(lines):
        del toks[::4]
        return toks, rows
    return None, rows

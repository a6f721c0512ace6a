"""The OBJ text of a mesh: ``v``/``vt``/``vn`` lines in a printf number format, the primitive
block, ``f`` lines; shared by the writers (:mod:`houghcore.io.export`) and the exact sizer
(:mod:`houghcore.io.objsize`), which must count the very bytes written."""

from __future__ import annotations

import numpy as np


def _check_number_format(number_format: str) -> None:
    try:
        ok = isinstance(number_format % 1.5, str) and "\n" not in number_format % 1.5
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"number_format must be a printf format for one number, e.g. '%.6f', got {number_format!r}")


def obj_text(
    vertices,
    faces,
    *,
    primitives=(),
    number_format: str = "%.6f",
    header_lines=(),
    texcoords=None,
    face_texcoords=None,
    file_normals=None,
    face_file_normals=None,
    texcoord_format: str | None = None,
    normal_format: str | None = None,
    primitive_text: str | None = None,
    trailer: str = "",
) -> str:
    """The OBJ text of a triangle mesh plus primitive comment lines.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        0-based indices into ``vertices``; written 1-based.
    primitives : sequence of Sphere
        Each written as its ``obj_line(number_format)`` comment, between the ``v`` (``vt``,
        ``vn``) and ``f`` lines.
    number_format : str
        printf format of one coordinate, e.g. the source's (``Mesh.number_format``).
    header_lines : sequence of str
        Comment lines at the top (``"# "`` is prepended unless a line starts with ``#``).
    texcoords, face_texcoords : (t, k) float and (m, 3) int, optional
        ``vt`` lines (k = 1, 2 or 3 numbers) and each corner's 0-based index into them, ``-1``
        for a corner without one; faces are then written ``f a/b c/d e/f``.
    file_normals, face_file_normals : (q, 3) float and (m, 3) int, optional
        ``vn`` lines and their corner indices (``f a//c ...`` or ``f a/b/c ...``).
    texcoord_format, normal_format : str, optional
        printf formats of the ``vt`` and ``vn`` numbers; default ``number_format``.
    primitive_text : str, optional
        Written in place of the primitives' lines (the simplified OBJ's lines and loops).
    trailer : str
        Written after the ``f`` lines.

    Returns
    -------
    str
        Ends with a newline; vectorised, about a second per million faces.

    Raises
    ------
    ValueError
        Bad shapes, non-finite coordinates, indices out of range, or a bad number format.

    Notes
    -----
    Texture coordinates and file normals are written as given, NaN included.
    """
    v = np.asarray(vertices, dtype=np.float64) if np.size(vertices) else np.zeros((0, 3))
    f = np.asarray(faces, dtype=np.int64) if np.size(faces) else np.zeros((0, 3), np.int64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if not np.isfinite(v).all():
        raise ValueError(f"vertex {int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])} has a non-finite coordinate")
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"face indices must lie in 0..{len(v) - 1}, got {f.min()}..{f.max()}")
    texcoord_format = texcoord_format or number_format
    normal_format = normal_format or number_format
    for fmt in (number_format, texcoord_format, normal_format):
        _check_number_format(fmt)
    vt, ft = _corner_attribute("texcoords", texcoords, face_texcoords, f, (1, 2, 3))
    vn, fn = _corner_attribute("file_normals", file_normals, face_file_normals, f, (3,))
    head = [h if h.startswith("#") else "# " + h for h in (" ".join(str(x).splitlines()) for x in header_lines)]
    prims = "".join(p.obj_line(number_format) + "\n" for p in primitives) if primitive_text is None else primitive_text
    return (
        "".join(line + "\n" for line in head)
        + number_records("v", v, number_format)
        + number_records("vt", vt, texcoord_format)
        + number_records("vn", vn, normal_format)
        + prims
        + _face_lines(f, ft, fn)
        + trailer
    )


def _corner_attribute(name, values, index, faces, widths):
    if values is None and index is None:
        return None, None
    if values is None or index is None:
        raise ValueError(f"{name} and face_{name} must be given together")
    values = np.asarray(values, dtype=np.float64)
    index = np.asarray(index, dtype=np.int64).reshape(-1, 3) if np.size(index) == 0 else np.asarray(index, np.int64)
    values = values.reshape(0, widths[-1]) if values.size == 0 and values.ndim != 2 else values
    if values.ndim != 2 or values.shape[1] not in widths:
        raise ValueError(f"{name} must have shape (t, {' or '.join(map(str, widths))}), got {values.shape}")
    if index.shape != faces.shape:
        raise ValueError(f"face_{name} must have the shape of faces {faces.shape}, got {index.shape}")
    if index.size and (index.min() < -1 or index.max() >= len(values)):
        raise ValueError(f"face_{name} must lie in -1..{len(values) - 1}, got {index.min()}..{index.max()}")
    return values, index


def number_records(keyword: str, values, number_format: str) -> str:
    """``keyword x y ...`` lines of the rows of ``values`` (None: no lines)."""
    if values is None or not len(values):
        return ""
    line = keyword + (" " + number_format) * values.shape[1] + "\n"
    return (line * len(values)) % tuple(values.ravel().tolist())


_CORNER = {0: "%d", 1: "%d/%d", 2: "%d//%d", 3: "%d/%d/%d"}


def _face_lines(f, ft, fn) -> str:
    """``f`` lines; each corner ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` as it has them."""
    if not len(f):
        return ""
    if ft is None and fn is None:
        return ("f %d %d %d\n" * len(f)) % tuple((f + 1).ravel().tolist())
    zeros = np.zeros(f.shape, np.int64)
    has_t = ft >= 0 if ft is not None else zeros.astype(bool)
    has_n = fn >= 0 if fn is not None else zeros.astype(bool)
    shape = has_t * 1 + has_n * 2  # per corner: which of vt, vn it has
    combo = shape @ np.array([16, 4, 1])  # per face
    kinds = np.unique(combo)
    lines = np.empty(len(f), object) if len(kinds) > 1 else None
    for kind in kinds:
        rows = np.flatnonzero(combo == kind) if lines is not None else slice(None)
        corner = [int(kind) >> s & 3 for s in (4, 2, 0)]
        cols = []
        for c, k in enumerate(corner):
            cols.append(f[rows, c] + 1)
            if k & 1:
                cols.append(ft[rows, c] + 1)
            if k & 2:
                cols.append(fn[rows, c] + 1)
        fmt = "f " + " ".join(_CORNER[k] for k in corner) + "\n"
        n = len(cols[0])
        text = (fmt * n) % tuple(np.stack(cols, axis=1).ravel().tolist())
        if lines is None:
            return text
        lines[rows] = text.split("\n")[:-1]
    assert lines is not None  # several corner shapes (with one, the loop returned its text)
    return "\n".join(lines.tolist()) + "\n"


__all__ = ["number_records", "obj_text"]

r"""Parse Wavefront OBJ ``v``, ``vt``, ``vn`` and ``f`` records into arrays, vectorised.

The bytes are split into lines once; records are told apart by their first bytes, and the
numbers of each record kind are parsed in one ``numpy.fromstring`` call after the keyword
is blanked out. Faces whose corners all have the same shape (``v``, ``v/vt``, ``v/vt/vn``
or ``v//vn``), polygons of any size and relative (negative) indices all take this path;
faces mixing corner shapes, and every malformed file, take a line-by-line path that also
names the offending line.

Notes
-----
Indices in the file are 1-based, or negative (relative to the records read so far); the
arrays returned are 0-based. Corners without a ``/vt`` (``/vn``) get ``-1`` in
``face_texcoords`` (``face_file_normals``); the attribute is ``None`` when no corner has
one, or when the file has no ``vt`` (``vn``) records at all; records no face refers to
are not read (nor checked). ``vt`` keeps its 1, 2 or 3
components (the most any record has; missing ones are 0, OBJ's default). Lines ending in
``\`` continue on the next line. Other records (``vp``, ``l``, ``p``, ``o``, ``g``, ``s``,
``usemtl``, ``mtllib``) and comments are skipped.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from houghcore.io._parse import FORMAT_SAMPLE, ParseError, detect_number_format, fan_corners

_SPACE, _TAB, _NL, _SLASH = 32, 9, 10, 47
#: Per-record-kind keyword, and how many numbers each record needs and keeps.
_KINDS = {
    "v": (b"v", 3, 3, "3 coordinates"),
    "vt": (b"vt", 1, 3, "1 to 3 texture coordinates"),
    "vn": (b"vn", 3, 3, "3 normal components"),
}
_ABSENT = np.iinfo(np.int64).min
#: Indices this large are out of range of any file (and near what int64 holds).
_BIG = 2**62


def read_obj(data: bytes, path=None) -> dict:
    """The :class:`houghcore.io.load.Mesh` fields of OBJ ``data``.

    Returns
    -------
    dict
        ``vertices``, ``faces``, ``triangulated``, ``number_format``, ``texcoords``,
        ``face_texcoords``, ``file_normals``, ``face_file_normals``, ``header_lines`` (the
        leading comment lines, ``#`` included, as text), and ``texcoord_format``
        (``normal_format``) when there are texture coordinates (normals).

    Raises
    ------
    ParseError
        Binary data, no ``v``/``f`` records, a record with too few or non-numeric values, a
        face with fewer than 3 corners, or an index 0 or out of range (the message names
        the face and its line).
    """
    if b"\0" in data:
        raise ParseError("not a valid OBJ file (binary data in a text format)")
    lines = _Lines(_normalised(data))
    first = lines.byte(0)
    if ((first == _SPACE) | (first == _TAB)).any():  # indented records
        lines = _Lines(re.sub(rb"(?m)^[ \t]+", b"", lines.data))
    rows = {k: lines.of(kw) for k, (kw, *_rest) in _KINDS.items()}
    rows["f"] = lines.of(b"f")
    if not len(rows["v"]) and not len(rows["f"]):
        raise ParseError("not a valid OBJ file (no 'v' or 'f' records)")
    counts, corners = _face_corners(lines, rows["f"])
    values, formats = {}, {}
    for kind, flat in zip(_KINDS, corners):  # vt, vn records no face refers to are not parsed
        values[kind], formats[kind] = _numbers(lines, rows[kind] if flat is not None else rows[kind][:0], kind)
    if len(counts) and counts.min() < 3:
        k = int(np.argmax(counts < 3))
        raise ParseError(f"face {k} (line {rows['f'][k] + 1}) has {counts[k]} corners; a face needs at least 3")
    tri, split = fan_corners(counts)
    out = {"triangulated": split, "number_format": formats["v"], "header_lines": _header(lines)}
    for kind, name, flat in zip(_KINDS, ("vertices", "texcoords", "file_normals"), corners):
        face_name = {"vertices": "faces"}.get(name, "face_" + name)
        idx = None
        if flat is not None and (kind == "v" or len(values[kind])):  # vt/vn indices without records: ignored
            idx = _resolve(flat, counts, rows["f"], rows[kind], len(values[kind]), kind)[tri]
        if kind == "v" or (idx is not None and (idx >= 0).any()):
            out[name], out[face_name] = values[kind], idx
            if kind != "v":
                out[{"vt": "texcoord_format", "vn": "normal_format"}[kind]] = formats[kind]
        else:
            out[name], out[face_name] = None, None
    return out


_HASH = 35
_PRIMITIVE_LINE = ("#sphere", "#cylinder", "#plane")


def _header(lines: _Lines) -> tuple:
    """The comment lines before the first record (blank lines skipped), decoded as UTF-8."""
    first = lines.byte(0)
    lead = (first == _HASH) | (first == _NL)
    end = int(np.argmin(lead)) if not lead.all() else len(lead)
    idx = np.flatnonzero(first[:end] == _HASH)
    text = (
        lines.data[s:e].decode("utf-8", errors="replace")
        for s, e in zip(lines.starts[idx].tolist(), lines.ends[idx].tolist())
    )
    return tuple(t for t in text if not t.startswith(_PRIMITIVE_LINE))


def _normalised(data: bytes) -> bytes:
    r"""Line continuations joined and every line break made ``\n`` (as ``str.splitlines``
    on latin-1 text); ends with ``\n``. Copies only what it changes."""
    if b"\\" in data:
        data = re.sub(rb"\\\r?\n", b" ", data)
    if any(c in data for c in (b"\r", b"\x0b", b"\x0c", b"\x1c", b"\x1d", b"\x1e", b"\x85")):
        data = re.sub(rb"\r\n|[\r\x0b\x0c\x1c-\x1e\x85]", b"\n", data)
    return data if data.endswith(b"\n") else data + b"\n"


class _Lines:
    r"""The ``\n``-terminated lines of ``data``: start and end (the ``\n``) of each."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.buf = np.frombuffer(data, np.uint8)
        self.ends = np.flatnonzero(self.buf == _NL)
        self.starts = np.concatenate([[0], self.ends[:-1] + 1])
        self._byte: dict[int, np.ndarray] = {}

    def byte(self, k: int) -> np.ndarray:
        r"""Byte ``k`` of every line; past a line's ``\n`` it is from the next line, so look
        at byte ``k`` only where bytes ``0..k-1`` are not ``\n``."""
        if k not in self._byte:
            self._byte[k] = self.buf[np.minimum(self.starts + k, len(self.buf) - 1)]
        return self._byte[k]

    def of(self, keyword: bytes) -> np.ndarray:
        """Indices (0-based line numbers) of the lines that are ``keyword`` records."""
        hit = np.ones(len(self.starts), bool)
        for k, c in enumerate(keyword):
            hit &= self.byte(k) == c
        blank = self.byte(len(keyword))
        return np.flatnonzero(hit & ((blank == _SPACE) | (blank == _TAB)))

    def block(self, idx: np.ndarray, keyword_length: int) -> tuple[np.ndarray, np.ndarray]:
        """The lines ``idx`` one after another, keywords blanked: (bytes (b,) uint8, line starts)."""
        breaks = np.flatnonzero(np.diff(idx) != 1) + 1
        first, last = idx[np.r_[0, breaks]], idx[np.r_[breaks - 1, len(idx) - 1]]
        runs = [self.buf[s : e + 1] for s, e in zip(self.starts[first].tolist(), self.ends[last].tolist())]
        arr = runs[0].copy() if len(runs) == 1 else np.concatenate(runs)
        length = self.ends[idx] - self.starts[idx] + 1
        at = np.cumsum(length) - length
        for k in range(keyword_length):
            arr[at + k] = _SPACE
        return arr, at

    def tokens(self, idx: np.ndarray) -> list[list[str]]:
        """The whitespace-separated tokens (str, as latin-1) after the keyword of lines ``idx``."""
        return [
            self.data[s:e].decode("latin-1").split()[1:]
            for s, e in zip(self.starts[idx].tolist(), self.ends[idx].tolist())
        ]


class _Tokens:
    r"""Where the tokens of a block (from :meth:`_Lines.block`) start, and how many each line has.

    Bytes up to 32 separate tokens; the block starts and ends with one (a blanked keyword,
    the final ``\n``). Control bytes other than space, tab and ``\n`` make :func:`_parse`
    fail, so the line-by-line path decides about them.
    """

    def __init__(self, arr: np.ndarray, at: np.ndarray) -> None:
        self.starts = np.flatnonzero(np.diff((arr <= _SPACE).view(np.int8)) == -1) + 1
        n, k = len(at), len(self.starts) // max(len(at), 1)
        if k and k * n == len(self.starts):  # as many on every line? (the usual case: no search)
            first = self.starts.reshape(n, k)
            if (first[:, 0] >= at).all() and (first[:-1, -1] < at[1:]).all():
                self.counts = np.full(n, k, np.int64)
                return
        self.counts = np.diff(np.searchsorted(self.starts, np.append(at, len(arr))))


def _parse(arr: np.ndarray, dtype):
    """All whitespace-separated numbers in ``arr`` (uint8), or None if any token is not one."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)
            # numpy's stubs take only str or bytes; the uint8 array's buffer is what is parsed
            return np.fromstring(arr, dtype=dtype, sep=" ")  # type: ignore[call-overload]
    except (ValueError, DeprecationWarning):
        return None


def _numbers(lines: _Lines, idx: np.ndarray, kind: str) -> tuple[np.ndarray, str]:
    """The values of ``kind`` records on lines ``idx``, ``(n, k)`` float64, and their number format."""
    keyword, need, keep, _ = _KINDS[kind]
    if not len(idx):
        return _numbers_by_line(lines, idx, kind)
    arr, at = lines.block(idx, len(keyword))
    counts = _Tokens(arr, at).counts
    flat = _parse(arr, np.float64) if counts.min() >= need else None
    if flat is None or len(flat) != counts.sum():
        return _numbers_by_line(lines, idx, kind)
    width = min(int(counts.max()), keep)
    first = np.cumsum(counts) - counts
    if (counts == width).all():
        out = flat.reshape(-1, width)
    else:
        out = np.zeros((len(idx), width))
        for j in range(width):
            has = counts > j
            out[has, j] = flat[first[has] + j]
    sample = [t for r in lines.tokens(idx[:FORMAT_SAMPLE]) for t in r[:width]]
    return out, detect_number_format(sample)


def _numbers_by_line(lines: _Lines, idx: np.ndarray, kind: str) -> tuple[np.ndarray, str]:
    """:func:`_numbers` one line at a time; the first bad record is named in the error."""
    _, need, keep, what = _KINDS[kind]
    if not len(idx):
        return np.zeros((0, keep)), "%.9g"
    rows = lines.tokens(idx)
    width = min(max(len(r) for r in rows), keep)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        try:
            if len(r) < need:
                raise ValueError
            vals = [float(t) for t in r[:width]]
        except ValueError:
            got = " ".join(r[:4])
            raise ParseError(f"line {idx[i] + 1}: expected {what}, got {got!r}") from None
        out[i, : len(vals)] = vals
    return out, detect_number_format([t for r in rows[:FORMAT_SAMPLE] for t in r[:width]])


def _face_corners(lines: _Lines, idx: np.ndarray):
    """Corners per face (p,) and the file's v, vt, vn index of every corner (None: no corner has one).

    Fast path when every corner has the same shape: one of ``v``, ``v/vt``, ``v/vt/vn``, ``v//vn``.
    """
    if not len(idx):
        return np.zeros(0, np.int64), (np.zeros(0, np.int64), None, None)
    arr, at = lines.block(idx, 1)
    tokens = _Tokens(arr, at)
    starts, counts = tokens.starts, tokens.counts
    slash = np.flatnonzero(arr == _SLASH)
    s = len(slash) // max(len(starts), 1)
    if s * len(starts) == len(slash) and s <= 2:
        # slashes s at a time, each group inside its token, neither first nor last in it
        ok, empty = True, False
        if s:
            by = slash.reshape(-1, s)
            ok = bool(
                (
                    (by[:, 0] > starts) & (by[:, -1] < np.append(starts[1:], len(arr))) & (arr[by[:, -1] + 1] > _SPACE)
                ).all()
            )
            empty = s == 2 and ok and bool(by[0, 1] == by[0, 0] + 1)  # v//vn
            ok = ok and (s < 2 or bool(((by[:, 1] == by[:, 0] + 1) == empty).all()))
        if ok:
            arr[slash] = _SPACE
            flat = _parse(arr, np.int64)
            fields = s + 1 - empty
            if (
                flat is not None and len(flat) == fields * len(starts) and not ((flat <= -_BIG) | (flat >= _BIG)).any()
            ):  # fromstring saturates what overflows int64
                cols = flat.reshape(-1, fields)
                v, t, n = cols[:, 0], (cols[:, 1] if s and not empty else None), (cols[:, -1] if s == 2 else None)
                return counts, (v, t, n)
    return _face_corners_by_line(lines, idx)


def _face_corners_by_line(lines: _Lines, idx: np.ndarray):
    """:func:`_face_corners` one corner at a time; mixed corner shapes, named errors."""
    rows = lines.tokens(idx)
    counts = np.array([len(r) for r in rows], np.int64)
    cols: list[list[int]] = [[], [], []]
    for i, r in enumerate(rows):
        try:
            for tok in r:
                parts = tok.split("/")
                if len(parts) > 3:
                    raise ValueError
                cols[0].append(int(parts[0]))
                for j in (1, 2):
                    cols[j].append(int(parts[j]) if len(parts) > j and parts[j] else _ABSENT)
        except ValueError:
            text = lines.data[lines.starts[idx[i]] : lines.ends[idx[i]]].decode("latin-1")
            raise ParseError(f"line {idx[i] + 1}: face indices must be integers, got {text[:60]!r}") from None
        big = next((v for c in cols for v in c[len(c) - len(r) :] if v != _ABSENT and abs(v) >= _BIG), None)
        if big is not None:
            raise ParseError(f"line {idx[i] + 1}: face index {big} is out of range of any file")
    out = [np.array(c, np.int64) for c in cols]
    return counts, tuple(c if j == 0 or (c != _ABSENT).any() else None for j, c in enumerate(out))


_NAMES = {
    "v": ("index", "vertex", "vertices"),
    "vt": ("texture coordinate index", "texture coordinate", "texture coordinates"),
    "vn": ("normal index", "normal", "normals"),
}


def _resolve(flat, counts, face_lines, record_lines, total: int, kind: str) -> np.ndarray:
    """0-based indices (-1 where absent) from the file's 1-based or relative ``flat`` indices."""
    index_name, one, many = _NAMES[kind]
    if len(flat) and flat.min() > 0 and flat.max() <= total:  # the usual case, all 1-based and in range
        return flat - 1
    present = flat != _ABSENT

    def face(t):
        k = int(np.searchsorted(np.cumsum(counts), t, side="right"))
        return f"face {k} (line {face_lines[k] + 1})"

    if (flat == 0).any():
        raise ParseError(f"{face(int(np.argmax(flat == 0)))} has {index_name} 0; OBJ indices start at 1")
    raw = flat
    if (flat[present] < 0).any():  # relative to the records read so far
        seen = np.repeat(np.searchsorted(record_lines, face_lines), counts)
        flat = np.where(present & (flat < 0), seen + flat + 1, flat)
    out = present & ((flat < 1) | (flat > total))
    if out.any():
        t = int(np.argmax(out))
        if raw[t] < 0:
            raise ParseError(f"{face(t)} refers to {one} {raw[t]}, but only {seen[t]} {many} come before it")
        raise ParseError(f"{face(t)} refers to {one} {raw[t]}, but the file has {total} {many} (indices start at 1)")
    return np.where(present, flat - 1, -1)


__all__ = ["read_obj"]

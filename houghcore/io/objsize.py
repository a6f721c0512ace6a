"""The exact size of the simplified OBJ for any set of removed faces, without writing it.

The engine ranks every candidate by the bytes it saves on the file
:func:`houghcore.io.export.simplified_obj_text` would write. Building that text for each
candidate costs a full OBJ write; this module counts the same bytes from line lengths:

- a ``v``, ``vt`` or ``vn`` line keeps its length whatever is removed (its numbers do not
  change), so it is measured once;
- an ``f`` line's length depends on the 1-based indices after compaction (removing vertices
  renumbers the rest), so it is counted from the digits of the new indices;
- each primitive adds its comment line and its ``#loop`` records (:mod:`houghcore.model.loops`):
  their frame is the primitive's own, each token is the digits of a vertex's new index; a
  loop's vertices stay ``v`` lines even when no kept face uses them (they count as used in
  the compaction); a file with primitives ends with ``#end`` and, when made within a budget,
  holds its ``#budget`` record (:mod:`houghcore.model.budget`).

:func:`ObjSizer.size` equals ``len(simplified_obj_text(mesh, simplify(mesh, primitives, budget=b)))``
of ``ObjSizer(mesh, budget=b)`` exactly, header lines aside (a test checks it on meshes with and
without ``vt``/``vn``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore._kernel_args import readonly
from houghcore.model.loops import END_RECORD, loop_frame_bytes, primitive_line, primitive_loops
from houghcore.typed import Bool, Int

_POW10 = 10 ** np.arange(1, 19, dtype=np.int64)


def _digits(x: Int) -> Int:
    """Decimal digits of positive integers."""
    return np.searchsorted(_POW10, x, side="right") + 1


def _record_bytes(values, number_format: str, keyword: str) -> Int:
    """Byte length (newline included) of each ``keyword x y ...`` line."""
    if values is None or not len(values):
        return np.zeros(0, np.int64)
    from houghcore.io.objtext import number_records

    text = number_records(keyword, np.asarray(values, np.float64), number_format).encode("utf-8")
    lines = text.split(b"\n")[:-1]
    return np.fromiter((len(s) + 1 for s in lines), np.int64, len(lines))


def _compacted_index(index: Int, keep_rows: Bool, n: int) -> tuple[Int, Bool]:
    """New 1-based indices of the corners of the kept faces and which rows stay used."""
    sub = index[keep_rows]
    used = np.zeros(n + 1, bool)
    used[sub[sub >= 0]] = True
    used = used[:n]
    rank = np.cumsum(used) - 1
    new = np.where(sub >= 0, rank[np.maximum(sub, 0)] + 1, 0)
    return new, used


def _size_kernel_py(faces, keep, ids, mark_ids, vbytes, pow10):
    n = vbytes.shape[0]
    used = np.zeros(n, np.bool_)
    kept = 0
    for i in range(faces.shape[0]):
        if keep[i]:
            kept += 1
            for k in range(3):
                used[faces[i, k]] = True
    if mark_ids:
        for j in range(ids.shape[0]):
            used[ids[j]] = True
    rank = np.empty(n, np.int64)
    r = 0
    total = 0
    for v in range(n):
        if used[v]:
            r += 1
            total += vbytes[v]
        rank[v] = r
    for j in range(ids.shape[0]):
        x = max(rank[ids[j]], 1)
        d = 1
        while d <= pow10.shape[0] and x >= pow10[d - 1]:
            d += 1
        total += d
    for i in range(faces.shape[0]):
        if keep[i]:
            for k in range(3):
                x = max(rank[faces[i, k]], 1)
                d = 1
                while d <= pow10.shape[0] and x >= pow10[d - 1]:
                    d += 1
                total += d
    return total + 5 * kept


_KERNELS: dict = {}


def _size_plain(faces, keep, ids, mark_ids: bool, vbytes) -> int:
    """:meth:`ObjSizer.size`'s count of the v and f lines and loop tokens of a mesh without
    ``vt``/``vn``, in one compiled pass (integer counts: exactly the numpy expressions')."""
    kernel = _KERNELS.get("size")
    if kernel is None:  # compiled on first use: numba is not
        from numba import njit  # imported with the module (houghcore --help)

        kernel = _KERNELS["size"] = njit(cache=True)(_size_kernel_py)
    return int(kernel(readonly(faces, np.int64), keep, ids, bool(mark_ids), vbytes, _POW10))


def working_parts(mesh):
    """The vertices and faces the engine works on: the mesh's own, or a triangle soup welded
    by position (:attr:`houghcore.io.load.Mesh.soup_weld`), as the simplified OBJ is written
    (:func:`houghcore.io.export.output_parts`). Faces keep their order and count."""
    weld = getattr(mesh, "soup_weld", None)
    if weld is None:
        return np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    index, welded = weld
    return np.asarray(welded, np.float64), np.asarray(index, np.int64)[np.asarray(mesh.faces, np.int64)]


@dataclass(frozen=True)
class Written:
    """What the primitives taken so far add to the file: the bytes of their lines and loop
    frames, the working vertices of their loop tokens (in order) and how many there are."""

    bytes: int = 0
    loop_vertices: Int = field(default_factory=lambda: np.zeros(0, np.int64))
    count: int = 0

    def plus(self, own: int, loop_vertices) -> Written:
        """With one more primitive of ``own`` bytes and these loop tokens."""
        ids = np.concatenate([self.loop_vertices, np.asarray(loop_vertices, np.int64)])
        return Written(self.bytes + int(own), ids, self.count + 1)


#: Primitives whose loops a sizer remembers (candidates are sized again and again).
_CACHE = 256


class ObjSizer:
    """Exact byte size of the simplified OBJ of ``mesh`` for a set of removed faces.

    Parameters
    ----------
    mesh : houghcore.io.load.Mesh
        Written in its own number formats, with its texture coordinates and file normals; a
        triangle soup welded (:func:`working_parts`).
    budget : float, optional
        The budget (a fraction of the diagonal) the file records when it holds primitives
        (:func:`houghcore.pipeline.simplify`'s ``budget``); None: no record.
    rule : str
        The rule the record names (:func:`houghcore.parameters.rule_of`).
    """

    def __init__(self, mesh, *, budget: float | None = None, rule: str = "hausdorff") -> None:
        from houghcore.model.budget import Budget

        fmt = mesh.number_format or "%.6f"
        self.number_format = fmt
        #: The bytes a file with primitives adds: ``#end`` and the ``#budget`` record.
        self.closing = len(END_RECORD) + (
            0 if budget is None else len(Budget.of(budget, mesh.diagonal, rule).record().encode("utf-8")) + 1
        )
        vertices, self.faces = working_parts(mesh)
        self.vertices = vertices
        self.n_vertices = len(vertices)
        self._loops: dict = {}
        self.vbytes = _record_bytes(vertices, fmt, "v")
        self.ft = None if mesh.face_texcoords is None else np.asarray(mesh.face_texcoords, np.int64)
        self.fn = None if mesh.face_file_normals is None else np.asarray(mesh.face_file_normals, np.int64)
        self.tbytes = None if self.ft is None else _record_bytes(mesh.texcoords, mesh.texcoord_format or fmt, "vt")
        self.nbytes = None if self.fn is None else _record_bytes(mesh.file_normals, mesh.normal_format or fmt, "vn")

    def loops(self, primitive) -> list:
        """The primitive's boundary loops on the working vertices (:func:`houghcore.model.loops.primitive_loops`)."""
        hit = self._loops.get(id(primitive))
        if hit is not None and hit[0] is primitive:
            return hit[1]
        if len(self._loops) >= _CACHE:
            self._loops.clear()
        loops = primitive_loops(primitive, self.vertices, self.faces)
        self._loops[id(primitive)] = (primitive, loops)
        return loops

    def loop_vertices(self, primitive) -> Int:
        """The working vertices of the primitive's loop tokens, in file order."""
        loops = self.loops(primitive)
        return np.concatenate(loops) if loops else np.zeros(0, np.int64)

    def primitive_bytes(self, primitive) -> int:
        """Its comment line and newline and the frames of its ``#loop`` records (their
        tokens depend on what else is removed: :meth:`size` counts them)."""
        return (
            len(primitive_line(primitive, self.number_format).encode("utf-8"))
            + 1
            + loop_frame_bytes(self.loops(primitive))
        )

    def size(self, removed: Bool, primitives=(), *, extra: int = 0, written: Written | None = None) -> int:
        """Bytes of the simplified OBJ with the faces ``removed`` (a (m,) mask) replaced by
        ``primitives`` and the primitives ``written`` (counted already: their lines and loop
        frames; their loop tokens are counted here), plus ``extra`` bytes; header lines are
        not counted (the same on every candidate)."""
        keep = ~np.asarray(removed, bool)
        if self.ft is None and self.fn is None:  # one compiled pass (a CAD part, an STL)
            runs = [written.loop_vertices] if written is not None else []
            runs += [self.loop_vertices(p) for p in primitives]
            ids = np.ascontiguousarray(np.concatenate(runs) if runs else np.zeros(0, np.int64), np.int64)
            total = 0
            mark = bool(primitives or (written is not None and written.count))
            if mark:
                total += self.closing + (written.bytes if written is not None else 0)
            total += _size_plain(self.faces, keep, ids, mark, self.vbytes)
            return total + extra + sum(self.primitive_bytes(p) for p in primitives)
        f = self.faces[keep]
        used_v = np.zeros(self.n_vertices, bool)
        used_v[f.reshape(-1)] = True
        tokens = [written.loop_vertices] if written is not None else []
        tokens += [self.loop_vertices(p) for p in primitives]
        ids = np.concatenate(tokens) if tokens else np.zeros(0, np.int64)
        total = 0
        if primitives or (written is not None and written.count):
            total += self.closing + (written.bytes if written is not None else 0)
            used_v[ids] = True  # a loop's vertices stay v lines
        rank = np.cumsum(used_v)
        total += int(self.vbytes[used_v].sum()) + int(_digits(np.maximum(rank[ids], 1)).sum())
        corner = _digits(np.maximum(rank[f], 1))  # every corner has a vertex
        has_t = np.zeros(f.shape, bool)
        if self.ft is not None:
            assert self.tbytes is not None  # set with ft
            nt, used_t = _compacted_index(self.ft, keep, len(self.tbytes))
            has_t = nt > 0
            total += int(self.tbytes[used_t].sum())
            corner = corner + np.where(has_t, 1 + _digits(np.maximum(nt, 1)), 0)
        if self.fn is not None:
            assert self.nbytes is not None  # set with fn
            nn, used_n = _compacted_index(self.fn, keep, len(self.nbytes))
            has_n = nn > 0
            total += int(self.nbytes[used_n].sum())
            corner = corner + np.where(has_n, 2 - has_t + _digits(np.maximum(nn, 1)), 0)
        total += int(corner.sum()) + 5 * len(f)  # "f", three spaces, newline
        return total + extra + sum(self.primitive_bytes(p) for p in primitives)


__all__ = ["ObjSizer", "Written", "working_parts"]

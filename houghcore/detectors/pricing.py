"""What a primitive saves in the hybrid (``rest="decimate"``): bytes against the decimated
cost of its region, not against its full triangles.

Notes
-----
*The decimated cost of a region* is estimated once per run from one locked decimation of the
whole working mesh within the budget (:func:`houghcore.model.hybrid.decimate_to_tolerance`:
the very decimation the written file is checked against, made once for both): each decimated
triangle's bytes
(the decimated OBJ's size over its faces: its ``f`` line and its share of ``v`` lines) are
shared among the input faces whose centroid it is nearest to. A region's cost is the sum
over its faces, so a flat or gently curved region, which decimation covers with a few large
triangles, is worth little, and a finely curved one more.

*What a primitive costs in the hybrid*: its line and loop frames (exact,
:meth:`houghcore.io.objsize.ObjSizer.primitive_bytes`), one token per vertex of its compact
loops (a space and the digits of the decimated model's vertex count; each loop simplified
alone, :func:`houghcore.model.compact.compact_alone`, as the file will write it), and for
each such vertex no primitive taken before has written, less as many as the decimation keeps
of the whole loops anyway (a sharp rim or corner: the input vertices nearest to the
decimation's), its ``v`` line and, when a face still
in the mesh touches it, one ``f`` line of the rest (a locked border vertex keeps at least one
triangle of the rest: the decimation cannot collapse across it).
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Bool


class RestPrice:
    """The hybrid's pricing of candidates on one mesh (see the module notes).

    Parameters
    ----------
    vertices, faces : (n, 3) float64, (m, 3) int64
        The working mesh (:func:`houghcore.io.objsize.working_parts`).
    tolerance : float
        The budget in mesh units.
    vbytes : (n,) int64
        Bytes of each vertex's ``v`` line (:class:`houghcore.io.objsize.ObjSizer`).
    number_format : str
    """

    def __init__(self, vertices, faces, tolerance: float, vbytes, number_format: str) -> None:
        from houghcore.closest import point_to_mesh_distance
        from houghcore.io.objtext import obj_text
        from houghcore.model.hybrid import LOOP_SHARE, decimate_to_tolerance

        v = np.asarray(vertices, np.float64)
        f = np.asarray(faces, np.int64)
        dv, df, _ = decimate_to_tolerance(v, f, tolerance)
        text = obj_text(dv, df, number_format=number_format)
        per_face = len(text.encode("utf-8")) / max(len(df), 1)
        _, near = point_to_mesh_distance(v[f].mean(axis=1), dv, df, return_faces=True)
        share = np.bincount(near, minlength=len(df))
        #: Decimated bytes each input face stands for.
        self.face_bytes = per_face / share[near]
        f_lines = text[text.find("\nf ") + 1 :] if "\nf " in text else ""
        #: Bytes of one ``f`` line of the decimated model.
        self.f_line = len(f_lines.encode("utf-8")) / max(len(df), 1)
        #: Bytes of one loop token: a space and the digits of the decimated vertex count.
        self.token = 1 + len(str(max(len(dv), 1)))
        from scipy.spatial import cKDTree

        #: Input vertices the decimation keeps (the nearest to each of its vertices): free to lock.
        self.survives = np.zeros(len(v), bool)
        self.survives[cKDTree(v).query(dv)[1]] = True
        self.vbytes = np.asarray(vbytes, np.int64)
        self.vertices = v
        #: How far a compact loop's chords may stray (:data:`houghcore.model.hybrid.LOOP_SHARE`).
        self.loop_tolerance = LOOP_SHARE * float(tolerance)
        self.decimated_faces = len(df)
        order = np.argsort(f.reshape(-1), kind="stable")  # vertex -> its faces (CSR)
        self._vf = order // 3
        self._start = np.searchsorted(f.reshape(-1)[order], np.arange(len(v) + 1))
        self._compact: dict = {}  # a loop's vertex ids -> its compact ids (a candidate is decided again and again)

    def compact(self, loops) -> np.ndarray:
        """The loop tokens of ``loops`` (working vertices) once compact, in order."""
        from houghcore.model.compact import compact_alone

        out = []
        for lp in loops:
            key = np.asarray(lp, np.int64).tobytes()
            hit = self._compact.get(key)
            if hit is None:
                hit = self._compact[key] = compact_alone(lp, self.vertices, self.loop_tolerance)
            out.append(hit)
        return np.concatenate(out) if out else np.zeros(0, np.int64)

    def saving(self, region, gone: Bool, written, own: int, ids, whole=None) -> int:
        """Bytes the hybrid saves by taking the primitive of ``region`` (input faces) with
        compact loop tokens ``ids`` (working vertices, :meth:`compact`) and ``own`` bytes of line
        and frames, when the faces ``gone`` are taken (its own included) and ``written`` (a
        :class:`houghcore.io.objsize.Written`) holds the primitives taken before. ``whole``: the
        loops' tokens before compaction (default ``ids``); as many of the compact vertices are
        free as the decimation keeps of the whole loops' (a sharp rim: the decimation keeps
        about as many of its vertices as its chords need)."""
        ids = np.asarray(ids, np.int64)
        whole = ids if whole is None else np.asarray(whole, np.int64)
        new = np.setdiff1d(ids, written.loop_vertices)
        kept = int(np.count_nonzero(self.survives[np.setdiff1d(whole, written.loop_vertices)]))
        pay = max(0, len(new) - kept)
        share = pay / len(new) if len(new) else 0.0
        touched = 0
        if len(new):
            lo, hi = self._start[new], self._start[new + 1]
            counts = hi - lo
            faces = self._vf[np.repeat(lo - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())]
            left = (~np.asarray(gone, bool)[faces]).astype(np.int64)
            touched = int(np.count_nonzero(np.add.reduceat(left, np.cumsum(counts) - counts)[counts > 0]))
        cost = own + self.token * len(ids) + share * (int(self.vbytes[new].sum()) + self.f_line * touched)
        return int(np.floor(self._worth(region) - cost))

    def most(self, region, own: int) -> float:
        """An upper bound of :meth:`saving` for the faces of ``region`` or any of them, with at
        least ``own`` bytes of line and frames, whatever else is taken: the decimated bytes of
        ``region`` less ``own`` (every face's bytes are positive, and every other cost is not
        negative), a hair above it for the rounding of the sums."""
        worth = self._worth(region)
        return worth + 1e-9 * (1.0 + worth) - own

    def _worth(self, region) -> float:
        """The decimated bytes the input faces ``region`` stand for."""
        return float(self.face_bytes[np.asarray(region, np.int64)].sum())


__all__ = ["RestPrice"]

"""Substitution: remove the faces primitives replace, drop unused vertices, keep the order."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from houghcore.model.budget import Budget
from houghcore.typed import Faces, Float, Int, Points

if TYPE_CHECKING:
    from houghcore.model.hybrid import Choice


@dataclass(frozen=True)
class Simplified:
    """The simplified model: the remaining mesh plus the primitives.

    Parameters
    ----------
    vertices : (n', 3) float64
        The vertices some kept face uses, in input order.
    faces : (m', 3) int64
        The kept faces, in input order, indexing ``vertices``.
    kept_faces : (m',) int64
        Input index of each kept face.
    kept_vertices : (n',) int64
        Input index of each kept vertex.
    primitives : tuple
    texcoords : (t', k) float64 or None
        The texture coordinates some kept face corner uses, in input order.
    face_texcoords : (m', 3) int64 or None
        Index into ``texcoords`` of each kept corner, ``-1`` for none.
    file_normals : (q', 3) float64 or None
    face_file_normals : (m', 3) int64 or None
        The same for the normals read from the file.
    budget : houghcore.model.budget.Budget or None
        The error budget the primitives were taken within, recorded in the simplified OBJ
        (:func:`houghcore.pipeline.simplify`); None: primitives chosen by hand, no record.
    rest : {"keep", "decimate"}
        ``"keep"``: ``faces`` are the input's faces no primitive takes (the paper's model);
        ``"decimate"``: they are those faces decimated within the budget, on new vertices in
        the working (welded) coordinates, and no input face is kept as it was
        (:func:`houghcore.model.hybrid.decimate_rest`).
    choice : houghcore.model.hybrid.Choice or None
        ``rest="decimate"``: the hybrid measured against plain decimation, and which of them
        this model is (:func:`houghcore.model.hybrid.decimate_rest`); None otherwise.
    loops : tuple or None
        ``rest="decimate"``: each primitive's compact loops on the working vertices, which the
        decimated rest's border follows (:func:`houghcore.model.hybrid.decimate_rest`); None:
        the loops as the regions' boundaries give them.
    """

    vertices: Points
    faces: Faces
    kept_faces: Int
    kept_vertices: Int
    primitives: tuple = field(default_factory=tuple)
    texcoords: Float | None = None
    face_texcoords: Faces | None = None
    file_normals: Points | None = None
    face_file_normals: Faces | None = None
    budget: Budget | None = None
    rest: str = "keep"
    choice: Choice | None = None
    loops: tuple | None = None


def substitute(
    vertices: Points,
    faces: Faces,
    primitives=(),
    *,
    texcoords=None,
    face_texcoords=None,
    file_normals=None,
    face_file_normals=None,
) -> Simplified:
    """Remove every face a primitive replaces; vertices no remaining face uses go too.

    Everything else keeps its relative order, so the output is a sub-sequence of the input.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    primitives : sequence of Sphere
        Each with ``faces``, the input faces it replaces.
    texcoords, face_texcoords : (t, k) float and (m, 3) int, optional
        Per-corner texture coordinates (``-1``: none), as on :class:`houghcore.io.load.Mesh`;
        kept for the kept faces and compacted like the vertices.
    file_normals, face_file_normals : (q, 3) float and (m, 3) int, optional
        The same for normals read from the file.

    Raises
    ------
    ValueError
        A primitive refers to a face that does not exist, or a corner attribute is given
        without its indices (or the other way round), has the wrong shape or is out of range.
    """
    v = np.asarray(vertices)
    f = np.asarray(faces, dtype=np.int64)
    remove = np.zeros(len(f), bool)
    for p in primitives:
        idx = np.asarray(p.faces, dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(f)):
            raise ValueError(f"a {p.kind} refers to face {int(idx.max())}, the mesh has {len(f)}")
        remove[idx] = True
    kept_faces = np.flatnonzero(~remove)
    kept_vertices, kf = _compacted(len(v), f[kept_faces])
    corners = {}
    for name, values, index in (
        ("texcoords", texcoords, face_texcoords),
        ("file_normals", file_normals, face_file_normals),
    ):
        if values is None and index is None:
            continue
        if values is None or index is None:
            raise ValueError(f"{name} and face_{name} must be given together")
        values, index = np.asarray(values), np.asarray(index, dtype=np.int64)
        if index.shape != f.shape:
            raise ValueError(f"face_{name} must have the shape of faces {f.shape}, got {index.shape}")
        if index.size and (index.min() < -1 or index.max() >= len(values)):
            raise ValueError(f"face_{name} must lie in -1..{len(values) - 1}")
        kept, corners["face_" + name] = _compacted(len(values), index[kept_faces])
        corners[name] = values[kept]
    return Simplified(
        v[kept_vertices],
        kf,
        kept_faces,
        kept_vertices,
        tuple(primitives),
        texcoords=corners.get("texcoords"),
        face_texcoords=corners.get("face_texcoords"),
        file_normals=corners.get("file_normals"),
        face_file_normals=corners.get("face_file_normals"),
    )


def _compacted(n: int, index: np.ndarray) -> tuple[Int, np.ndarray]:
    """The rows of ``n`` that ``index`` uses (in order) and ``index`` renumbered to them; -1 stays."""
    used = np.zeros(n, bool)
    used[index[index >= 0]] = True
    kept = np.flatnonzero(used)
    remap = np.full(n + 1, -1, np.int64)  # remap[-1] == -1 keeps "none"
    remap[kept] = np.arange(len(kept))
    return kept, remap[index]

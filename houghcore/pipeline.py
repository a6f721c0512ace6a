"""The steps both the CLI and the viewer run around the engine: votes, face references,
substitution and Table I counts.

The detection itself, the one loop from votes to accepted primitives, is
:func:`houghcore.detectors.engine.run` (and :func:`houghcore.detectors.engine.start` / ``accept`` step by
step, as the viewer does); what decides it is :mod:`houghcore.parameters`, below the engine.
This module holds the plain steps above it that the viewer, the CLI and the API share.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houghcore.assess.metrics import Counts, TableRow
from houghcore.io.load import Mesh, count_edges
from houghcore.model.substitute import Simplified, substitute
from houghcore.vote.dense import vote
from houghcore.vote.grid import VoxelGrid
from houghcore.vote.normals import FaceFrames


def accumulate(frames: FaceFrames, grid: VoxelGrid, *, active=None, area_weighted: bool = False) -> np.ndarray:
    """Votes of the faces' normal lines; zero-area and inactive faces do not vote."""
    mask = frames.valid if active is None else (frames.valid & np.asarray(active, bool))
    weights = frames.areas if area_weighted else None
    return vote(frames.centroids, frames.normals, grid, weights=weights, mask=mask)


def face_references(frames: FaceFrames, grid: VoxelGrid, cell, *, active=None, pad: float = 0.0) -> np.ndarray:
    """The paper's face references of a cube: the voting faces whose normal line passes
    through cube ``cell`` (grown by ``pad`` cubes on every side)."""
    from houghcore.vote.dense import lines_through_cell

    mask = frames.valid if active is None else (frames.valid & np.asarray(active, bool))
    return lines_through_cell(frames.centroids, frames.normals, grid, cell, mask=mask, pad=pad)


def simplify(
    mesh: Mesh, primitives, *, rest: str = "keep", budget: float | None = None, rule: str = "hausdorff"
) -> Simplified:
    """The mesh with the primitives' faces removed, its texture coordinates and file normals
    carried along (see :func:`houghcore.model.substitute.substitute`).

    ``budget`` is the error budget (a fraction of the diagonal, ``EngineResult.budget``) the
    primitives were taken within: the simplified OBJ records it (:mod:`houghcore.model.budget`)
    and ``decode`` checks the file against it. None (primitives chosen by hand): no record.
    ``rule`` is what the record says was held within it (``EngineResult.rule``,
    :func:`houghcore.parameters.rule_of`: ``vertices`` for a ``coverage`` run).
    With ``rest="decimate"`` the faces left are decimated within ``budget`` (default
    :data:`houghcore.parameters.DEFAULT_MAX_ERROR`), the primitives' loops locked
    (:func:`houghcore.model.hybrid.decimate_rest`), and the model is plain decimation where
    that is no larger and no less accurate (``Simplified.choice`` says which).
    """
    from houghcore.model.budget import Budget
    from houghcore.parameters import check_rest

    if check_rest(rest) == "decimate":
        from houghcore.assess.against import against_decimation
        from houghcore.model.hybrid import decimate_rest
        from houghcore.parameters import DEFAULT_MAX_ERROR

        tolerance = DEFAULT_MAX_ERROR if budget is None else budget
        base = simplify(mesh, primitives, budget=budget, rule=rule)
        hybrid = decimate_rest(mesh, base, tolerance)
        if not hybrid.primitives:
            return hybrid
        return against_decimation(
            mesh, hybrid, tolerance, rebuild=lambda care: decimate_rest(mesh, base, tolerance, care=care)
        )
    simp = substitute(
        mesh.vertices,
        mesh.faces,
        primitives,
        texcoords=mesh.texcoords,
        face_texcoords=mesh.face_texcoords,
        file_normals=mesh.file_normals,
        face_file_normals=mesh.face_file_normals,
    )
    return simp if budget is None else replace(simp, budget=Budget.of(budget, mesh.diagonal, rule))


def table_row(mesh: Mesh, simplified: Simplified, *, name: str | None = None) -> TableRow:
    """Table I counts, like compared with like: the unchanged mesh against the simplified
    model, both as the OBJ :func:`houghcore.io.export.write_simplified` writes.

    Before and after are counted on :func:`houghcore.io.export.output_parts` and sized by
    :func:`houghcore.io.export.simplified_obj_text`, of ``simplify(mesh, [])`` (nothing
    substituted) and of ``simplified``: the same writer, number formats and header lines, so
    no substitution is exactly 0.00 % in every input format. A triangle soup (every STL) is
    counted and written welded by position (:attr:`houghcore.io.load.Mesh.soup_weld`), and
    vertices no face uses are not written. #V counts the ``v`` records written: the kept
    faces' vertices and those only the primitives' ``#loop`` records use. The input file as
    read (its vertex count, its size in bytes) is reported beside, as ``file_vertices`` and
    ``file_bytes``.
    """
    import os

    from houghcore.io.export import output_parts, simplified_obj_text

    def counts(simp: Simplified) -> Counts:
        part = output_parts(mesh, simp)
        text = simplified_obj_text(mesh, simp)
        written = text.count("\nv ") + text.startswith("v ")  # the kept vertices and the loops' own
        return Counts(written, count_edges(part.faces), len(part.faces), len(text.encode("utf-8")))

    before, after = counts(simplify(mesh, ())), counts(simplified)
    label = name or (os.path.splitext(os.path.basename(mesh.path))[0] if mesh.path else "mesh")
    return TableRow(
        label, before, after, len(simplified.primitives), file_vertices=mesh.n_vertices, file_bytes=mesh.file_bytes
    )

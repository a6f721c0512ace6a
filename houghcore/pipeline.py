"""The steps both the CLI and the viewer run around the engine: parameters, grid, votes,
face references, substitution and Table I counts.

The detection itself, the one loop from votes to accepted primitives, is
:func:`houghcore.detectors.engine.run` (and :func:`houghcore.detectors.engine.start` / ``accept`` step by
step, as the viewer does); this module holds the plain steps it and the viewer share.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from houghcore.assess.metrics import Counts, TableRow
from houghcore.detectors.sphere import SphereOptions
from houghcore.io.load import Mesh, count_edges
from houghcore.model.substitute import Simplified, substitute
from houghcore.vote.dense import vote
from houghcore.vote.grid import VoxelGrid
from houghcore.vote.normals import FaceFrames

#: Cubes along the longest bounding-box edge when neither cell size nor resolution is given.
DEFAULT_RESOLUTION = 48


@dataclass(frozen=True)
class Parameters:
    """Everything that decides a detection; recorded in the provenance sidecar.

    Parameters
    ----------
    cell_size : float, optional
        Cube edge ``s`` in mesh units. Takes precedence over ``resolution``.
    resolution : int, optional
        Cubes along the longest bounding-box edge; default :data:`DEFAULT_RESOLUTION`.
    origin, shape : optional
        Explicit grid origin (3,) and shape (3,); default the bounding-box minimum and
        ``ceil(extent / s)``.
    spheres, cylinders, planes : int
        The most primitives of each kind to take; 0 (the default for every kind): as many as
        pay within the budget. The paper's Table I is ``spheres=1``.
    peaks_per_sphere : int
        Peaks fitted per scale each time the spheres are voted.
    min_distance : int
        Non-maximum suppression radius in cubes.
    area_weighted : bool
        Votes weighted by face area instead of 1 per face.
    kinds : tuple of str
        Primitive kinds (:func:`houghcore.detectors.protocol.all_kinds`); default the paper's spheres.
    max_error : float, optional
        The error budget, a fraction of the bounding-box diagonal: no primitive is taken
        whose own Hausdorff error exceeds it, and a primitive takes every connected face
        within it (:mod:`houghcore.detectors.regions`). None: :data:`houghcore.detectors.protocol.DEFAULT_MAX_ERROR`.
    objective : str
        ``"bytes"`` (default, the paper's): a primitive must make the file smaller, the
        largest saving first; ``"coverage"``: every primitive within the budget, the most
        faces first (:data:`houghcore.detectors.protocol.OBJECTIVES`).
    rest : {"keep", "decimate"}
        The faces no primitive takes: ``"keep"`` (default, the paper's) writes them as they
        are; ``"decimate"`` (the hybrid) decimates them within the budget, the loops locked
        (:func:`houghcore.model.hybrid.decimate_rest`), and the engine then takes a primitive
        only where it saves bytes against the decimated cost of its region
        (:mod:`houghcore.detectors.pricing`).
    """

    cell_size: float | None = None
    resolution: int | None = None
    origin: tuple | None = None
    shape: tuple | None = None
    spheres: int = 0
    peaks_per_sphere: int = 6
    min_distance: int = 2
    area_weighted: bool = False
    sphere: SphereOptions = field(default_factory=SphereOptions)
    kinds: tuple = ("sphere",)
    cylinders: int = 0
    planes: int = 0
    max_error: float | None = None
    objective: str = "bytes"
    rest: str = "keep"

    def __post_init__(self) -> None:
        from houghcore.model.hybrid import check_rest

        check_rest(self.rest)

    def as_dict(self) -> dict:
        """JSON-ready, with the budget in force as ``budget`` (a fraction of the diagonal)."""
        from houghcore.detectors.protocol import budget_of

        d = asdict(self)
        d["sphere"] = asdict(self.sphere)
        d["budget"] = budget_of(self)
        return d


def make_grid(bounds, params: Parameters) -> VoxelGrid:
    """The accumulator grid the parameters ask for, over the mesh bounding box ``(2, 3)``."""
    if params.cell_size is not None:
        return VoxelGrid.from_cell_size(bounds, params.cell_size, origin=params.origin, shape=params.shape)
    grid = VoxelGrid.from_resolution(bounds, params.resolution or DEFAULT_RESOLUTION, origin=params.origin)
    if params.shape is not None:
        grid = replace(grid, shape=tuple(params.shape))
    return grid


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


def simplify(mesh: Mesh, primitives, *, rest: str = "keep", budget: float | None = None) -> Simplified:
    """The mesh with the primitives' faces removed, its texture coordinates and file normals
    carried along (see :func:`houghcore.model.substitute.substitute`).

    ``budget`` is the error budget (a fraction of the diagonal, ``EngineResult.budget``) the
    primitives were taken within: the simplified OBJ records it (:mod:`houghcore.model.budget`)
    and ``decode`` checks the file against it. None (primitives chosen by hand): no record.
    With ``rest="decimate"`` the faces left are decimated within ``budget`` (default
    :data:`houghcore.detectors.protocol.DEFAULT_MAX_ERROR`), the primitives' loops locked
    (:func:`houghcore.model.hybrid.decimate_rest`).
    """
    from houghcore.model.budget import Budget
    from houghcore.model.hybrid import check_rest

    if check_rest(rest) == "decimate":
        from houghcore.detectors.protocol import DEFAULT_MAX_ERROR
        from houghcore.model.hybrid import decimate_rest

        kept = simplify(mesh, primitives, budget=budget)
        return decimate_rest(mesh, kept, DEFAULT_MAX_ERROR if budget is None else budget)
    simp = substitute(
        mesh.vertices,
        mesh.faces,
        primitives,
        texcoords=mesh.texcoords,
        face_texcoords=mesh.face_texcoords,
        file_normals=mesh.file_normals,
        face_file_normals=mesh.face_file_normals,
    )
    return simp if budget is None else replace(simp, budget=Budget.of(budget, mesh.diagonal))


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

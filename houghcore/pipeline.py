"""The one pipeline both the CLI and the viewer run: frames -> grid -> votes -> peaks ->
spheres -> substitution -> Table I counts.

Each step is a plain function so the viewer can run them one at a time (move the cube size,
step through peaks, accept a sphere); :func:`detect` chains them for batch use.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .accumulator import vote
from .grid import GridTooLargeError, VoxelGrid
from .mesh import Mesh, count_edges, mesh_stats
from .metrics import Counts, TableRow
from .normals import FaceFrames, face_frames
from .peaks import Peaks, find_peaks
from .primitives import Sphere
from .sparse import SparseVotes, sparse_votes
from .sphere import SphereFit, SphereOptions, fit_sphere_at_peak
from .substitute import Simplified, substitute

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
    spheres : int
        How many spheres to find (fewer when the mesh has no more).
    peaks_per_sphere : int
        Peaks tried for each sphere; the one whose sphere replaces most faces wins.
    min_distance : int
        Non-maximum suppression radius in cubes.
    area_weighted : bool
        Votes weighted by face area instead of 1 per face.
    """

    cell_size: float | None = None
    resolution: int | None = None
    origin: tuple | None = None
    shape: tuple | None = None
    spheres: int = 1
    peaks_per_sphere: int = 6
    min_distance: int = 2
    area_weighted: bool = False
    sphere: SphereOptions = field(default_factory=SphereOptions)
    # Beyond the paper (houghcore.greedy): primitive kinds, their caps (0: no cap) and an
    # error bound as a fraction of the bounding-box diagonal. The defaults are the paper's way.
    kinds: tuple = ("sphere",)
    cylinders: int = 0
    planes: int = 0
    max_error: float | None = None

    def as_dict(self) -> dict:
        d = asdict(self)
        d["sphere"] = asdict(self.sphere)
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


def accumulate_sparse(frames: FaceFrames, grid: VoxelGrid, *, active=None,
                      area_weighted: bool = False) -> SparseVotes:
    """:func:`accumulate` for a grid too large to hold: block bounds to take peaks from
    (:class:`houghcore.sparse.SparseVotes`, whose peaks equal the dense ones)."""
    mask = frames.valid if active is None else (frames.valid & np.asarray(active, bool))
    weights = frames.areas if area_weighted else None
    return sparse_votes(frames.centroids, frames.normals, grid, weights=weights, mask=mask)


def dense_fits(grid: VoxelGrid, area_weighted: bool = False) -> bool:
    """Whether the dense vote array of ``grid`` fits the memory budget
    (:meth:`VoxelGrid.check_memory`)."""
    try:
        grid.check_memory(8 if area_weighted else 4)
    except GridTooLargeError:
        return False
    return True


def face_references(frames: FaceFrames, grid: VoxelGrid, cell, *, active=None, pad: float = 0.0) -> np.ndarray:
    """The paper's face references of a cube: the voting faces whose normal line passes
    through cube ``cell`` (grown by ``pad`` cubes on every side)."""
    from .accumulator import lines_through_cell

    mask = frames.valid if active is None else (frames.valid & np.asarray(active, bool))
    return lines_through_cell(frames.centroids, frames.normals, grid, cell, mask=mask, pad=pad)


def _same_sphere(point, fit: SphereFit, grid: VoxelGrid) -> bool:
    """Is a peak at ``point`` the centre of ``fit`` seen again (within 3 cubes or r/10)?"""
    return bool(np.linalg.norm(point - fit.sphere.center) <= max(3 * grid.cell_size, 0.1 * fit.sphere.radius))


def fit_peaks(mesh: Mesh, frames: FaceFrames, grid: VoxelGrid, votes: np.ndarray, peaks: Peaks, *,
              active=None, options: SphereOptions | None = None) -> list[SphereFit | None]:
    """The sphere of each peak (None where a peak holds no sphere)."""
    return [fit_sphere_at_peak(mesh.vertices, mesh.faces, frames, grid, cell, votes=v, active=active,
                               options=options)
            for cell, v in zip(peaks.cells, peaks.votes)]


@dataclass(frozen=True)
class Detection:
    """The result of :func:`detect`: grid, first vote array, spheres in the order found.

    ``votes`` is None when the grid did not fit in memory and the peaks came from sparse
    accumulation (``sparse`` True, :mod:`houghcore.sparse`); the peaks are the same.
    """

    mesh: Mesh
    params: Parameters
    grid: VoxelGrid
    frames: FaceFrames
    votes: np.ndarray | None
    fits: list
    sparse: bool = False

    @property
    def spheres(self) -> list[Sphere]:
        return [f.sphere for f in self.fits]


def detect(mesh: Mesh, params: Parameters | None = None, *, frames: FaceFrames | None = None,
           progress=None) -> Detection:
    """Find up to ``params.spheres`` distinct spheres.

    After each sphere its faces stop voting, the votes are cast again and the next peak is
    taken, so K requested spheres are K distinct spheres. For each sphere the top
    ``peaks_per_sphere`` peaks are fitted and the sphere replacing most faces is kept; peaks
    that hold no sphere are excluded from later rounds.

    A grid whose dense votes do not fit in memory (:func:`dense_fits`) is accumulated
    sparsely (:func:`accumulate_sparse`): the same peaks, hence the same spheres, in bounded
    memory; :class:`~houghcore.grid.GridTooLargeError` only when even that does not fit.
    """
    params = params or Parameters()
    frames = frames if frames is not None else face_frames(mesh.vertices, mesh.faces)
    grid = make_grid(mesh.bounds, params)
    sparse = not dense_fits(grid, params.area_weighted)
    active = np.ones(mesh.n_faces, bool)
    fits: list[SphereFit] = []
    first_votes = None
    failed: list = []
    for k in range(params.spheres):
        if progress:
            progress(k, params.spheres)
        if sparse:
            votes = accumulate_sparse(frames, grid, active=active, area_weighted=params.area_weighted)
        else:
            votes = accumulate(frames, grid, active=active, area_weighted=params.area_weighted)
            if first_votes is None:
                first_votes = votes
        best = None
        for _ in range(4):                      # up to 4 batches of peaks if all fail
            excluded = np.array(failed, np.int64).reshape(-1, 3)
            if sparse:
                peaks = votes.find_peaks(min_distance=params.min_distance,
                                         num_peaks=params.peaks_per_sphere, exclude=excluded)
            else:
                peaks = find_peaks(votes, grid, min_distance=params.min_distance,
                                   num_peaks=params.peaks_per_sphere, exclude=excluded)
            if len(peaks) == 0:
                break
            found: list[SphereFit] = []
            for cell, v, centre in zip(peaks.cells, peaks.votes, peaks.centers):
                if any(_same_sphere(centre, f, grid) for f in found):
                    continue                    # split votes of a sphere already fitted
                fit = fit_sphere_at_peak(mesh.vertices, mesh.faces, frames, grid, cell, votes=v,
                                         active=active, options=params.sphere)
                if fit is None:
                    failed.append(cell)
                    continue
                found.append(fit)
                if best is None or len(fit.faces) > len(best.faces):
                    best = fit
            if best is not None:
                break
        if best is None:
            break
        fits.append(best)
        active[best.faces] = False
    if first_votes is None and not sparse:
        first_votes = accumulate(frames, grid, active=active, area_weighted=params.area_weighted)
    return Detection(mesh, params, grid, frames, first_votes, fits, sparse=sparse)


def simplify(mesh: Mesh, primitives) -> Simplified:
    """The mesh with the primitives' faces removed, its texture coordinates and file normals
    carried along (see :func:`houghcore.substitute.substitute`)."""
    return substitute(mesh.vertices, mesh.faces, primitives, texcoords=mesh.texcoords,
                      face_texcoords=mesh.face_texcoords, file_normals=mesh.file_normals,
                      face_file_normals=mesh.face_file_normals)


def table_row(mesh: Mesh, simplified: Simplified, *, name: str | None = None) -> TableRow:
    """Table I counts, like compared with like: the unchanged mesh against the simplified
    model, both as the OBJ :func:`houghcore.export.write_simplified` writes.

    Before and after are counted on :func:`houghcore.export.output_parts` and sized by
    :func:`houghcore.export.simplified_obj_text`, of ``simplify(mesh, [])`` (nothing
    substituted) and of ``simplified``: the same writer, number formats and header lines, so
    no substitution is exactly 0.00 % in every input format. A triangle soup (every STL) is
    counted and written welded by position (:attr:`houghcore.mesh.Mesh.soup_weld`), and
    vertices no face uses are not written. The input file as read (its vertex count, its size
    in bytes) is reported beside, as ``file_vertices`` and ``file_bytes``.
    """
    import os

    from .export import output_parts, simplified_obj_text

    def counts(simp: Simplified) -> Counts:
        part = output_parts(mesh, simp)
        return Counts(len(part.vertices), count_edges(part.faces), len(part.faces),
                      len(simplified_obj_text(mesh, simp).encode("utf-8")))

    before, after = counts(simplify(mesh, ())), counts(simplified)
    label = name or (os.path.splitext(os.path.basename(mesh.path))[0] if mesh.path else "mesh")
    return TableRow(label, before, after, len(simplified.primitives), file_vertices=mesh.n_vertices,
                    file_bytes=mesh.file_bytes)

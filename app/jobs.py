"""The work the controller runs off the GUI thread: thin calls into :mod:`houghcore`.

Nothing here re-implements a step of the method; each function chains the same
``houghcore.pipeline`` functions the CLI uses and returns plain results. No Qt here, so
these run in a worker thread (or inline in tests) and can be tested on their own.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np

#: At most this many normals (and voting lines) are drawn; larger sets are subsampled.
MAX_LINES = 20_000
#: Meshes up to this many faces get the current peak's sphere with the new votes (one
#: frame); bigger ones show the votes first and the sphere when it is fitted.
FIT_WITH_VOTES = 200_000


def cell_of(peaks, i: int) -> tuple:
    """The (i, j, k) of peak ``i`` as a tuple of ints (the controller's cache key)."""
    return tuple(int(v) for v in peaks.cells[i])


@dataclass(frozen=True)
class Loaded:
    """A mesh ready for analysis: the mesh, its face frames and the file's sha256."""

    mesh: object                  # houghcore.mesh.Mesh
    frames: object                # houghcore.normals.FaceFrames
    sha256: str = ""


@dataclass
class Analysis:
    """Votes, peaks and (filled as they arrive) the sphere fit of each listed peak."""

    grid: object                  # houghcore.grid.VoxelGrid
    votes: np.ndarray
    peaks: object                 # houghcore.peaks.Peaks
    active_key: tuple             # (cube size, removed faces as bytes)
    exclude: tuple                # rejected cells excluded from the peak search
    active: np.ndarray
    fits: list = field(default_factory=list)   # SphereFit | None per peak, PENDING until fitted

    def fitted(self, i: int) -> bool:
        return self.fits[i] is not PENDING


#: Placeholder of a peak whose fit has not arrived yet.
PENDING = object()


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load(path) -> Loaded:
    """Read and validate a mesh file, compute its face frames, warm the voting kernel up."""
    from houghcore.mesh import load_mesh

    mesh = load_mesh(path)
    return prepare(mesh, sha256=file_sha256(path))


def prepare(mesh, *, sha256: str = "") -> Loaded:
    """Face frames of an in-memory mesh (the first vote then compiles or loads the kernel)."""
    from houghcore.normals import face_frames

    return Loaded(mesh, face_frames(mesh.vertices, mesh.faces), sha256)


def subsample(n: int, limit: int = MAX_LINES, *, rng=0) -> np.ndarray:
    """Sorted indices of at most ``limit`` of ``n`` items (all of them when n <= limit)."""
    if n <= limit:
        return np.arange(n)
    return np.sort(np.random.default_rng(rng).choice(n, limit, replace=False))


def analyse(mesh, frames, grid, active, exclude, *, params, top: int, first: int = 0,
            votes=None, known: dict | None = None):
    """Generator: ``("peaks", votes, peaks, {first: fit})``, then ``("fit", i, fit)`` per peak
    (on meshes over :data:`FIT_WITH_VOTES` faces ``{}`` and the ``first`` fit comes next).

    The votes are cast by the active faces only (``houghcore.pipeline.accumulate``), the
    peaks found with the rejected cells excluded (``houghcore.peaks.find_peaks``) and each
    peak fitted with ``houghcore.pipeline.fit_peaks``: the current peak ``first`` first,
    then the others in rank order. ``votes`` and the fits in ``known`` (cell -> fit) are
    reused from the controller's caches.
    """
    from houghcore.peaks import Peaks, find_peaks
    from houghcore.pipeline import accumulate, fit_peaks

    if votes is None:
        grid.check_memory(8 if params.area_weighted else 4)
        votes = accumulate(frames, grid, active=active, area_weighted=params.area_weighted)
    peaks = find_peaks(votes, grid, min_distance=params.min_distance, num_peaks=top,
                       exclude=np.asarray(exclude, np.int64).reshape(-1, 3))
    known = known or {}
    n = len(peaks)

    def fit(i):
        cell = cell_of(peaks, i)
        if cell in known:
            return known[cell]
        one = Peaks(peaks.cells[i:i + 1], peaks.votes[i:i + 1], peaks.centers[i:i + 1])
        return fit_peaks(mesh, frames, grid, votes, one, active=active, options=params.sphere)[0]

    # the current peak's sphere comes with the votes, so the first frame shows both; on a
    # big mesh (a fit takes a good part of a second) the new votes are shown first
    first = min(max(first, 0), n - 1)             # clamped as the controller clamps peak_index
    together = first >= 0 and (mesh.n_faces <= FIT_WITH_VOTES or cell_of(peaks, first) in known)
    yield ("peaks", votes, peaks, {first: fit(first)} if together else {})
    for i in ([first] if first >= 0 and not together else []) + [i for i in range(n) if i != first]:
        yield ("fit", i, fit(i))


def table(mesh, spheres):
    """Table I before/after for the mesh with ``spheres`` substituted."""
    from houghcore.pipeline import simplify, table_row

    return table_row(mesh, simplify(mesh, list(spheres)))


def export_model(mesh, spheres, params, out, *, preview=None) -> list[str]:
    """Write the simplified OBJ, its primitives sidecar and optionally a preview, as the CLI.

    The very function ``houghcore.cli.cmd_simplify`` calls; refuses to overwrite the input
    mesh. Returns the paths written.
    """
    from houghcore.export import write_simplified
    from houghcore.pipeline import simplify

    w = write_simplified(out, mesh, simplify(mesh, list(spheres)), parameters=params.as_dict(), preview=preview)
    return [str(w["obj"]), str(w["sidecar"])] + ([str(w["preview"])] if w["preview"] else [])

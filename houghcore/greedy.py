"""Several primitive kinds at once: a greedy loop that takes the next sphere, cylinder or plane
only when it pays in bytes and stays within an error bound.

Notes
-----
*Bytes.* A candidate removes its faces' ``f`` lines and the ``v`` lines of the vertices no
other remaining face uses, and adds its own comment line. Candidates are ranked by the
per-line estimate (line lengths of the input's OBJ text in its number format); the best one
is then checked against the exact size of the simplified OBJ
(:func:`houghcore.export.simplified_obj_text`) and accepted only when that exact saving
exceeds its own line, so the loop never accepts a primitive that costs more than it saves.

*Error.* A candidate's error is its own :class:`houghcore.error.PrimitiveError` (its faces
against its exact surface, both ways) divided by the bounding-box diagonal; with
``max_error`` set, candidates above it are never taken.

*Counts.* ``params.spheres`` caps the spheres; ``params.cylinders`` and ``params.planes`` cap
their kinds, 0 meaning no cap beyond the pay rule (and :data:`MAX_STEPS`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Most primitives the loop takes.
MAX_STEPS = 64
#: Cylinders and planes proposed per round (each detector removes its finds as it goes).
CANDIDATES = {"cylinder": 4, "plane": 8}
#: Samples per candidate error (its stratum gets at least houghcore.error.MIN_PRIMITIVE_SAMPLES).
ERROR_SAMPLES = 2000
KINDS = ("sphere", "cylinder", "plane")


@dataclass(frozen=True)
class GreedyStep:
    """One accepted primitive: its kind, exact bytes saved by removing its faces and unused
    vertices, its own bytes (OBJ line + newline), its relative error and face count."""

    kind: str
    bytes_saved: int
    own_bytes: int
    error: float
    faces: int

    @property
    def net(self) -> int:
        return self.bytes_saved - self.own_bytes

    def as_dict(self) -> dict:
        return {"kind": self.kind, "bytes_saved": self.bytes_saved, "own_bytes": self.own_bytes,
                "net_bytes": self.net, "relative_error": self.error, "faces": self.faces}


@dataclass(frozen=True)
class GreedyResult:
    """The primitives in the order taken and one :class:`GreedyStep` each."""

    primitives: tuple
    steps: tuple


def uses_greedy(params) -> bool:
    """Does ``params`` ask for more than the paper's sphere-only detection?"""
    return tuple(params.kinds) != ("sphere",) or params.max_error is not None


def check_kinds(kinds) -> tuple:
    kinds = tuple(kinds)
    bad = [k for k in kinds if k not in KINDS]
    if bad or not kinds:
        raise ValueError(f"kinds must be some of {', '.join(KINDS)}, got {', '.join(map(str, kinds)) or 'none'}")
    return kinds


def line_bytes(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(n_vertices,) and (n_faces,) byte lengths of the ``v`` and ``f`` lines (newline included)
    of ``mesh`` written in its own number format."""
    from .export import mesh_obj_text

    lines = mesh_obj_text(mesh).encode("utf-8").split(b"\n")
    v = np.array([len(s) + 1 for s in lines if s.startswith(b"v ")], np.int64)
    f = np.array([len(s) + 1 for s in lines if s.startswith(b"f ")], np.int64)
    return v, f


def _estimate(faces_of, active, cand_faces, vbytes, fbytes) -> int:
    n = len(vbytes)
    use = np.bincount(faces_of[active].ravel(), minlength=n)
    mine = np.bincount(faces_of[cand_faces].ravel(), minlength=n)
    freed = (mine > 0) & (mine == use)
    return int(fbytes[cand_faces].sum() + vbytes[freed].sum())


def _exact_bytes(mesh, prims) -> int:
    from .export import simplified_obj_text
    from .pipeline import simplify

    return len(simplified_obj_text(mesh, simplify(mesh, prims)).encode("utf-8"))


def primitive_error(mesh, prim) -> float:
    """The primitive's own Hausdorff error (its faces against its surface) over the diagonal."""
    from .error import hausdorff
    from .pipeline import simplify

    rep = hausdorff(mesh, simplify(mesh, [prim]), samples=ERROR_SAMPLES, rng=0)
    return float(rep.primitives[0].hausdorff / mesh.diagonal)


def _sphere_candidates(mesh, frames, grid, active, params, failed) -> list:
    from .peaks import find_peaks
    from .pipeline import _same_sphere, accumulate
    from .sphere import fit_sphere_at_peak

    votes = accumulate(frames, grid, active=active, area_weighted=params.area_weighted)
    peaks = find_peaks(votes, grid, min_distance=params.min_distance, num_peaks=params.peaks_per_sphere,
                       exclude=np.array(failed, np.int64).reshape(-1, 3))
    found = []
    for cell, v, centre in zip(peaks.cells, peaks.votes, peaks.centers):
        if any(_same_sphere(centre, f, grid) for f in found):
            continue
        fit = fit_sphere_at_peak(mesh.vertices, mesh.faces, frames, grid, cell, votes=v, active=active,
                                 options=params.sphere)
        if fit is None:
            failed.append(cell)
        else:
            found.append(fit)
    return [f.sphere for f in found]


def _candidates(mesh, frames, grid, active, params, limits, taken, failed, cache, stale) -> list:
    """Candidates of every requested kind on the active faces; a kind is found again when it
    is in ``stale`` (its last primitive was accepted, or the acceptance took its faces)."""
    from .cylinder import find_cylinders
    from .plane import find_planes

    out = []
    for kind in params.kinds:
        if taken[kind] >= limits[kind]:
            cache[kind] = []
            continue
        if kind in stale or kind not in cache:
            if kind == "sphere":
                cache[kind] = _sphere_candidates(mesh, frames, grid, active, params, failed)
            else:
                finder = find_cylinders if kind == "cylinder" else find_planes
                fits = finder(mesh.vertices, mesh.faces, frames, active=active.copy(), max_count=CANDIDATES[kind])
                cache[kind] = [getattr(f, kind) for f in fits]
        out += cache[kind]
    return [p for p in out if len(p.faces) and active[p.faces].all()]


def simplify_greedy(mesh, params=None, *, frames=None, progress=None) -> GreedyResult:
    """Primitives of ``params.kinds`` taken greedily by net bytes saved.

    Parameters
    ----------
    mesh : houghcore.mesh.Mesh
    params : houghcore.pipeline.Parameters, optional
        ``kinds``, the per-kind counts, ``max_error`` (fraction of the bounding-box
        diagonal, None: no bound) and the sphere grid settings.
    frames : FaceFrames, optional
        Of ``mesh``; computed when not given.
    progress : callable, optional
        ``progress(step, MAX_STEPS)`` before each round.

    Returns
    -------
    GreedyResult
        Every step saves more bytes than its primitive costs (exactly, on the written OBJ)
        and has a relative error of at most ``max_error``.

    Notes
    -----
    After each acceptance the candidates are found again on the faces still in the mesh (so
    replaced faces stop voting) for the accepted kind and for every kind that had a candidate
    on the accepted faces; the other kinds' candidates are untouched by the acceptance and
    kept, which keeps the loop at seconds per mesh.
    """
    from .normals import face_frames
    from .pipeline import Parameters, make_grid

    params = params or Parameters()
    check_kinds(params.kinds)
    if params.max_error is not None and not (params.max_error > 0):
        raise ValueError(f"max_error must be a positive fraction of the diagonal, got {params.max_error}")
    frames = frames if frames is not None else face_frames(mesh.vertices, mesh.faces)
    grid = make_grid(mesh.bounds, params)
    grid.check_memory(8 if params.area_weighted else 4)
    vbytes, fbytes = line_bytes(mesh)
    fmt = mesh.number_format or "%.6f"
    faces_of = np.asarray(mesh.faces, np.int64)
    limits = {"sphere": params.spheres, "cylinder": params.cylinders or MAX_STEPS, "plane": params.planes or MAX_STEPS}
    taken = dict.fromkeys(KINDS, 0)
    active = np.ones(mesh.n_faces, bool)
    prims, steps, failed = [], [], []
    rejected: set = set()                      # (kind, first face, n faces) that failed a test
    errors: dict = {}                          # the same key -> relative error
    cache: dict = {}
    stale: set = set(KINDS)
    size = _exact_bytes(mesh, [])
    while len(prims) < MAX_STEPS:
        if progress:
            progress(len(prims), MAX_STEPS)
        ranked = []
        for p in _candidates(mesh, frames, grid, active, params, limits, taken, failed, cache, stale):
            key = (p.kind, int(p.faces[0]), len(p.faces))
            own = len(p.obj_line(fmt)) + 1
            net = _estimate(faces_of, active, p.faces, vbytes, fbytes) - own
            if key not in rejected and net > 0:
                ranked.append((net, key, own, p))
        ranked.sort(key=lambda t: -t[0])
        accepted = None
        for _, key, own, p in ranked:
            if key not in errors:
                errors[key] = primitive_error(mesh, p)
            err = errors[key]
            if params.max_error is not None and not err <= params.max_error:
                rejected.add(key)
                continue
            new_size = _exact_bytes(mesh, prims + [p])
            saved = size - new_size + own           # bytes of the removed lines
            if saved <= own:
                rejected.add(key)
                continue
            accepted = (p, GreedyStep(p.kind, int(saved), int(own), err, len(p.faces)), new_size)
            break
        if accepted is None:
            break
        p, step, size = accepted
        prims.append(p)
        steps.append(step)
        taken[p.kind] += 1
        active[p.faces] = False
        stale = {p.kind} | {k for k, c in cache.items() if any(not active[q.faces].all() for q in c)}
    return GreedyResult(tuple(prims), tuple(steps))


def find_primitives(mesh, params, *, progress=None):
    """The primitives ``params`` asks for and how they were found: ``(primitives, detection,
    greedy)``; the paper's sphere detection (``greedy`` None) unless :func:`uses_greedy`."""
    from .pipeline import detect

    if not uses_greedy(params):
        det = detect(mesh, params, progress=progress)
        return tuple(det.spheres), det, None
    res = simplify_greedy(mesh, params, progress=progress)
    return res.primitives, None, res


__all__ = ["GreedyResult", "GreedyStep", "find_primitives", "line_bytes", "primitive_error", "simplify_greedy",
           "uses_greedy"]

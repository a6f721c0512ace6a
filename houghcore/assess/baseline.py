"""The baseline a user would pick instead of primitives: quadric edge-collapse decimation
(``fast-simplification``) to the same number of OBJ bytes, and its geometric error.

Notes
-----
Bytes are those of :func:`houghcore.io.objtext.obj_text` of the decimated mesh in the mesh's
number format: ``v`` and ``f`` lines only (decimation keeps no texture coordinates or file
normals, and there are no primitives). Decimation starts from the mesh the simplified OBJ
writes (:func:`welded_mesh`): a triangle soup (every STL) welded by position as the writer
welds it (:attr:`houghcore.io.load.Mesh.soup_weld`, within 1e-9 of the diagonal: CAD exporters
leave noise of 1e-15 where corners meet), then vertices at exactly the same position merged
(quadric decimation collapses edges, so a mesh of unshared corners could not be decimated at
all: merging exact positions only left a soup's noisy corners apart, and its decimation then
tore the solid at its creases); the decimated mesh then has no unused vertices.
``fast-simplification`` keeps one mesh in process-global state: do not call it from two
threads at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.typed import Faces, Points


@dataclass(frozen=True)
class Decimation:
    """A decimated mesh and its OBJ size; unpacks as ``vertices, faces, bytes``.

    Parameters
    ----------
    vertices, faces : (n, 3) float64, (m, 3) int64
        The decimated mesh.
    bytes, target_bytes : int
        Size of its OBJ text (UTF-8), and the size it was asked to fit.
    fits : bool
        ``bytes <= target_bytes``; False when even the smallest decimation is larger (then
        this is that smallest mesh).
    decimated : bool
        False when the mesh already fits and is returned unchanged.
    """

    vertices: Points
    faces: Faces
    bytes: int
    target_bytes: int
    fits: bool
    decimated: bool

    def __iter__(self):
        return iter((self.vertices, self.faces, self.bytes))


def _obj_bytes(vertices, faces, number_format: str) -> int:
    from houghcore.io.objtext import obj_text

    return len(obj_text(vertices, faces, number_format=number_format).encode("utf-8"))


def welded_mesh(mesh) -> tuple[Points, Faces]:
    """The mesh a decimation of ``mesh`` starts from: its vertices as the simplified OBJ writes
    them (:func:`houghcore.io.objsize.working_parts`: a soup welded by position), those at
    identical positions merged and unused ones dropped (:func:`merged_vertices`)."""
    from houghcore.io.objsize import working_parts

    return merged_vertices(*working_parts(mesh))


def merged_vertices(vertices, faces) -> tuple[Points, Faces]:
    """Vertices at identical positions merged into the first, unused ones dropped (input order)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    f = first[inverse.reshape(-1)][f]  # each corner -> first vertex at its position
    used, f = np.unique(f, return_inverse=True)
    return v[used], f.reshape(-1, 3)


def decimate_to_bytes(
    mesh, target_bytes: int, *, number_format: str | None = None, aggressiveness: float = 7.0
) -> Decimation:
    """The largest quadric decimation of ``mesh`` whose OBJ text is at most ``target_bytes``.

    Parameters
    ----------
    mesh : houghcore.io.load.Mesh
    target_bytes : int
        Positive.
    number_format : str, optional
        printf format of the coordinates; default ``mesh.number_format``.
    aggressiveness : float
        fast-simplification's ``agg`` (its default 7; :func:`best_decimation` tries the
        hybrid's settings and keeps the most accurate).

    Returns
    -------
    Decimation
        The mesh unchanged (``decimated=False``; a soup welded, as written) when its own OBJ
        text already fits; else the decimation of :func:`welded_mesh` with the most bytes
        that fit, found by bisection on the target face count
        (OBJ bytes are nearly linear in V and F); when nothing fits, the smallest non-empty
        decimation with ``fits=False``.

    Raises
    ------
    ValueError
        ``target_bytes`` is not a positive integer, or the mesh has no faces.

    Notes
    -----
    Deterministic: the decimation has no randomness, and the bisection visits the same
    counts for the same input.
    """
    import fast_simplification

    if isinstance(target_bytes, bool) or not isinstance(target_bytes, (int, np.integer)) or target_bytes < 1:
        raise ValueError(f"target_bytes must be a positive integer, got {target_bytes!r}")
    if not mesh.n_faces:
        raise ValueError("the mesh has no faces to decimate")
    target = int(target_bytes)
    from houghcore.io.objsize import working_parts

    fmt = number_format or mesh.number_format or "%.6f"
    wv, wf = working_parts(mesh)
    own = _obj_bytes(wv, wf, fmt)
    if own <= target:
        return Decimation(np.array(wv), np.array(wf), own, target, True, False)
    v0, f0 = welded_mesh(mesh)
    cache: dict[int, tuple] = {}

    def at(count: int):
        if count not in cache:
            v, f = fast_simplification.simplify(v0, f0, target_count=count, agg=aggressiveness)
            v, f = np.asarray(v, np.float64), np.asarray(f, np.int64).reshape(-1, 3)
            cache[count] = (v, f, _obj_bytes(v, f, fmt) if len(f) else 0)
        return cache[count]

    if at(len(f0))[2] <= target:  # merging alone was enough
        v, f, b = at(len(f0))
        return Decimation(v, f, b, target, True, True)
    lo = 4  # the smallest non-empty decimation
    while not len(at(min(lo, len(f0)))[1]) and lo < len(f0):
        lo *= 2
    lo = min(lo, len(f0))
    if at(lo)[2] > target:
        v, f, b = at(lo)
        return Decimation(v, f, b, target, False, True)
    hi = len(f0)  # at(lo) fits, at(hi) does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if 0 < at(mid)[2] <= target else (lo, mid)
    best = max((c for c, (_, f, b) in cache.items() if len(f) and b <= target), key=lambda c: cache[c][2])
    v, f, b = cache[best]
    return Decimation(v, f, b, target, True, True)


def peer_decimations(mesh, target_bytes: int, *, number_format: str | None = None):
    """The peer's tries at ``target_bytes``: :func:`decimate_to_bytes` at each aggressiveness
    the hybrid's own rest decimation tries (:data:`houghcore.model.hybrid.AGGRESSIVENESS`; a
    quadric decimation's largest errors are erratic in it), one at a time; only the mesh as it
    is when that already fits (no setting to try)."""
    from houghcore.model.hybrid import AGGRESSIVENESS

    for agg in AGGRESSIVENESS:
        d = decimate_to_bytes(mesh, target_bytes, number_format=number_format, aggressiveness=agg)
        yield d
        if not d.decimated:
            return


def best_decimation(mesh, target_bytes: int, *, samples: int | None = None, rng=0, number_format: str | None = None):
    """The peer at its best: of :func:`peer_decimations`, the most accurate that fits (the
    first of equals), with its :class:`houghcore.assess.error.ErrorReport` (converged, or at
    ``samples`` per direction)."""
    from houghcore.assess.converged import converged_compare
    from houghcore.assess.error import compare_meshes

    def measured(d):
        if samples is None:
            return converged_compare(mesh, d.vertices, d.faces, rng=rng)
        return compare_meshes(mesh, d.vertices, d.faces, samples=samples, rng=rng)

    tried = [(d, measured(d)) for d in peer_decimations(mesh, target_bytes, number_format=number_format)]
    return min(tried, key=lambda t: (not t[0].fits, t[1].hausdorff))  # one that fits the bytes first


def baseline_error(
    mesh, target_bytes: int, *, samples: int | None = None, rng=0, number_format: str | None = None
) -> dict:
    """Decimate ``mesh`` to ``target_bytes`` at its best (:func:`best_decimation`) and
    measure it as :func:`houghcore.assess.error.hausdorff` measures a simplified model.

    Parameters
    ----------
    samples : int, optional
        Samples per direction; default: the Hausdorff distance measured to convergence
        (:func:`houghcore.assess.converged.converged_compare`; default sampling alone underestimates a
        decimation's by up to 17 %).

    Returns
    -------
    dict
        JSON-ready: ``bytes``, ``target_bytes``, ``fits``, ``decimated``, ``vertices``,
        ``edges``, ``faces`` of the decimated mesh and ``error``, the
        :meth:`houghcore.assess.error.ErrorReport.as_dict` of :func:`houghcore.assess.error.compare_meshes`.
    """
    from houghcore.io.load import count_edges

    d, report = best_decimation(mesh, target_bytes, samples=samples, rng=rng, number_format=number_format)
    return {
        "bytes": d.bytes,
        "target_bytes": d.target_bytes,
        "fits": d.fits,
        "decimated": d.decimated,
        "vertices": len(d.vertices),
        "edges": count_edges(d.faces),
        "faces": len(d.faces),
        "error": report.as_dict(),
    }


__all__ = [
    "Decimation",
    "baseline_error",
    "best_decimation",
    "decimate_to_bytes",
    "merged_vertices",
    "peer_decimations",
    "welded_mesh",
]

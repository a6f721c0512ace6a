"""Geometric error of a simplified model: two-sided sampled Hausdorff, mean and RMS distance
between the input surface and the kept mesh plus its primitives, the primitives taken as
exact surfaces (never their tessellation).

Notes
-----
*The model's surface.* A simplified model is the kept mesh plus, for every primitive, its
*patch*: the part of its exact surface that stands for the faces it replaces, i.e. the
projection of those faces onto it (a sphere: radially from the centre; a cylinder: radially
from the axis; a plane: orthogonally), so it covers exactly the replaced region;
``region="full"`` takes the whole surface instead (what a reader of the ``#sphere cx cy cz r``
line reconstructs). Distances *to* a primitive are to its whole surface (``prim.distance``);
for a point on a face it replaces this equals the distance to its patch, since the point's
projection lies on the patch.

*Sampling.* Points are drawn uniformly by area (seeded) and each carries its area element as
a weight; a point projected onto a patch carries the projection's area scaling, so the means
are those of the exact patch. The mean and RMS are area-weighted surface means
(``integral of d dA / area``). The maximum is taken over the samples, the vertices and, per
kind, the points of each face where its distance to the primitive peaks (a sphere: the
point nearest the centre), and their projections: so a face against its sphere has an exact
maximum, and in general the maximum is a lower bound of the true Hausdorff distance that
tends to it as samples grow. Kept faces belong to both surfaces, so their distance is exactly 0 in both
directions: they enter the means through their area, and every sample goes where the error
is (the replaced faces and the patches), stratified per primitive.

*Converged.* Sampled maxima tend to the Hausdorff distance slowly: a decimation's largest
error sits in narrow spots that even millions of uniform samples can miss by several %.
:mod:`houghcore.assess.converged` keeps the sampled means and refine
each maximum by branch and bound over the source triangles (a triangle's distances cannot
exceed its centroid's plus its radius), until no triangle can beat the best distance found
by more than :data:`CONVERGED_RTOL`.

*Where things live.* The exact distance to a triangle mesh is :mod:`houghcore.closest`; the
patch of each primitive kind (projection, whole-surface samples, feature points, and how to
add a kind) is :mod:`houghcore.model.patches`; this module samples, measures and reports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from houghcore.assess.sampling import MIN_PRIMITIVE_SAMPLES, allocate_samples, sample_rng, samples_for
from houghcore.closest import Triangles, as_mesh, as_points, build_triangles, nearest_faces, point_to_mesh_distance
from houghcore.model.patches import REGIONS, draw_samples, face_areas, surface_kind, unit_normals
from houghcore.typed import Faces, Float, Points


@dataclass(frozen=True)
class SidedError:
    """One direction: from the samples of a source surface to a target surface.

    Parameters
    ----------
    max, mean, rms : float
        Largest, area-weighted mean and root-mean-square distance (NaN for an empty source).
    area : float
        Area of the source surface (zero-error part included).
    n_samples : int
        Random samples drawn (vertices, used for ``max`` only, not counted).
    """

    max: float
    mean: float
    rms: float
    area: float
    n_samples: int

    def as_dict(self, diagonal: float) -> dict:
        d = {k: _num(getattr(self, k)) for k in ("max", "mean", "rms", "area")}
        d["n_samples"] = self.n_samples
        d["relative"] = {k: _num(_rel(getattr(self, k), diagonal)) for k in ("max", "mean", "rms")}
        return d


@dataclass(frozen=True)
class PrimitiveError:
    """The error of one substitution alone: the faces it replaces against its surface."""

    index: int
    kind: str
    n_faces: int
    faces_to_primitive: SidedError
    primitive_to_faces: SidedError

    @property
    def hausdorff(self) -> float:
        return max(self.faces_to_primitive.max, self.primitive_to_faces.max)

    def as_dict(self, diagonal: float) -> dict:
        return {
            "index": self.index,
            "kind": self.kind,
            "n_faces": self.n_faces,
            "hausdorff": _num(self.hausdorff),
            "relative_hausdorff": _num(_rel(self.hausdorff, diagonal)),
            "faces_to_primitive": self.faces_to_primitive.as_dict(diagonal),
            "primitive_to_faces": self.primitive_to_faces.as_dict(diagonal),
        }


@dataclass(frozen=True)
class ErrorReport:
    """Two-sided error between an original surface and a model of it.

    Parameters
    ----------
    original_to_model, model_to_original : SidedError
    diagonal : float
        Bounding-box diagonal of the original; ``relative`` numbers are divided by it.
    n_samples : int
        Samples per direction asked for.
    seed : int or None
        The integer ``rng`` the samples were drawn with (None for a Generator or None).
    region : str
        ``"faces"`` or ``"full"``: which part of each primitive was sampled.
    primitives : tuple of PrimitiveError

    Notes
    -----
    ``hausdorff`` is the larger one-sided maximum; ``mean`` and ``rms`` pool both directions
    with equal weight: ``(m1 + m2) / 2`` and ``sqrt((r1**2 + r2**2) / 2)``.
    """

    original_to_model: SidedError
    model_to_original: SidedError
    diagonal: float
    n_samples: int
    seed: int | None
    region: str = "faces"
    primitives: tuple = field(default_factory=tuple)

    @property
    def hausdorff(self) -> float:
        return max(self.original_to_model.max, self.model_to_original.max)

    @property
    def mean(self) -> float:
        return 0.5 * (self.original_to_model.mean + self.model_to_original.mean)

    @property
    def rms(self) -> float:
        return math.sqrt(0.5 * (self.original_to_model.rms**2 + self.model_to_original.rms**2))

    @property
    def relative(self) -> dict:
        """``hausdorff``, ``mean`` and ``rms`` as fractions of the bounding-box diagonal."""
        return {k: _rel(getattr(self, k), self.diagonal) for k in ("hausdorff", "mean", "rms")}

    def as_dict(self) -> dict:
        """JSON-ready (NaN -> None)."""
        return {
            "hausdorff": _num(self.hausdorff),
            "mean": _num(self.mean),
            "rms": _num(self.rms),
            "relative": {k: _num(v) for k, v in self.relative.items()},
            "diagonal": self.diagonal,
            "n_samples": self.n_samples,
            "seed": self.seed,
            "region": self.region,
            "original_to_model": self.original_to_model.as_dict(self.diagonal),
            "model_to_original": self.model_to_original.as_dict(self.diagonal),
            "primitives": [p.as_dict(self.diagonal) for p in self.primitives],
        }


def _rel(value: float, diagonal: float) -> float:
    return value / diagonal if diagonal > 0 else math.nan


def _num(x: float):
    return float(x) if math.isfinite(x) else None


def warmup() -> None:
    """Compile, or load from numba's on-disk cache, the distance kernels (about 8 s the very
    first time, well under a second from the cache)."""
    point_to_mesh_distance(np.zeros((1, 3)), np.eye(3), [[0, 1, 2]])


# -- distances to a simplified model, and the two-sided error --------------------------------------
def model_distance(points, simplified) -> Float:
    """(n,) distance from points to the simplified model: the nearest of the kept mesh and
    every primitive's surface.

    Parameters
    ----------
    points : (n, 3) float
    simplified : houghcore.model.substitute.Simplified
    """
    p = as_points(points)
    return _to_model(
        p,
        build_triangles(*as_mesh(simplified.vertices, simplified.faces)) if len(simplified.faces) else None,
        simplified.primitives,
    )


def _to_model(p: Points, kept: Triangles | None, primitives) -> Float:
    d = nearest_faces(kept, p)[0] if kept is not None else np.full(len(p), np.inf)
    for prim in primitives:
        d = np.minimum(d, prim.distance(p))
    return d


def _sided(d: Float, w: Float, n_samples: int, zero_area: float = 0.0) -> SidedError:
    total = float(w.sum()) + zero_area
    if not total > 0:
        return SidedError(math.nan, math.nan, math.nan, 0.0, n_samples)
    big = float(d.max()) if d.size else 0.0
    return SidedError(big, float(w @ d) / total, math.sqrt(float(w @ (d * d)) / total), total, n_samples)


def hausdorff(original, simplified, *, samples: int | None = None, rng=0, region: str = "faces") -> ErrorReport:
    """Two-sided error between an input mesh and its simplified model.

    Parameters
    ----------
    original : houghcore.io.load.Mesh
    simplified : houghcore.model.substitute.Simplified
        Made from ``original`` (:func:`houghcore.pipeline.simplify`).
    samples : int, optional
        Random samples per direction; default :func:`default_samples` of the face count.
    rng : None, int or numpy.random.Generator
        Seed; the same seed gives the same report.
    region : {"faces", "full"}
        The part of each primitive that stands in the model (see :func:`sample_primitive`).

    Returns
    -------
    ErrorReport
        ``original_to_model``: the replaced faces (and faces neither kept nor replaced)
        against the model; ``model_to_original``: the patches against the original mesh; one
        :class:`PrimitiveError` per primitive (its faces against its surface, both ways).

    Raises
    ------
    ValueError
        ``simplified`` does not come from ``original``, bad ``samples`` or ``region``, or a
        primitive kind without an error model.
    """
    if region not in REGIONS:
        raise ValueError(f"region must be one of {REGIONS}, got {region!r}")
    v, f = as_mesh(original.vertices, original.faces)
    if not len(f):
        raise ValueError("the original mesh has no faces")
    kept = check_simplified(v, f, simplified)
    n, seed, gen = samples_for(samples, len(f)), sample_rng(rng), np.random.default_rng(rng)
    prims = tuple(simplified.primitives)
    mult = np.zeros(len(f), np.int64)
    for prim in prims:
        mult[np.asarray(prim.faces, np.int64)] += 1
    areas, normals = face_areas(v, f), unit_normals(v, f)
    orphan = np.flatnonzero(~kept & (mult == 0))
    strata = [np.asarray(p.faces, np.int64) for p in prims] + [orphan]
    counts = allocate_samples([areas[s].sum() for s in strata], n)
    kept_tri = build_triangles(v, f[kept]) if kept.any() else None
    whole = build_triangles(v, f)
    fwd, bwd, per = [], [], []
    for i, (faces_i, count) in enumerate(zip(strata, counts)):
        prim = prims[i] if i < len(prims) else None
        q, fi = (
            draw_samples(v, f[faces_i], areas[faces_i], count, gen) if count else (np.zeros((0, 3)), np.zeros(0, int))
        )
        fi = faces_i[fi]
        w = np.full(count, areas[faces_i].sum() / max(count, 1))
        extra = [v[np.unique(f[faces_i])]] + ([surface_kind(prim).features(prim, v[f[faces_i]])] if prim else [])
        qx = np.concatenate([q, *extra])  # extra points: for the maximum only
        wx = np.concatenate([w, np.zeros(len(qx) - count)])
        share = np.where(kept[fi], 0.0, 1.0 / np.maximum(mult[fi], 1))  # the global forward: each area once
        fwd.append((_to_model(qx, kept_tri, prims), np.concatenate([w * share, wx[count:]]), count))
        if prim is None:
            continue
        if region == "faces":
            nx = np.concatenate([normals[fi], np.zeros((len(qx) - count, 3))])
            px, jac = surface_kind(prim).project(prim, qx, nx)
            ok = np.isfinite(px).all(axis=1)
            px, pw, n_back = px[ok], (wx * jac)[ok], count
        else:
            n_back = max(count, min(MIN_PRIMITIVE_SAMPLES, n))
            px, pw = surface_kind(prim).full(prim, n_back, gen)
        bwd.append((nearest_faces(whole, px)[0], pw, n_back))
        own = nearest_faces(build_triangles(v, f[faces_i]), px)[0] if len(faces_i) else np.zeros(0)
        per.append(
            PrimitiveError(
                i,
                prim.kind,
                len(faces_i),
                _sided(prim.distance(qx), wx, count),
                _sided(own, pw if len(faces_i) else np.zeros(0), n_back),
            )
        )
    kept_area = float(areas[kept].sum())
    return ErrorReport(
        _pooled(fwd, kept_area), _pooled(bwd, kept_area), float(original.diagonal), n, seed, region, tuple(per)
    )


def _pooled(parts, zero_area: float) -> SidedError:
    d = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0)
    w = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0)
    return _sided(d, w, sum(p[2] for p in parts), zero_area)


def check_simplified(v: Points, f: Faces, s) -> np.ndarray:
    """The kept-face mask, after checking that ``s`` keeps faces of this very mesh."""
    kf, kv = np.asarray(s.kept_faces, np.int64), np.asarray(s.kept_vertices, np.int64)
    sv, sf = as_mesh(s.vertices, s.faces)
    ok = (
        len(kf) == len(sf)
        and len(kv) == len(sv)
        and (not kf.size or (kf.min() >= 0 and kf.max() < len(f)))
        and (not kv.size or (kv.min() >= 0 and kv.max() < len(v)))
    )
    if not ok or not (np.array_equal(v[kv], sv) and np.array_equal(kv[sf], f[kf])):
        raise ValueError("the simplified model was not made from this mesh (kept faces or vertices differ)")
    for p in s.primitives:
        idx = np.asarray(p.faces, np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(f)):
            raise ValueError(f"a {p.kind} refers to face {int(idx.max())}, the mesh has {len(f)}")
    kept = np.zeros(len(f), bool)
    kept[kf] = True
    return kept


def compare_meshes(original, vertices, faces, *, primitives=(), samples: int | None = None, rng=0) -> ErrorReport:
    """Two-sided error between a mesh and another triangle mesh standing for it (a decimation),
    optionally with primitives standing for some of the original's faces (a hybrid model:
    primitives plus a decimation of the rest), reported as for a simplified model.

    Parameters
    ----------
    original : houghcore.io.load.Mesh
    vertices : (v, 3) float
    faces : (m, 3) int
        The other mesh; it may be empty only when there are primitives.
    primitives : sequence of SurfacePrimitive
        Each with ``faces``, indices into ``original.faces``; its patch (the projection of
        those faces onto its surface, as in :func:`hausdorff`) is part of the model.
    samples, rng
        As in :func:`hausdorff`; default samples from the original's face count.

    Notes
    -----
    Unlike :func:`hausdorff`, no face is known to be shared by both surfaces, so the whole
    original is sampled; the model's samples are split between its mesh and the patches by
    area. Without primitives the draws are exactly those of the mesh-to-mesh comparison.
    """
    return compare_pieces(original, model_pieces(original, vertices, faces, primitives), samples, rng)


@dataclass(frozen=True)
class _Piece:
    """A source surface of one direction: triangles ``v[f]`` (their areas and normals, made
    when first asked for: the sampled means need them, the branch and bound of
    :func:`houghcore.assess.converged.hausdorff_bounds` does not),
    ``project(points, normals) -> (images, area scaling)`` onto the model side (the identity,
    or a primitive's projection: NaN where undefined) and ``distance(images)`` to the other
    surface; ``extra`` source points (vertices, feature points) count for the maximum only."""

    v: Points
    f: Faces
    project: Callable
    distance: Callable
    extra: Points

    @cached_property
    def areas(self) -> Float:
        return face_areas(self.v, self.f)

    @cached_property
    def normals(self) -> Points:
        return unit_normals(self.v, self.f)

    def position(self, q: Points) -> Points:
        return self.project(q, np.zeros_like(q))[0]


def _identity(q, nq):
    return q, np.ones(len(q))


def model_pieces(original, vertices, faces, primitives, kept=None):
    """The sources of both directions; with the ``kept`` mask of a simplified model the kept
    faces (zero error both ways) are left out."""
    v0, f0 = as_mesh(original.vertices, original.faces)
    v1, f1 = as_mesh(vertices, faces) if np.size(faces) else (np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    prims = tuple(primitives)
    if not (len(f0) and (len(f1) or prims)):
        raise ValueError("both meshes need faces")
    for p in prims:
        idx = np.asarray(p.faces, np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(f0)):
            raise ValueError(f"a {p.kind} refers to face {int(idx.max())}, the mesh has {len(f0)}")
    other = build_triangles(v1, f1) if len(f1) else None
    whole = build_triangles(v0, f0)
    feats = [surface_kind(p).features(p, v0[f0[np.asarray(p.faces, np.int64)]]) for p in prims]
    src = f0 if kept is None else f0[~kept]
    forward = (
        [_Piece(v0, src, _identity, lambda q: _to_model(q, other, prims), np.concatenate([v0[np.unique(src)], *feats]))]
        if len(src)
        else []
    )
    backward = []
    if len(f1) and kept is None:
        backward.append(_Piece(v1, f1, _identity, lambda q: nearest_faces(whole, q)[0], v1[np.unique(f1)]))
    for prim, extra in zip(prims, feats):
        idx = np.asarray(prim.faces, np.int64)
        if not idx.size:
            continue

        def project(q, nq, prim=prim):
            return surface_kind(prim).project(prim, q, nq)

        backward.append(
            _Piece(
                v0,
                f0[idx],
                project,
                lambda q: nearest_faces(whole, q)[0],
                np.concatenate([v0[np.unique(f0[idx])], extra]),
            )
        )
    return forward, backward


def piece_distance(piece, q, nq=None) -> tuple[Float, Float]:
    """Distances of source points' images (NaN where there is none) and the area scaling."""
    p, jac = piece.project(q, np.zeros_like(q) if nq is None else nq)
    ok = np.isfinite(p).all(axis=1)
    d = np.full(len(q), np.nan)
    d[ok] = piece.distance(p[ok])
    return d, jac


def _side(pieces, n: int, gen) -> SidedError:
    """One direction sampled uniformly by area (``n`` samples split over the pieces by area)."""
    counts = [n] if len(pieces) == 1 else allocate_samples([p.areas.sum() for p in pieces], n)
    parts = []
    for piece, count in zip(pieces, counts):
        if not count or not piece.areas.sum() > 0:
            continue
        q, idx = draw_samples(piece.v, piece.f, piece.areas, count, gen)
        d, jac = piece_distance(piece, q, piece.normals[idx])
        dx, _ = piece_distance(piece, piece.extra)
        w = np.full(count, piece.areas.sum() / count) * jac
        ok, okx = np.isfinite(d), np.isfinite(dx)
        parts.append((np.concatenate([d[ok], dx[okx]]), np.concatenate([w[ok], np.zeros(int(okx.sum()))]), count))
    return _pooled(parts, 0.0)


def compare_pieces(original, pieces, samples, rng) -> ErrorReport:
    n, seed, gen = samples_for(samples, len(original.faces)), sample_rng(rng), np.random.default_rng(rng)
    return ErrorReport(_side(pieces[0], n, gen), _side(pieces[1], n, gen), float(original.diagonal), n, seed, "faces")


__all__ = ["ErrorReport", "PrimitiveError", "SidedError", "compare_meshes", "hausdorff", "model_distance", "warmup"]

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

*Where things live.* The exact distance to a triangle mesh is :mod:`houghcore.closest`; the
patch of each primitive kind (projection, whole-surface samples, feature points, and how to
add a kind) is :mod:`houghcore.patches`; this module samples, measures and reports. The
names of both that were public here are still importable from it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .closest import (_closest, _mesh, _points, _triangles, _Triangles, closest_points_on_triangles,
                      point_to_mesh_distance)
from .patches import REGIONS, SurfacePrimitive, _areas, _count, _draw, _kind, _normals, sample_primitive
from .typed import Faces, Float, Int, Points

#: Default samples per direction: ``clip(SAMPLES_PER_FACE * faces, MIN_SAMPLES, MAX_SAMPLES)``.
MIN_SAMPLES, MAX_SAMPLES, SAMPLES_PER_FACE = 20_000, 500_000, 4
#: Fewest samples a primitive's stratum gets (when the total allows).
MIN_PRIMITIVE_SAMPLES = 1_000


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
        return {"index": self.index, "kind": self.kind, "n_faces": self.n_faces,
                "hausdorff": _num(self.hausdorff), "relative_hausdorff": _num(_rel(self.hausdorff, diagonal)),
                "faces_to_primitive": self.faces_to_primitive.as_dict(diagonal),
                "primitive_to_faces": self.primitive_to_faces.as_dict(diagonal)}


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
        return math.sqrt(0.5 * (self.original_to_model.rms ** 2 + self.model_to_original.rms ** 2))

    @property
    def relative(self) -> dict:
        """``hausdorff``, ``mean`` and ``rms`` as fractions of the bounding-box diagonal."""
        return {k: _rel(getattr(self, k), self.diagonal) for k in ("hausdorff", "mean", "rms")}

    def as_dict(self) -> dict:
        """JSON-ready (NaN -> None)."""
        return {"hausdorff": _num(self.hausdorff), "mean": _num(self.mean), "rms": _num(self.rms),
                "relative": {k: _num(v) for k, v in self.relative.items()}, "diagonal": self.diagonal,
                "n_samples": self.n_samples, "seed": self.seed, "region": self.region,
                "original_to_model": self.original_to_model.as_dict(self.diagonal),
                "model_to_original": self.model_to_original.as_dict(self.diagonal),
                "primitives": [p.as_dict(self.diagonal) for p in self.primitives]}


def _rel(value: float, diagonal: float) -> float:
    return value / diagonal if diagonal > 0 else math.nan


def _num(x: float):
    return float(x) if math.isfinite(x) else None


# -- sampling ---------------------------------------------------------------------------------
def default_samples(n_faces: int) -> int:
    """Samples per direction for a mesh of ``n_faces`` faces."""
    return int(min(MAX_SAMPLES, max(MIN_SAMPLES, SAMPLES_PER_FACE * int(n_faces))))


def surface_samples(vertices, faces, n: int, rng=None) -> tuple[Points, Int]:
    """Area-weighted uniform random points on a triangle mesh.

    Parameters
    ----------
    vertices : (v, 3) float
    faces : (m, 3) int
    n : int
        Number of points.
    rng : None, int or numpy.random.Generator
        Seed (``numpy.random.default_rng(rng)``); the same seed gives the same points.

    Returns
    -------
    points : (n, 3) float64
    face_index : (n,) int64
        The face each point lies on (zero-area faces are never chosen).

    Raises
    ------
    ValueError
        Bad shapes, ``n < 1``, or a surface of zero area.
    """
    v, f = _mesh(vertices, faces)
    return _draw(v, f, _areas(v, f), _count(n), np.random.default_rng(rng))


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
    simplified : houghcore.substitute.Simplified
    """
    p = _points(points)
    return _to_model(p, _triangles(*_mesh(simplified.vertices, simplified.faces))
                     if len(simplified.faces) else None, simplified.primitives)


def _to_model(p: Points, kept: _Triangles | None, primitives) -> Float:
    d = _closest(kept, p)[0] if kept is not None else np.full(len(p), np.inf)
    for prim in primitives:
        d = np.minimum(d, prim.distance(p))
    return d


def _sided(d: Float, w: Float, n_samples: int, zero_area: float = 0.0) -> SidedError:
    total = float(w.sum()) + zero_area
    if not total > 0:
        return SidedError(math.nan, math.nan, math.nan, 0.0, n_samples)
    big = float(d.max()) if d.size else 0.0
    return SidedError(big, float(w @ d) / total, math.sqrt(float(w @ (d * d)) / total), total, n_samples)


def _allocate(areas, n: int) -> list[int]:
    """Stratified sample counts: by area, at least ``MIN_PRIMITIVE_SAMPLES`` (0 for no area)."""
    areas = np.asarray(areas, float)
    total = areas.sum()
    if not total > 0:
        return [0] * len(areas)
    floor = min(MIN_PRIMITIVE_SAMPLES, n)
    return [int(max(floor, round(n * a / total))) if a > 0 else 0 for a in areas]


def _seed(rng):
    return int(rng) if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) else None


def _n_samples(samples, n_faces: int) -> int:
    return default_samples(n_faces) if samples is None else _count(samples)


def hausdorff(original, simplified, *, samples: int | None = None, rng=0, region: str = "faces") -> ErrorReport:
    """Two-sided error between an input mesh and its simplified model.

    Parameters
    ----------
    original : houghcore.mesh.Mesh
    simplified : houghcore.substitute.Simplified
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
    v, f = _mesh(original.vertices, original.faces)
    if not len(f):
        raise ValueError("the original mesh has no faces")
    kept = _check_simplified(v, f, simplified)
    n, seed, gen = _n_samples(samples, len(f)), _seed(rng), np.random.default_rng(rng)
    prims = tuple(simplified.primitives)
    mult = np.zeros(len(f), np.int64)
    for prim in prims:
        mult[np.asarray(prim.faces, np.int64)] += 1
    areas, normals = _areas(v, f), _normals(v, f)
    orphan = np.flatnonzero(~kept & (mult == 0))
    strata = [np.asarray(p.faces, np.int64) for p in prims] + [orphan]
    counts = _allocate([areas[s].sum() for s in strata], n)
    kept_tri = _triangles(v, f[kept]) if kept.any() else None
    whole = _triangles(v, f)
    fwd, bwd, per = [], [], []
    for i, (faces_i, count) in enumerate(zip(strata, counts)):
        prim = prims[i] if i < len(prims) else None
        q, fi = _draw(v, f[faces_i], areas[faces_i], count, gen) if count else (np.zeros((0, 3)), np.zeros(0, int))
        fi = faces_i[fi]
        w = np.full(count, areas[faces_i].sum() / max(count, 1))
        extra = [v[np.unique(f[faces_i])]] + ([_kind(prim).features(prim, v[f[faces_i]])] if prim else [])
        qx = np.concatenate([q, *extra])                             # extra points: for the maximum only
        wx = np.concatenate([w, np.zeros(len(qx) - count)])
        share = np.where(kept[fi], 0.0, 1.0 / np.maximum(mult[fi], 1))  # the global forward: each area once
        fwd.append((_to_model(qx, kept_tri, prims), np.concatenate([w * share, wx[count:]]), count))
        if prim is None:
            continue
        if region == "faces":
            nx = np.concatenate([normals[fi], np.zeros((len(qx) - count, 3))])
            px, jac = _kind(prim).project(prim, qx, nx)
            ok = np.isfinite(px).all(axis=1)
            px, pw, n_back = px[ok], (wx * jac)[ok], count
        else:
            n_back = max(count, min(MIN_PRIMITIVE_SAMPLES, n))
            px, pw = _kind(prim).full(prim, n_back, gen)
        bwd.append((_closest(whole, px)[0], pw, n_back))
        own = _closest(_triangles(v, f[faces_i]), px)[0] if len(faces_i) else np.zeros(0)
        per.append(PrimitiveError(i, prim.kind, len(faces_i), _sided(prim.distance(qx), wx, count),
                                  _sided(own, pw if len(faces_i) else np.zeros(0), n_back)))
    kept_area = float(areas[kept].sum())
    return ErrorReport(_pooled(fwd, kept_area), _pooled(bwd, kept_area), float(original.diagonal), n, seed,
                       region, tuple(per))


def _pooled(parts, zero_area: float) -> SidedError:
    d = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0)
    w = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0)
    return _sided(d, w, sum(p[2] for p in parts), zero_area)


def _check_simplified(v: Points, f: Faces, s) -> np.ndarray:
    """The kept-face mask, after checking that ``s`` keeps faces of this very mesh."""
    kf, kv = np.asarray(s.kept_faces, np.int64), np.asarray(s.kept_vertices, np.int64)
    sv, sf = _mesh(s.vertices, s.faces)
    ok = (len(kf) == len(sf) and len(kv) == len(sv) and (not kf.size or (kf.min() >= 0 and kf.max() < len(f)))
          and (not kv.size or (kv.min() >= 0 and kv.max() < len(v))))
    if not ok or not (np.array_equal(v[kv], sv) and np.array_equal(kv[sf], f[kf])):
        raise ValueError("the simplified model was not made from this mesh (kept faces or vertices differ)")
    for p in s.primitives:
        idx = np.asarray(p.faces, np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= len(f)):
            raise ValueError(f"a {p.kind} refers to face {int(idx.max())}, the mesh has {len(f)}")
    kept = np.zeros(len(f), bool)
    kept[kf] = True
    return kept


def compare_meshes(original, vertices, faces, *, samples: int | None = None, rng=0) -> ErrorReport:
    """Two-sided error between a mesh and another triangle mesh standing for it (a decimation),
    reported as for a simplified model without primitives.

    Parameters
    ----------
    original : houghcore.mesh.Mesh
    vertices : (v, 3) float
    faces : (m, 3) int
        The other mesh, with some area.
    samples, rng
        As in :func:`hausdorff`; default samples from the original's face count.
    """
    v0, f0 = _mesh(original.vertices, original.faces)
    v1, f1 = _mesh(vertices, faces)
    if not (len(f0) and len(f1)):
        raise ValueError("both meshes need faces")
    n, seed, gen = _n_samples(samples, len(f0)), _seed(rng), np.random.default_rng(rng)
    sides = []
    for (va, fa), (vb, fb) in (((v0, f0), (v1, f1)), ((v1, f1), (v0, f0))):
        areas = _areas(va, fa)
        q, _ = _draw(va, fa, areas, n, gen)
        qx = np.concatenate([q, va[np.unique(fa)]])
        w = np.concatenate([np.full(n, areas.sum() / n), np.zeros(len(qx) - n)])
        sides.append(_sided(_closest(_triangles(vb, fb), qx)[0], w, n))
    return ErrorReport(sides[0], sides[1], float(original.diagonal), n, seed, "faces")


__all__ = ["ErrorReport", "PrimitiveError", "SidedError", "SurfacePrimitive", "closest_points_on_triangles",
           "compare_meshes", "default_samples", "hausdorff", "model_distance", "point_to_mesh_distance",
           "sample_primitive", "surface_samples", "warmup"]

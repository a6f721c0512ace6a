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

*Extending.* A new primitive kind needs ``kind``, ``faces`` and ``distance(points)`` (the
:class:`SurfacePrimitive` protocol) plus one :class:`_Kind` entry in ``_KINDS``: projection
of face points onto its surface with the area scaling, uniform samples of its whole
surface, and its feature points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np
from numba import njit, prange

from .typed import Faces, Float, Int, Points

#: Default samples per direction: ``clip(SAMPLES_PER_FACE * faces, MIN_SAMPLES, MAX_SAMPLES)``.
MIN_SAMPLES, MAX_SAMPLES, SAMPLES_PER_FACE = 20_000, 500_000, 4
#: Fewest samples a primitive's stratum gets (when the total allows).
MIN_PRIMITIVE_SAMPLES = 1_000
REGIONS = ("faces", "full")
_LEAF = 4               # triangles per leaf of the bounding-volume hierarchy


class SurfacePrimitive(Protocol):
    """What the error needs of a primitive (:class:`houghcore.primitives.Sphere` is one)."""

    kind: str
    faces: Int

    def distance(self, points) -> Float:
        """(n,) unsigned distance from (n, 3) points to the primitive's surface."""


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


# -- validation and sampling -------------------------------------------------------------------
def default_samples(n_faces: int) -> int:
    """Samples per direction for a mesh of ``n_faces`` faces."""
    return int(min(MAX_SAMPLES, max(MIN_SAMPLES, SAMPLES_PER_FACE * int(n_faces))))


def _points(points) -> Points:
    p = np.asarray(points, dtype=np.float64)
    if p.size == 0:
        return p.reshape(0, 3)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise ValueError(f"points must be a finite (n, 3) array, got shape {p.shape}")
    return p


def _mesh(vertices, faces) -> tuple[Points, Faces]:
    v = _points(vertices)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3) if np.size(faces) == 0 else np.asarray(faces, np.int64)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"face indices must lie in 0..{len(v) - 1}, got {f.min()}..{f.max()}")
    return v, f


def _count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the number of samples must be a positive integer, got {n!r}")
    return int(n)


def _areas(v: Points, f: Faces) -> Float:
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def _normals(v: Points, f: Faces) -> Points:
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def _draw(v: Points, f: Faces, areas: Float, n: int, rng) -> tuple[Points, Int]:
    """``n`` area-uniform points on faces ``f`` (their ``areas`` given) and the face of each."""
    cdf = np.cumsum(areas)
    if not cdf.size or not cdf[-1] > 0:
        raise ValueError("cannot sample a surface of zero area")
    idx = np.minimum(np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right"), len(f) - 1)
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    a = v[f[idx, 0]]
    return a + u[:, :1] * (v[f[idx, 1]] - a) + u[:, 1:] * (v[f[idx, 2]] - a), idx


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


# -- primitives: projection of face points onto the surface, whole surface, feature points -------
@dataclass(frozen=True)
class _Kind:
    """How the error treats one primitive kind.

    project(prim, q, normals) -> (points, area scaling): face points onto the surface (NaN
    where undefined); full(prim, n, rng) -> (points, weights): the whole surface, uniformly;
    features(prim, triangles (k, 3, 3)) -> (k', 3): points of those triangles where the
    distance to the surface may peak inside a face (the vertices are always added).
    """

    project: Callable
    full: Callable
    features: Callable


def _project_sphere(prim, q: Points, normals: Points) -> tuple[Points, Float]:
    """Radial projection onto the sphere and its area scaling ``r^2 |n.(q-c)| / |q-c|^3``."""
    rel = q - prim.center
    dist = np.linalg.norm(rel, axis=1)
    ok = dist > 0
    p = np.full_like(q, np.nan)
    p[ok] = prim.center + rel[ok] * (prim.radius / dist[ok])[:, None]
    jac = np.zeros(len(q))
    jac[ok] = prim.radius ** 2 * np.abs(np.einsum("ij,ij->i", normals[ok], rel[ok])) / dist[ok] ** 3
    return p, jac


def _full_sphere(prim, n: int, rng) -> tuple[Points, Float]:
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return prim.center + prim.radius * d, np.full(n, 4 * math.pi * prim.radius ** 2 / n)


def _sphere_feet(prim, t: Float) -> Points:
    """The point of each triangle nearest the centre: there ``r - |q - c|`` peaks (the other
    extreme, ``|q - c| - r``, peaks at a vertex), so with the vertices the sampled maximum
    of a face against its sphere is exact."""
    return closest_points_on_triangles(t, prim.center)


def _project_cylinder(prim, q: Points, normals: Points) -> tuple[Points, Float]:
    """Radial projection from the axis and its area scaling ``r / rho |n . rho_hat|``; a point
    on the axis or beyond the heights ``h0..h1`` has none."""
    rel = q - prim.axis_point
    t = rel @ prim.axis
    radial = rel - t[:, None] * prim.axis
    rho = np.linalg.norm(radial, axis=1)
    ok = (rho > 0) & (t >= prim.h0) & (t <= prim.h1)
    p = np.full_like(q, np.nan)
    unit = radial[ok] / rho[ok, None]
    p[ok] = prim.axis_point + t[ok, None] * prim.axis + prim.radius * unit
    jac = np.zeros(len(q))
    jac[ok] = prim.radius / rho[ok] * np.abs(np.einsum("ij,ij->i", normals[ok], unit))
    return p, jac


def _full_cylinder(prim, n: int, rng) -> tuple[Points, Float]:
    e = np.eye(3)[np.argmin(np.abs(prim.axis))]
    u = np.cross(prim.axis, e)
    u /= np.linalg.norm(u)
    phi, t = 2 * math.pi * rng.random(n), prim.h0 + (prim.h1 - prim.h0) * rng.random(n)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * np.cross(prim.axis, u)
    area = 2 * math.pi * prim.radius * (prim.h1 - prim.h0)
    return prim.axis_point + t[:, None] * prim.axis + prim.radius * ring, np.full(n, area / n)


def _cylinder_feet(prim, t: Float) -> Points:
    """Each triangle's point nearest the axis segment, by alternating projections (on the
    face: it only raises the sampled maximum towards the true one)."""
    q = t.mean(axis=1)
    for _ in range(4):
        h = np.clip((q - prim.axis_point) @ prim.axis, prim.h0, prim.h1)
        q = closest_points_on_triangles(t, prim.axis_point + h[:, None] * prim.axis)
    return q


def _project_plane(prim, q: Points, normals: Points) -> tuple[Points, Float]:
    """Orthogonal projection and its area scaling ``|n_face . n|`` (the detector's outline is
    the hull of the replaced faces, so their projections lie on the patch)."""
    return q - (q @ prim.normal - prim.offset)[:, None] * prim.normal, np.abs(normals @ prim.normal)


def _full_plane(prim, n: int, rng) -> tuple[Points, Float]:
    if not prim.bounded:
        raise ValueError("an unbounded plane has no finite surface to sample (region='full')")
    v, f = prim.tessellate()
    areas = _areas(v, f)
    return _draw(v, f, areas, n, rng)[0], np.full(n, areas.sum() / n)


def _no_features(prim, t: Float) -> Points:
    """A plane's distance is linear on a face: it peaks at a vertex."""
    return np.zeros((0, 3))


_KINDS = {"sphere": _Kind(_project_sphere, _full_sphere, _sphere_feet),
          "cylinder": _Kind(_project_cylinder, _full_cylinder, _cylinder_feet),
          "plane": _Kind(_project_plane, _full_plane, _no_features)}


def _kind(prim) -> _Kind:
    kind = getattr(prim, "kind", None)
    if kind not in _KINDS:
        raise ValueError(f"no error model for primitive kind {kind!r} (known: {', '.join(_KINDS)})")
    return _KINDS[kind]


def closest_points_on_triangles(triangles, point) -> Points:
    """(k, 3) closest point of each triangle (k, 3, 3) to ``point`` (3,) or (k, 3): Ericson's
    Voronoi regions (*Real-Time Collision Detection*, 5.1.5); zero-area triangles by their edges."""
    t = np.asarray(triangles, dtype=np.float64)
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    p = np.broadcast_to(np.asarray(point, dtype=np.float64), a.shape)
    ab, ac = b - a, c - a
    dot = lambda x, y: np.einsum("ij,ij->i", x, y)  # noqa: E731
    d1, d2, d3, d4 = dot(ab, p - a), dot(ac, p - a), dot(ab, p - b), dot(ac, p - b)
    d5, d6 = dot(ab, p - c), dot(ac, p - c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        s_ab, s_ac, s_bc = d1 / (d1 - d3), d2 / (d2 - d6), (d4 - d3) / ((d4 - d3) + (d5 - d6))
        v, w = vb / (va + vb + vc), vc / (va + vb + vc)
        choices = [a, b, a + s_ab[:, None] * ab, c, a + s_ac[:, None] * ac, b + s_bc[:, None] * (c - b)]
        conditions = [(d1 <= 0) & (d2 <= 0), (d3 >= 0) & (d4 <= d3), (vc <= 0) & (d1 >= 0) & (d3 <= 0),
                      (d6 >= 0) & (d5 <= d6), (vb <= 0) & (d2 >= 0) & (d6 <= 0),
                      (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)]
        out = np.select([m[:, None] for m in conditions], choices, a + v[:, None] * ab + w[:, None] * ac)
    flat = ~(np.linalg.norm(np.cross(ab, ac), axis=1) > 0) | ~np.isfinite(out).all(axis=1)
    if flat.any():                                   # a segment or a point: the nearest edge point
        ends = [(a[flat], b[flat]), (b[flat], c[flat]), (c[flat], a[flat])]
        cands = []
        for x, y in ends:
            e = y - x
            ee = dot(e, e)
            s = np.clip(np.divide(dot(p[flat] - x, e), ee, out=np.zeros_like(ee), where=ee > 0), 0, 1)
            cands.append(x + s[:, None] * e)
        gap = np.stack([np.linalg.norm(q - p[flat], axis=1) for q in cands])
        out[flat] = np.stack(cands)[np.argmin(gap, axis=0), np.arange(flat.sum())]
    return out


def sample_primitive(prim, mesh, n: int, rng=None, *, region: str = "faces") -> tuple[Points, Float]:
    """Points on the part of a primitive's exact surface that stands for its faces.

    Parameters
    ----------
    prim : SurfacePrimitive
        With ``faces``, indices into ``mesh.faces``.
    mesh : houghcore.mesh.Mesh
        The mesh the primitive's faces belong to (``vertices``, ``faces``).
    n : int
    rng : None, int or numpy.random.Generator
    region : {"faces", "full"}
        ``"faces"``: the replaced faces' area is sampled and projected onto the surface (for a
        sphere radially from the centre: exact surface points covering exactly the replaced
        region); ``"full"``: the whole surface, uniformly.

    Returns
    -------
    points : (n', 3) float64
        On the surface; ``n' = n`` except points at a sphere's centre, which are dropped.
    weights : (n',) float64
        Area element of each point; they sum to an estimate of the patch's area.
    """
    if region not in REGIONS:
        raise ValueError(f"region must be one of {REGIONS}, got {region!r}")
    n, rng = _count(n), np.random.default_rng(rng)
    if region == "full":
        return _kind(prim).full(prim, n, rng)
    project = _kind(prim).project
    v, f = _mesh(mesh.vertices, mesh.faces)
    sub = f[np.asarray(prim.faces, np.int64)]
    areas = _areas(v, sub)
    q, idx = _draw(v, sub, areas, n, rng)
    p, jac = project(prim, q, _normals(v, sub)[idx])
    keep = np.isfinite(p).all(axis=1)
    return p[keep], (areas.sum() / n * jac)[keep]


# -- exact point-to-triangle-mesh distance ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Triangles:
    """Triangles in local frames, in the leaf order of a bounding-volume hierarchy.

    ``params`` rows: origin a (3), u (3), w (3), n (3), bx, cx, cy, 1/|ab|^2, 1/|bc|^2, 1/|ca|^2;
    in the orthonormal frame (u, w, n) at ``a`` the triangle is (0, 0), (bx, 0), (cx, cy) with
    ``ab`` its longest edge and cy >= 0, built by Gram-Schmidt from the edges so that it
    represents the triangle to rounding even when it is a sliver, a segment or a point.
    ``faces[i]`` is the input face of row ``i``; ``nodes`` are the hierarchy's arrays
    (first row, end row, left child or -1, right child, box min (3), box max (3)).
    """

    params: Float
    faces: Int
    nodes: tuple


def _frames(t: Float) -> Float:
    """``_Triangles.params`` of triangles ``t`` (m, 3, 3)."""
    edge = np.linalg.norm(t[:, [1, 2, 0]] - t, axis=2)          # |ab|, |bc|, |ca|
    t = np.take_along_axis(t, ((np.argmax(edge, axis=1)[:, None] + np.arange(3)) % 3)[:, :, None], axis=1)
    a, ab, ac = t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]   # ab is now the longest edge
    lab = np.linalg.norm(ab, axis=1)
    u = np.divide(ab, lab[:, None], out=np.tile([1.0, 0.0, 0.0], (len(t), 1)), where=lab[:, None] > 0)
    cx = np.einsum("ij,ij->i", ac, u)
    perp = ac - cx[:, None] * u
    perp -= np.einsum("ij,ij->i", perp, u)[:, None] * u        # twice: orthogonal even for slivers
    cy = np.linalg.norm(perp, axis=1)
    line = cy == 0
    if line.any():                                              # collinear: any plane through the line
        perp[line] = np.cross(u[line], np.eye(3)[np.argmin(np.abs(u[line]), axis=1)])
    w = perp / np.linalg.norm(perp, axis=1, keepdims=True)
    inv = [np.divide(1.0, s2, out=np.zeros_like(s2), where=s2 > 0)
           for s2 in (lab ** 2, (cx - lab) ** 2 + cy ** 2, cx ** 2 + cy ** 2)]
    return np.column_stack([a, u, w, np.cross(u, w), lab, cx, cy, *inv])


def _triangles(v: Points, f: Faces) -> _Triangles:
    t = v[f]
    order, *nodes = _build(np.ascontiguousarray(t.mean(axis=1)), _LEAF)
    rows = t[order]
    lo, hi, left = nodes[0], nodes[1], nodes[2]
    bmin, bmax = _boxes(rows.min(axis=1), rows.max(axis=1), lo, hi, left, nodes[3])
    return _Triangles(np.ascontiguousarray(_frames(rows)), order, (lo, hi, left, nodes[3], bmin, bmax))


def _closest(tri: _Triangles, points: Points) -> tuple[Float, Int]:
    """Exact distance and a closest face of every point."""
    if not len(points):
        return np.zeros(0), np.zeros(0, np.int64)
    d2, row = _query(np.ascontiguousarray(points, dtype=np.float64), tri.params, *tri.nodes)
    return np.sqrt(d2), tri.faces[row]


@njit(cache=True)
def _build(centroids, leaf):
    """Median-split hierarchy over the centroids: the row order and, per node (parents before
    children), its row range ``[lo, hi)`` and children (-1 for a leaf)."""
    m = len(centroids)
    order = np.arange(m)
    cap = 2 * m + 1
    lo, hi = np.zeros(cap, np.int64), np.zeros(cap, np.int64)
    left, right = np.full(cap, -1, np.int64), np.full(cap, -1, np.int64)
    hi[0] = m
    count, node = 1, 0
    while node < count:
        a, b = lo[node], hi[node]
        if b - a > leaf:
            axis, widest = 0, -1.0
            for k in range(3):
                values = centroids[order[a:b], k]
                if values.max() - values.min() > widest:
                    axis, widest = k, values.max() - values.min()
            order[a:b] = order[a:b][np.argsort(centroids[order[a:b], axis], kind="mergesort")]
            mid = (a + b) // 2
            left[node], right[node] = count, count + 1
            lo[count], hi[count], lo[count + 1], hi[count + 1] = a, mid, mid, b
            count += 2
        node += 1
    return order, lo[:count], hi[:count], left[:count], right[:count]


@njit(cache=True)
def _boxes(tmin, tmax, lo, hi, left, right):
    """Bounding box of every node (children come after their parent)."""
    bmin, bmax = np.empty((len(lo), 3)), np.empty((len(lo), 3))
    for node in range(len(lo) - 1, -1, -1):
        for k in range(3):
            if left[node] < 0:
                bmin[node, k], bmax[node, k] = tmin[lo[node]:hi[node], k].min(), tmax[lo[node]:hi[node], k].max()
            else:
                bmin[node, k] = min(bmin[left[node], k], bmin[right[node], k])
                bmax[node, k] = max(bmax[left[node], k], bmax[right[node], k])
    return bmin, bmax


@njit(cache=True, inline="always")
def _box_sq(bmin, bmax, node, x, y, z):
    dx = max(bmin[node, 0] - x, 0.0, x - bmax[node, 0])
    dy = max(bmin[node, 1] - y, 0.0, y - bmax[node, 1])
    dz = max(bmin[node, 2] - z, 0.0, z - bmax[node, 2])
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, inline="always")
def _seg_sq(x, y, x0, y0, ex, ey, inv):
    s = min(max(((x - x0) * ex + (y - y0) * ey) * inv, 0.0), 1.0)
    return (x - x0 - s * ex) ** 2 + (y - y0 - s * ey) ** 2


@njit(cache=True)
def _triangle_sq(t, px, py, pz):
    """Squared distance from a point to the triangle of ``params`` row ``t``: the offset along
    its normal, and in its plane 0 inside the triangle or the nearest of its three edges."""
    dx, dy, dz = px - t[0], py - t[1], pz - t[2]
    x = dx * t[3] + dy * t[4] + dz * t[5]
    y = dx * t[6] + dy * t[7] + dz * t[8]
    z = dx * t[9] + dy * t[10] + dz * t[11]
    bx, cx, cy = t[12], t[13], t[14]
    if cy > 0 and y >= 0 and (cx - bx) * y - cy * (x - bx) >= 0 and cy * x - cx * y >= 0:
        return z * z
    e = min(_seg_sq(x, y, 0.0, 0.0, bx, 0.0, t[15]), _seg_sq(x, y, bx, 0.0, cx - bx, cy, t[16]),
            _seg_sq(x, y, cx, cy, -cx, -cy, t[17]))
    return z * z + e


@njit(cache=True, parallel=True)
def _query(points, params, lo, hi, left, right, bmin, bmax):
    """Depth-first, nearer child first, pruned by box distance: exact nearest triangle row."""
    n = len(points)
    best_sq, best_row = np.empty(n), np.empty(n, np.int64)
    for i in prange(n):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        stack = np.empty(128, np.int64)
        stack[0], top = 0, 1
        best, arg = np.inf, -1
        while top:
            top -= 1
            node = stack[top]
            if _box_sq(bmin, bmax, node, x, y, z) >= best:
                continue
            if left[node] < 0:
                for r in range(lo[node], hi[node]):
                    d = _triangle_sq(params[r], x, y, z)
                    if d < best:
                        best, arg = d, r
                continue
            a, b = left[node], right[node]
            da, db = _box_sq(bmin, bmax, a, x, y, z), _box_sq(bmin, bmax, b, x, y, z)
            if da > db:
                a, b, da, db = b, a, db, da
            if db < best:
                stack[top] = b
                top += 1
            if da < best:
                stack[top] = a
                top += 1
        best_sq[i], best_row[i] = best, arg
    return best_sq, best_row


def point_to_mesh_distance(points, vertices, faces, *, return_faces: bool = False):
    """Exact unsigned distance from points to a triangle mesh (closest point on its triangles).

    Parameters
    ----------
    points : (n, 3) float
    vertices : (v, 3) float
    faces : (m, 3) int
        At least one face; degenerate (zero-area) faces are segments or points.
    return_faces : bool
        Also return the index of a closest face of each point.

    Returns
    -------
    distance : (n,) float64
    face : (n,) int64
        Only with ``return_faces``.

    Notes
    -----
    Each triangle is expressed in a local orthonormal frame (its plane and normal), so the
    distance is the normal offset combined with the exact 2-D distance to the triangle (to
    rounding, slivers and degenerate faces included). A bounding-box hierarchy (median splits
    of the centroids) is searched depth-first, nearer box first, and a box is skipped only
    when it is no nearer than the best triangle so far, so the result is the exact minimum;
    the cost grows with the points' distance from the surface (a point ``D`` away has every
    triangle within about ``sqrt(2 D h)`` of its foot to look at, ``h`` the triangle size).
    Points run in parallel (numba threads); the result does not depend on the thread count.
    """
    p = _points(points)
    v, f = _mesh(vertices, faces)
    if not len(f):
        raise ValueError("the mesh has no faces")
    d, face = _closest(_triangles(v, f), p)
    return (d, face) if return_faces else d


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

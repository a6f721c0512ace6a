"""The patch of a primitive: the part of its exact surface that stands for the faces it
replaces, per primitive kind (sphere, cylinder, plane, cone, torus), and area-uniform sampling of triangles.

Notes
-----
A patch is the projection of the replaced faces onto the primitive's surface (a sphere:
radially from the centre; a cylinder: radially from the axis; a plane: orthogonally; a cone:
orthogonally onto the generator; a torus: from the circle of centres), so it
covers exactly the replaced region; ``region="full"`` takes the whole surface instead. Each
kind gives the projection of face points with its area scaling (so weighted samples of the
patch have the patch's exact means), uniform samples of its whole surface, and the points of
a face where its distance to the surface may peak (:class:`_Kind`); :mod:`houghcore.assess.error`
uses them for the two-sided error.

*Extending.* A new primitive kind needs ``kind``, ``faces`` and ``distance(points)`` (the
:class:`SurfacePrimitive` protocol) plus one :class:`_Kind` entry in ``_KINDS``: projection
of face points onto its surface with the area scaling, uniform samples of its whole
surface, and its feature points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from houghcore.closest import as_mesh, closest_points_on_triangles
from houghcore.typed import Faces, Float, Int, Points

REGIONS = ("faces", "full")


class SurfacePrimitive(Protocol):
    """What the error needs of a primitive (:class:`houghcore.model.primitives.Sphere` is one)."""

    kind: str
    faces: Int

    def distance(self, points) -> Float:
        """(n,) unsigned distance from (n, 3) points to the primitive's surface."""


# -- area-uniform sampling of triangles ---------------------------------------------------------
def sample_count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the number of samples must be a positive integer, got {n!r}")
    return int(n)


def face_areas(v: Points, f: Faces) -> Float:
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def unit_normals(v: Points, f: Faces) -> Points:
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def draw_samples(v: Points, f: Faces, areas: Float, n: int, rng) -> tuple[Points, Int]:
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
    jac[ok] = prim.radius**2 * np.abs(np.einsum("ij,ij->i", normals[ok], rel[ok])) / dist[ok] ** 3
    return p, jac


def _full_sphere(prim, n: int, rng) -> tuple[Points, Float]:
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return prim.center + prim.radius * d, np.full(n, 4 * math.pi * prim.radius**2 / n)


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
    areas = face_areas(v, f)
    return draw_samples(v, f, areas, n, rng)[0], np.full(n, areas.sum() / n)


def _no_features(prim, t: Float) -> Points:
    """A plane's distance is linear on a face: it peaks at a vertex."""
    return np.zeros((0, 3))


def _project_cone(prim, q: Points, normals: Points) -> tuple[Points, Float]:
    """Orthogonal projection onto the generator in the point's axial half-plane and its area
    scaling ``rho_foot / rho |n . n_cone|`` (the circle through the point shrinks to the
    foot's; along the generator lengths are kept); none beyond ``t0..t1`` or on the axis."""
    rel = q - prim.apex
    t = rel @ prim.axis
    radial = rel - t[:, None] * prim.axis
    rho = np.linalg.norm(radial, axis=1)
    c, s = math.cos(prim.half_angle), math.sin(prim.half_angle)
    along = t * c + rho * s
    h = along * c
    ok = (rho > 0) & (h >= prim.t0) & (h <= prim.t1) & (along > 0)
    p = np.full_like(q, np.nan)
    unit = radial[ok] / rho[ok, None]
    p[ok] = prim.apex + h[ok, None] * prim.axis + (along[ok] * s)[:, None] * unit
    n_cone = c * unit - s * prim.axis
    jac = np.zeros(len(q))
    jac[ok] = along[ok] * s / rho[ok] * np.abs(np.einsum("ij,ij->i", normals[ok], n_cone))
    return p, jac


def _full_cone(prim, n: int, rng) -> tuple[Points, Float]:
    """Area-uniform on the frustum: slant distance with density proportional to it."""
    c, s = math.cos(prim.half_angle), math.sin(prim.half_angle)
    s0, s1 = prim.t0 / c, prim.t1 / c
    slant = np.sqrt(s0**2 + rng.random(n) * (s1**2 - s0**2))
    phi = 2 * math.pi * rng.random(n)
    e = np.eye(3)[np.argmin(np.abs(prim.axis))]
    u = np.cross(prim.axis, e)
    u /= np.linalg.norm(u)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * np.cross(prim.axis, u)
    area = math.pi * s * (s1**2 - s0**2)
    return prim.apex + (slant * c)[:, None] * prim.axis + (slant * s)[:, None] * ring, np.full(n, area / n)


def _project_torus(prim, q: Points, normals: Points) -> tuple[Points, Float]:
    """Projection from the circle of centres (the nearest surface point) and its area scaling
    ``r^2 (R + r cos v) / (d^2 rho) |n . n_torus|`` with ``d`` the distance to the circle and
    ``rho`` to the axis; none on the circle or the axis."""
    rel = q - prim.center
    t = rel @ prim.axis
    radial = rel - t[:, None] * prim.axis
    rho = np.linalg.norm(radial, axis=1)
    unit = radial / np.maximum(rho, 1e-300)[:, None]
    spine = prim.center + prim.major_radius * unit
    off = q - spine
    d = np.linalg.norm(off, axis=1)
    ok = (rho > 0) & (d > 0)
    p = np.full_like(q, np.nan)
    dirn = off[ok] / d[ok, None]
    p[ok] = spine[ok] + prim.minor_radius * dirn
    rho_p = np.linalg.norm(p[ok] - prim.center - ((p[ok] - prim.center) @ prim.axis)[:, None] * prim.axis, axis=1)
    jac = np.zeros(len(q))
    jac[ok] = (prim.minor_radius / d[ok]) * (rho_p / rho[ok]) * np.abs(np.einsum("ij,ij->i", normals[ok], dirn))
    return p, jac


def _full_torus(prim, n: int, rng) -> tuple[Points, Float]:
    """Area-uniform on the torus: the tube angle ``v`` by rejection on ``R + r cos v``."""
    big, small = prim.major_radius, prim.minor_radius
    out = np.zeros(0)
    while len(out) < n:
        v = 2 * math.pi * rng.random(2 * n)
        keep = rng.random(2 * n) * (big + small) <= big + small * np.cos(v)
        out = np.concatenate([out, v[keep]])
    v = out[:n]
    phi = 2 * math.pi * rng.random(n)
    e = np.eye(3)[np.argmin(np.abs(prim.axis))]
    u = np.cross(prim.axis, e)
    u /= np.linalg.norm(u)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * np.cross(prim.axis, u)
    pts = prim.center + (big + small * np.cos(v))[:, None] * ring + (small * np.sin(v))[:, None] * prim.axis
    return pts, np.full(n, 4 * math.pi**2 * big * small / n)


#: Barycentric grid (step 1/8) searched for a face's farthest point from a curved surface.
_BARY = np.array([(i / 8, j / 8, 1 - (i + j) / 8) for i in range(9) for j in range(9 - i)])


def _farthest_feet(prim, t: Float) -> Points:
    """The point of each triangle farthest from the surface on a barycentric grid of step 1/8
    (a cone's or torus's distance can peak inside a face, where it bows away from the chord)."""
    if not len(t):
        return np.zeros((0, 3))
    pts = np.einsum("pc,kcx->kpx", _BARY, t)
    d = prim.distance(pts.reshape(-1, 3)).reshape(len(t), -1)
    return pts[np.arange(len(t)), d.argmax(axis=1)]


_KINDS = {
    "sphere": _Kind(_project_sphere, _full_sphere, _sphere_feet),
    "cylinder": _Kind(_project_cylinder, _full_cylinder, _cylinder_feet),
    "plane": _Kind(_project_plane, _full_plane, _no_features),
    "cone": _Kind(_project_cone, _full_cone, _farthest_feet),
    "torus": _Kind(_project_torus, _full_torus, _farthest_feet),
}


def surface_kind(prim) -> _Kind:
    kind = getattr(prim, "kind", None)
    if kind not in _KINDS:
        raise ValueError(f"no error model for primitive kind {kind!r} (known: {', '.join(_KINDS)})")
    return _KINDS[kind]


def sample_primitive(prim, mesh, n: int, rng=None, *, region: str = "faces") -> tuple[Points, Float]:
    """Points on the part of a primitive's exact surface that stands for its faces.

    Parameters
    ----------
    prim : SurfacePrimitive
        With ``faces``, indices into ``mesh.faces``.
    mesh : houghcore.io.load.Mesh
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
    n, rng = sample_count(n), np.random.default_rng(rng)
    if region == "full":
        return surface_kind(prim).full(prim, n, rng)
    project = surface_kind(prim).project
    v, f = as_mesh(mesh.vertices, mesh.faces)
    sub = f[np.asarray(prim.faces, np.int64)]
    areas = face_areas(v, sub)
    q, idx = draw_samples(v, sub, areas, n, rng)
    p, jac = project(prim, q, unit_normals(v, sub)[idx])
    keep = np.isfinite(p).all(axis=1)
    return p[keep], (areas.sum() / n * jac)[keep]


__all__ = ["REGIONS", "SurfacePrimitive", "sample_primitive"]

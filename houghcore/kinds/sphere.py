"""The sphere: ``|x - center| = radius``; its record :class:`Sphere` and its kind :data:`SPHERE`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, vec
from houghcore.kinds._chart import Chart
from houghcore.kinds._record import _Record, _vector
from houghcore.model.frames import frozen_faces, plane_basis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class Sphere(_Record):
    """A sphere substituted for mesh faces.

    Parameters
    ----------
    center : (3,) float64
    radius : float
    faces : (k,) int64
        Indices of the *input* faces the sphere replaces, ascending.
    info : dict
        Detection provenance (votes, cell, paper radius, fit residuals, ...); JSON-ready.
    """

    center: Float
    radius: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "sphere"
    FIELDS = ("center", "radius")

    def __post_init__(self) -> None:
        self._own_info()
        c = np.asarray(self.center, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(c)) and np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"a sphere needs a finite centre and a positive radius, got {c}, {self.radius}")
        c.setflags(write=False)
        f = frozen_faces(self.faces)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "faces", f)

    def numbers(self) -> tuple:
        """``#sphere cx cy cz r``."""
        return (*self.center, self.radius)

    def fields(self) -> dict:
        return {"center": _vector(self.center), "radius": self.radius}

    def tessellate(self, subdivisions: int = 3) -> tuple[Float, Int]:
        """Vertices and faces of an icosphere approximating the sphere."""
        v, f = icosphere(subdivisions, self.radius)
        return v + self.center, f

    def distance(self, points) -> Float:
        """Unsigned distance from points to the sphere surface."""
        p = np.asarray(points, dtype=np.float64)
        return np.abs(np.linalg.norm(p - self.center, axis=-1) - self.radius)

    surface_distance = distance  # the sphere is whole


_A, _B = 0.5257311121191336, 0.85065080835204  # the unit icosahedron's coordinates (trimesh's)
_ICO_V = np.array(
    [[-_A, _B, 0], [_A, _B, 0], [-_A, -_B, 0], [_A, -_B, 0], [0, -_A, _B], [0, _A, _B]]
    + [[0, -_A, -_B], [0, _A, -_B], [_B, 0, -_A], [_B, 0, _A], [-_B, 0, -_A], [-_B, 0, _A]],
    np.float64,
)
_ICO_F = np.array(
    [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2]]
    + [[10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5]]
    + [[2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]],
    np.int64,
)


def icosphere(subdivisions: int, radius: float) -> tuple[Float, Int]:
    """The icosphere of ``trimesh.creation.icosphere`` about the origin, vertex for vertex and
    face for face (a test holds them equal), without importing trimesh (a tenth of a
    second of every run's start): the icosahedron, each round its edges halved (one midpoint
    per edge, in the order of the sorted edges' ``(second, first)`` corners) and every vertex
    pushed out to ``radius``."""
    radius = float(radius)
    v, f = _ICO_V, _ICO_F
    for _ in range(max(int(subdivisions), 1)):  # no subdivision: the icosahedron pushed out once
        if subdivisions > 0:
            e = np.sort(f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
            _, first, inverse = np.unique(e[:, 1] * (len(v) + 1) + e[:, 0], return_index=True, return_inverse=True)
            mid = inverse.reshape(-1, 3) + len(v)
            v = np.vstack((v, v[e[first]].mean(axis=1)))
            f = np.column_stack(
                [f[:, 0], mid[:, 0], mid[:, 2], mid[:, 0], f[:, 1], mid[:, 1]]
                + [mid[:, 2], mid[:, 1], f[:, 2], mid[:, 0], mid[:, 1], mid[:, 2]]
            ).reshape(-1, 3)
        scalar = np.sqrt(np.dot(v**2, [1, 1, 1]))
        v = v + (v / scalar.reshape(-1, 1)) * (radius - scalar).reshape(-1, 1)
    return v, f.copy()


#: How far (``1 - cos`` of the angle) the chart's pole must stay from every loop point: one at
#: the pole would map to infinity, and one beside it to rounding noise.
POLE_GAP = 1e-9


class SphereKind(Kind):
    name = "sphere"
    cap = "spheres"
    from_peaks = True  # the paper's votes
    size_fields = ("radius",)

    def outward(self, prim, points: Points) -> Points:
        return np.asarray(points, np.float64) - prim.center

    def refit(self, prim, which, vertices, faces):
        from houghcore.detectors._common.sphere_fit import fit_sphere_points  # the detector's own fit

        pts = region_points(vertices, faces, which)
        try:
            c, r, _ = fit_sphere_points(pts, init=(prim.center, prim.radius), f_scale=0.01 * prim.radius)
        except ValueError:
            return None
        return replace(prim, center=c, radius=r, faces=which) if np.isfinite(r) and r > 0 else None

    def similar(self, a, b, tol: float) -> bool:
        return bool(
            np.linalg.norm(a.center - b.center) <= max(4 * tol, 0.1 * min(a.radius, b.radius))
            and abs(a.radius - b.radius) <= max(4 * tol, 0.25 * min(a.radius, b.radius))
        )

    def chart(self, prim, loops) -> Chart:
        """The stereographic projection from a pole ``-n`` off the region.

        The pole must lie off the region (then the loops, region on their left, enclose a
        positive area) and as far from every loop as can be, never on one. Candidates: the
        loops' mean direction (a cap), the flattest direction of their points (a band about
        the equator, the wall of a hole through a plate), and each loop's own direction (a
        sphere with holes: the pole in one of them), either sign. A pole on a loop point
        (:data:`POLE_GAP`) maps it to infinity, or to rounding noise: it is no chart.
        """
        probe = loops[0][0]
        pts = np.concatenate(loops) - prim.center
        unit = pts / np.maximum(np.linalg.norm(pts, axis=1, keepdims=True), 1e-300)
        dirs = [
            pts.mean(axis=0),
            np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][-1],
            self.outward(prim, probe[None])[0],
        ] + [(lp - prim.center).mean(axis=0) for lp in loops]
        sizes = np.array([len(lp) for lp in loops])
        nxt = np.arange(len(pts)) + 1
        ends = np.cumsum(sizes) - 1
        nxt[ends] = ends - sizes + 1  # each loop's last point is followed by its first
        cands = [s * d / np.linalg.norm(d) for d in dirs if np.linalg.norm(d) > 1e-9 * prim.radius for s in (1, -1)]
        if not cands:
            raise ValueError("a sphere's loops bound no region on it")
        sign = self._stereographic(prim, probe, cands[0]).sign  # stereographic charts all turn alike
        n = np.array(cands)
        u, v = (np.array(b) for b in zip(*(plane_basis(c) for c in cands)))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a loop point at the pole
            den = 1 + unit @ n.T  # (points, candidates): every candidate's chart of every loop at once
            wu, wv = unit @ u.T / den, sign * (unit @ v.T) / den
            area = 0.5 * np.sum(wu * wv[nxt] - wu[nxt] * wv, axis=0)
        gap = den.min(axis=0)  # 0 where a loop point is at the pole
        ok = np.isfinite(area) & (area > 0) & (gap > POLE_GAP)
        if not ok.any():
            raise ValueError("a sphere's loops bound no region on it")
        return self._stereographic(prim, probe, cands[int(np.argmax(np.where(ok, gap, -np.inf)))], sign)

    def _stereographic(self, prim, probe, n, sign: float | None = None) -> Chart:
        c, r = prim.center, prim.radius
        u, v = plane_basis(n)

        def fwd(x):
            d = x - c
            d = d / np.linalg.norm(d, axis=1, keepdims=True)
            den = 1 + d @ n
            return np.stack([d @ u, d @ v], 1) / den[:, None]

        def inv(w):
            q = (w * w).sum(1)
            xn = (1 - q) / (1 + q)
            return c + r * (
                (2 * w[:, :1] / (1 + q)[:, None]) * u + (2 * w[:, 1:] / (1 + q)[:, None]) * v + xn[:, None] * n
            )

        return Chart(partial(self.outward, prim), fwd, inv, probe, sign=sign)

    def curvature_radius(self, prim, loops) -> float:
        return prim.radius

    def whole(self, prim, segments: int, patch):
        """An icosphere with edges about ``2 pi r / segments``."""
        step = 2 * math.pi / segments
        return prim.tessellate(int(min(7, max(1, math.ceil(math.log2(1.05 / step))))))

    def surface_points(self, prim, loops, target: float, along: float | None = None) -> Points:
        sub = int(min(7, max(1, math.ceil(math.log2(1.05 * prim.radius / target)))))
        return prim.tessellate(sub)[0]

    def preview(self, prim, subdivisions: int):
        return prim.tessellate(subdivisions)

    def project(self, prim, q, normals):
        """Radial projection onto the sphere and its area scaling ``r^2 |n.(q-c)| / |q-c|^3``."""
        rel = q - prim.center
        dist = np.linalg.norm(rel, axis=1)
        ok = dist > 0
        p = np.full_like(q, np.nan)
        p[ok] = prim.center + rel[ok] * (prim.radius / dist[ok])[:, None]
        jac = np.zeros(len(q))
        jac[ok] = prim.radius**2 * np.abs(np.einsum("ij,ij->i", normals[ok], rel[ok])) / dist[ok] ** 3
        return p, jac

    def full(self, prim, n, rng):
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return prim.center + prim.radius * d, np.full(n, 4 * math.pi * prim.radius**2 / n)

    def features(self, prim, triangles):
        """The point of each triangle nearest the centre: there ``r - |q - c|`` peaks (the other
        extreme, ``|q - c| - r``, peaks at a vertex), so with the vertices the sampled maximum
        of a face against its sphere is exact."""
        from houghcore.closest import closest_points_on_triangles

        return closest_points_on_triangles(triangles, prim.center)

    def parse(self, numbers):
        if len(numbers) != 4:
            return None
        return Sphere(np.array(numbers[:3]), numbers[3])

    def count_error(self, count: int) -> str:
        return f"a sphere has 4 numbers, got {count}"

    def describe(self, prim) -> str:
        return f"centre {vec(prim.center)} radius {prim.radius:.6g}"

    def summary(self, prim) -> str:
        return f"r={prim.radius:.4g}"

    def centre(self, prim):
        return prim.center

    def short_description(self, prim) -> str:
        return f"sphere r={prim.radius:.4g}"

    def radius(self, prim) -> float:
        return float(prim.radius)

    def ball(self, prim):
        return prim.center, prim.radius


SPHERE = SphereKind()

__all__ = ["SPHERE", "Sphere", "SphereKind"]

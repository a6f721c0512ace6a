"""The cone: the generators from ``apex`` at ``half_angle`` about ``axis``, between the heights
``t0`` and ``t1`` along the axis; its record :class:`Cone` and its kind :data:`CONE`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, ring_basis, rings, unit, vec
from houghcore.kinds._chart import CHART_SPAN, Chart, axial_angles
from houghcore.kinds._record import _Record, _vector
from houghcore.model.frames import axial, frozen, frozen_faces, plane_basis, ring_mesh, unit_axis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class Cone(_Record):
    """A finite open circular cone (the lateral surface of a frustum) substituted for mesh faces.

    Parameters
    ----------
    apex : (3,) float64
    axis : (3,) float64
        Normalised on construction; points from the apex into the nappe the surface is on.
    half_angle : float
        Radians, ``0 < half_angle < pi / 2``: the angle between the axis and a generator.
    t0, t1 : float
        The surface spans heights ``0 <= t0 <= t <= t1`` along the axis from the apex (radius
        ``t tan(half_angle)`` at height ``t``).
    faces : (k,) int64
        Indices of the *input* faces the cone replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.
    """

    apex: Float
    axis: Float
    half_angle: float
    t0: float
    t1: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "cone"
    FIELDS = ("apex", "axis_direction", "half_angle", "t0", "t1")

    def __post_init__(self) -> None:
        self._own_info()
        p = frozen(self.apex, 3, "a cone's apex")
        a = unit_axis(self.axis, "a cone")
        alpha, t0, t1 = float(self.half_angle), float(self.t0), float(self.t1)
        if not (np.isfinite(alpha) and 0 < alpha < np.pi / 2):
            raise ValueError(f"a cone needs a half-angle in (0, pi/2) radians, got {self.half_angle}")
        if not (np.isfinite(t0) and np.isfinite(t1) and 0 <= t0 <= t1):
            raise ValueError(f"a cone needs finite heights 0 <= t0 <= t1, got {t0}, {t1}")
        for name, value in (
            ("apex", p),
            ("axis", a),
            ("half_angle", alpha),
            ("t0", t0),
            ("t1", t1),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    def radius_at(self, t) -> Float:
        """Radius of the cone at height ``t`` from the apex."""
        return np.asarray(t, np.float64) * np.tan(self.half_angle)

    def numbers(self) -> tuple:
        """``#cone ax ay az dx dy dz half_angle t0 t1``."""
        return (*self.apex, *self.axis, self.half_angle, self.t0, self.t1)

    def fields(self) -> dict:
        return {
            "apex": _vector(self.apex),
            "axis_direction": _vector(self.axis),
            "half_angle": self.half_angle,
            "t0": self.t0,
            "t1": self.t1,
        }

    def tessellate(self, sections: int = 32, rings: int = 4) -> tuple[Float, Int]:
        """Vertices and faces of the open lateral surface between ``t0`` and ``t1``."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        ts = np.linspace(self.t0, self.t1, rings + 1)
        verts = np.concatenate([self.apex + t * self.axis + self.radius_at(t) * e for t in ts])
        return verts, ring_mesh(ts, sections)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the finite open surface (rims included)."""
        t, rho = axial(points, self.apex, self.axis)
        c, s = np.cos(self.half_angle), np.sin(self.half_angle)
        along = np.clip(t * c + rho * s, self.t0 / c, self.t1 / c)  # slant distance of the foot
        return np.hypot(t - along * c, rho - along * s)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the whole nappe (every height from the apex on)."""
        t, rho = axial(points, self.apex, self.axis)
        c, s = np.cos(self.half_angle), np.sin(self.half_angle)
        along = np.maximum(t * c + rho * s, 0.0)
        return np.hypot(t - along * c, rho - along * s)


def _coords(prim, points: Points):
    """Height along the axis from the apex, distance from the axis, and unit radial vectors."""
    d = points - prim.apex
    t = d @ prim.axis
    radial = d - t[:, None] * prim.axis
    return t, np.linalg.norm(radial, axis=1), unit(radial)


def outward_at(points: Points, apex: Float, axis: Float, half_angle: float) -> Points:
    """(n, 3) the outward normal of the cone ``(apex, axis, half_angle)`` at ``points`` (unit up
    to rounding; zero radial part on the axis)."""
    d = np.asarray(points, np.float64) - apex
    radial = d - (d @ axis)[:, None] * axis
    radial = radial / np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
    return np.cos(half_angle) * radial - np.sin(half_angle) * axis


def cosines(frames, apex: Float, axis: Float, half_angle: float, which=None) -> Float:
    """Cosine between each face normal of ``frames`` and the cone's outward normal at its
    centroid (of the faces ``which``, an index or mask, when given)."""
    x = frames.centroids if which is None else frames.centroids[which]
    n = frames.normals if which is None else frames.normals[which]
    return np.einsum("ij,ij->i", n, outward_at(x, apex, axis, half_angle))


class ConeKind(Kind):
    name = "cone"
    cap = "cones"
    size_fields = ("half_angle",)

    def distance(self, prim, points: Points) -> Float:
        """To the whole nappe (the generator half-lines from the apex)."""
        t, rho, _ = _coords(prim, points)
        c, s = np.cos(prim.half_angle), np.sin(prim.half_angle)
        along = t * c + rho * s
        return np.where(along >= 0, np.abs(rho * c - t * s), np.hypot(t, rho))

    def outward(self, prim, points: Points) -> Points:
        return outward_at(points, prim.apex, prim.axis, prim.half_angle)

    def rebuild(self, prim, which, vertices, faces):
        t, rho, _ = _coords(prim, region_points(vertices, faces, which))
        c, s = np.cos(prim.half_angle), np.sin(prim.half_angle)
        h = np.maximum(t * c + rho * s, 0.0) * c  # heights of the feet on the generators
        return replace(prim, t0=float(h.min()), t1=float(h.max()), faces=which)

    def line_floor(self, prim, number_format: str) -> int:
        return 0  # its extent follows the faces: its digits are not known before

    def refit(self, prim, which, vertices, faces):
        from houghcore.detectors.cone.fit import fit_cone_points  # the detector's own fit

        try:
            apex, a, alpha, _ = fit_cone_points(
                region_points(vertices, faces, which), init=(prim.apex, prim.axis, prim.half_angle)
            )
        except (ValueError, np.linalg.LinAlgError):
            return None
        if not (np.all(np.isfinite(apex)) and 0 < alpha < np.pi / 2):
            return None
        return self.rebuild(replace(prim, apex=apex, axis=a, half_angle=alpha), which, vertices, faces)

    def similar(self, a, b, tol: float) -> bool:
        if a.axis @ b.axis < np.cos(np.radians(3.0)) or abs(a.half_angle - b.half_angle) > np.radians(2.0):
            return False
        size = min(a.t1, b.t1) * np.tan(min(a.half_angle, b.half_angle))
        return bool(np.linalg.norm(a.apex - b.apex) <= max(4 * tol, 0.1 * size))

    def chart(self, prim, loops) -> Chart:
        """``s ** (-1 / sin alpha) (cos a, sin a)`` (slant distance from the apex); a slender
        cone is stretched to :data:`CHART_SPAN` (no longer conformal)."""
        s_al, c_al, a, o = math.sin(prim.half_angle), math.cos(prim.half_angle), prim.axis, prim.apex
        s = np.concatenate([(lp - o) @ a for lp in loops]) / c_al
        sref = float(np.sqrt(max(s.min(), 1e-12 * s.max()) * s.max())) if s.max() > 0 else 1.0
        span = math.log(max(s.max(), 1e-300) / max(s.min(), 1e-12 * s.max(), 1e-300))
        k = min(1.0 / s_al, CHART_SPAN / span) if span > 0 else 1.0 / s_al  # a slender cone: not conformal

        def fwd(x):
            ang, t, _, _ = axial_angles(x, o, a)
            rho = (np.maximum(t / c_al, 0) / sref) ** k
            return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

        def inv(w):
            u, v = plane_basis(a)
            ang = np.arctan2(w[:, 1], w[:, 0])
            s = sref * np.hypot(w[:, 0], w[:, 1]) ** (1 / k)
            ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
            return o + (s * c_al)[:, None] * a + (s * s_al)[:, None] * ring

        return Chart(partial(self.outward, prim), fwd, inv, loops[0][0])

    def stretch(self, prim, loops, radius: float) -> float:
        if not loops:
            return 1.0
        h = np.concatenate([(np.asarray(lp) - prim.apex) @ prim.axis for lp in loops])
        return max(1.0, float(np.ptp(h)) / (radius * CHART_SPAN))

    def curvature_radius(self, prim, loops) -> float:
        t = np.concatenate([(lp - prim.apex) @ prim.axis for lp in loops]) if loops else np.array([prim.t1])
        return max(
            float(np.max(t)) * math.tan(prim.half_angle) * 0.25,
            float(np.min(np.maximum(t, 0))) * math.tan(prim.half_angle),
        )

    def whole(self, prim, segments: int, patch):
        step = 2 * math.pi / segments
        return prim.tessellate(
            segments, max(1, math.ceil((prim.t1 - prim.t0) / (step * max(prim.radius_at(prim.t1), 1e-12))))
        )

    def surface_points(self, prim, loops, target: float, along: float | None = None) -> Points:
        t = np.concatenate([(lp - prim.apex) @ prim.axis for lp in loops])
        ts = np.arange(0.5 * target, t.max(), target * math.cos(prim.half_angle))
        return rings(ts * math.tan(prim.half_angle), ts, prim.apex, prim.axis, target)

    def project(self, prim, q, normals):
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

    def full(self, prim, n, rng):
        """Area-uniform on the frustum: slant distance with density proportional to it."""
        c, s = math.cos(prim.half_angle), math.sin(prim.half_angle)
        s0, s1 = prim.t0 / c, prim.t1 / c
        slant = np.sqrt(s0**2 + rng.random(n) * (s1**2 - s0**2))
        phi = 2 * math.pi * rng.random(n)
        u, w = ring_basis(prim.axis)
        ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * w
        area = math.pi * s * (s1**2 - s0**2)
        return prim.apex + (slant * c)[:, None] * prim.axis + (slant * s)[:, None] * ring, np.full(n, area / n)

    def parse(self, numbers):
        if len(numbers) != 9:
            return None
        return Cone(np.array(numbers[0:3]), np.array(numbers[3:6]), numbers[6], numbers[7], numbers[8])

    def describe(self, prim) -> str:
        return (
            f"apex {vec(prim.apex)} direction {vec(prim.axis)} half-angle {math.degrees(prim.half_angle):.6g} deg "
            f"heights {prim.t0:.6g}..{prim.t1:.6g}"
        )

    def summary(self, prim) -> str:
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"half-angle {np.degrees(prim.half_angle):.3g}° axis ({a})"

    def centre(self, prim):
        return prim.apex + 0.5 * (prim.t0 + prim.t1) * prim.axis


CONE = ConeKind()

__all__ = ["CONE", "Cone", "ConeKind", "cosines", "outward_at"]

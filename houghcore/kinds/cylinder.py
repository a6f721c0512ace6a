"""The cylinder: the points at ``radius`` from the axis through ``axis_point`` along ``axis``,
between the heights ``h0`` and ``h1``; its record :class:`Cylinder` and its kind :data:`CYLINDER`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, ring_basis, rings, vec
from houghcore.kinds._chart import CHART_SPAN, Chart, axial_angles
from houghcore.kinds._record import _Record, _vector
from houghcore.model.frames import axial, frozen, frozen_faces, plane_basis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class Cylinder(_Record):
    """A finite open cylinder (the lateral surface only, no caps) substituted for mesh faces.

    Parameters
    ----------
    axis_point : (3,) float64
        A point on the axis; heights are measured from it.
    axis : (3,) float64
        Axis direction; normalised on construction.
    radius : float
    h0, h1 : float
        The surface spans ``axis_point + t * axis`` for ``h0 <= t <= h1`` (``h0 <= h1``).
    faces : (k,) int64
        Indices of the *input* faces the cylinder replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.

    Notes
    -----
    The primitive is the full turn about the axis; a partial cylinder (a fillet) records its
    angular span in ``info["arc"]`` only.
    """

    axis_point: Float
    axis: Float
    radius: float
    h0: float
    h1: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "cylinder"
    FIELDS = ("axis_point", "axis", "radius", "h0", "h1")

    def __post_init__(self) -> None:
        self._own_info()
        p = frozen(self.axis_point, 3, "a cylinder's axis point")
        a = np.array(self.axis, dtype=np.float64).reshape(3)
        na = float(np.linalg.norm(a))
        if not (np.isfinite(na) and na > 0):
            raise ValueError(f"a cylinder needs a non-zero finite axis, got {a}")
        a = frozen(a / na, 3, "a cylinder's axis")
        r, h0, h1 = float(self.radius), float(self.h0), float(self.h1)
        if not (np.isfinite(r) and r > 0):
            raise ValueError(f"a cylinder needs a positive radius, got {self.radius}")
        if not (np.isfinite(h0) and np.isfinite(h1) and h0 <= h1):
            raise ValueError(f"a cylinder needs finite heights h0 <= h1, got {h0}, {h1}")
        for name, value in (
            ("axis_point", p),
            ("axis", a),
            ("radius", r),
            ("h0", h0),
            ("h1", h1),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    @property
    def height(self) -> float:
        return self.h1 - self.h0

    def numbers(self) -> tuple:
        """``#cylinder px py pz dx dy dz r h0 h1``."""
        return (*self.axis_point, *self.axis, self.radius, self.h0, self.h1)

    def fields(self) -> dict:
        return {
            "axis_point": _vector(self.axis_point),
            "axis": _vector(self.axis),
            "radius": self.radius,
            "h0": self.h0,
            "h1": self.h1,
        }

    def tessellate(self, sections: int = 32) -> tuple[Float, Int]:
        """Vertices and faces of the open lateral surface (``sections`` quads, two triangles each)."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        ring = self.radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
        verts = np.concatenate(
            [self.axis_point + self.h0 * self.axis + ring, self.axis_point + self.h1 * self.axis + ring]
        )
        i = np.arange(sections)
        j = (i + 1) % sections
        faces = np.concatenate([np.stack([i, j, sections + j], 1), np.stack([i, sections + j, sections + i], 1)])
        return verts, faces.astype(np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the finite open surface (rims included, no caps)."""
        p = np.asarray(points, dtype=np.float64) - self.axis_point
        t = p @ self.axis
        rho = np.linalg.norm(p - t[..., None] * self.axis, axis=-1)
        dt = t - np.clip(t, self.h0, self.h1)
        return np.hypot(dt, rho - self.radius)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the unbounded surface (whatever the heights)."""
        _, rho = axial(points, self.axis_point, self.axis)
        return np.abs(rho - self.radius)


def _radial(prim, points: Points) -> Points:
    """The component of ``points - axis_point`` across the axis."""
    d = np.asarray(points, np.float64) - prim.axis_point
    return d - (d @ prim.axis)[:, None] * prim.axis


class CylinderKind(Kind):
    name = "cylinder"
    cap = "cylinders"
    size_fields = ("radius",)

    def outward(self, prim, points: Points) -> Points:
        return _radial(prim, points)

    def rebuild(self, prim, which, vertices, faces):
        t = (region_points(vertices, faces, which) - prim.axis_point) @ prim.axis
        return replace(prim, h0=float(t.min()), h1=float(t.max()), faces=which)

    def line_floor(self, prim, number_format: str) -> int:
        return 0  # its heights follow the faces: their digits are not known before

    def refit(self, prim, which, vertices, faces):
        from houghcore.detectors.cylinder.fit import fit_cylinder_points  # the detector's own fit

        pts = region_points(vertices, faces, which)
        try:
            x0, a, r, _ = fit_cylinder_points(
                pts, init=(prim.axis_point, prim.axis, prim.radius), f_scale=0.01 * prim.radius
            )
        except (ValueError, np.linalg.LinAlgError):
            return None
        if not (np.isfinite(r) and r > 0):
            return None
        return self.rebuild(replace(prim, axis_point=x0, axis=a, radius=r), which, vertices, faces)

    def similar(self, a, b, tol: float) -> bool:
        if abs(a.axis @ b.axis) < np.cos(np.radians(3.0)):
            return False
        d = b.axis_point - a.axis_point
        off = np.linalg.norm(d - (d @ a.axis) * a.axis)
        return bool(
            off <= max(4 * tol, 0.1 * min(a.radius, b.radius))
            and abs(a.radius - b.radius) <= max(4 * tol, 0.1 * min(a.radius, b.radius))
        )

    def chart(self, prim, loops) -> Chart:
        """``exp(-h / r) (cos a, sin a)`` (angle about the axis, height): a band is an annulus;
        a long cylinder is stretched to :data:`CHART_SPAN` (no longer conformal)."""
        a, o = prim.axis, prim.axis_point
        h = np.concatenate([(lp - o) @ a for lp in loops])
        hm = 0.5 * float(h.min() + h.max())
        r = prim.radius * max(1.0, float(h.max() - h.min()) / (prim.radius * CHART_SPAN))  # a long part: not conformal

        def fwd(x):
            ang, h, _, _ = axial_angles(x, o, a)
            rho = np.exp(-(h - hm) / r)
            return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

        def inv(w):
            u, v = plane_basis(a)
            ang = np.arctan2(w[:, 1], w[:, 0])
            h = hm - r * np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300))
            return o + h[:, None] * a + prim.radius * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)

        return Chart(partial(self.outward, prim), fwd, inv, loops[0][0])

    def stretch(self, prim, loops, radius: float) -> float:
        if not loops:
            return 1.0
        h = np.concatenate([(np.asarray(lp) - prim.axis_point) @ prim.axis for lp in loops])
        return max(1.0, float(np.ptp(h)) / (radius * CHART_SPAN))

    def curvature_radius(self, prim, loops) -> float:
        return prim.radius

    def surface_points(self, prim, loops, target: float, along: float | None = None) -> Points:
        h = np.concatenate([(lp - prim.axis_point) @ prim.axis for lp in loops])
        if along is None:
            hs = np.arange(h.min() + 0.5 * target, h.max(), target)
        else:  # rows along the axis, its ruling
            n = max(1, math.ceil(float(np.ptp(h)) / along))
            hs = h.min() + (np.arange(n) + 0.5) * float(np.ptp(h)) / n
        return rings(np.full(len(hs), prim.radius), hs, prim.axis_point, prim.axis, target)

    def ruling(self, prim):
        return prim.axis

    def project(self, prim, q, normals):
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

    def full(self, prim, n, rng):
        u, w = ring_basis(prim.axis)
        phi, t = 2 * math.pi * rng.random(n), prim.h0 + (prim.h1 - prim.h0) * rng.random(n)
        ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * w
        area = 2 * math.pi * prim.radius * (prim.h1 - prim.h0)
        return prim.axis_point + t[:, None] * prim.axis + prim.radius * ring, np.full(n, area / n)

    def features(self, prim, triangles):
        """Each triangle's point nearest the axis segment, by alternating projections (on the
        face: it only raises the sampled maximum towards the true one)."""
        from houghcore.closest import closest_points_on_triangles

        q = triangles.mean(axis=1)
        for _ in range(4):
            h = np.clip((q - prim.axis_point) @ prim.axis, prim.h0, prim.h1)
            q = closest_points_on_triangles(triangles, prim.axis_point + h[:, None] * prim.axis)
        return q

    def parse(self, numbers):
        if len(numbers) != 9:
            return None
        return Cylinder(np.array(numbers[0:3]), np.array(numbers[3:6]), numbers[6], numbers[7], numbers[8])

    def describe(self, prim) -> str:
        return (
            f"axis {vec(prim.axis_point)} direction {vec(prim.axis)} radius {prim.radius:.6g} height {prim.height:.6g}"
        )

    def summary(self, prim) -> str:
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"r={prim.radius:.4g} h={prim.height:.4g} axis ({a})"

    def centre(self, prim):
        return prim.axis_point + 0.5 * (prim.h0 + prim.h1) * prim.axis

    def radius(self, prim) -> float:
        return float(prim.radius)

    def drawn(self, prim):
        """48 sections (the record's 32 show their facets in a view)."""
        return prim.tessellate(48)

    def as_json(self, prim) -> dict:
        """With ``axis_direction`` (the axis, as the cone and the torus name theirs) and ``height``."""
        d = prim.as_dict()
        d.update(axis_direction=d["axis"], height=prim.height)
        return d


CYLINDER = CylinderKind()

__all__ = ["CYLINDER", "Cylinder", "CylinderKind"]

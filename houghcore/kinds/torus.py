"""The torus: the points at ``minor_radius`` from the circle of radius ``major_radius`` about
the axis through ``center``; its record :class:`Torus` and its kind :data:`TORUS`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, ring_basis, unit, vec
from houghcore.kinds._chart import CHART_SPAN, Chart, axial_angles, signed_area
from houghcore.kinds._record import _Record, _vector
from houghcore.model.frames import axial, frozen, frozen_faces, plane_basis, ring_mesh, unit_axis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class Torus(_Record):
    """A full torus substituted for mesh faces: the points at ``minor_radius`` from the circle
    of radius ``major_radius`` about the axis through ``center``.

    Parameters
    ----------
    center : (3,) float64
    axis : (3,) float64
        Normalised on construction.
    major_radius, minor_radius : float
        ``R > 0`` (the circle of centres), ``r > 0`` (the tube).
    faces : (k,) int64
        Indices of the *input* faces the torus replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.

    Notes
    -----
    The primitive is the whole torus; a partial one (a fillet, a groove) records the faces it
    replaces only.
    """

    center: Float
    axis: Float
    major_radius: float
    minor_radius: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "torus"
    FIELDS = ("center", "axis_direction", "major_radius", "minor_radius")

    def __post_init__(self) -> None:
        self._own_info()
        c = frozen(self.center, 3, "a torus's centre")
        a = unit_axis(self.axis, "a torus")
        big, small = float(self.major_radius), float(self.minor_radius)
        if not (np.isfinite(big) and big > 0 and np.isfinite(small) and small > 0):
            raise ValueError(f"a torus needs positive radii, got {self.major_radius}, {self.minor_radius}")
        for name, value in (
            ("center", c),
            ("axis", a),
            ("major_radius", big),
            ("minor_radius", small),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    def numbers(self) -> tuple:
        """``#torus cx cy cz dx dy dz R r``."""
        return (*self.center, *self.axis, self.major_radius, self.minor_radius)

    def fields(self) -> dict:
        return {
            "center": _vector(self.center),
            "axis_direction": _vector(self.axis),
            "major_radius": self.major_radius,
            "minor_radius": self.minor_radius,
        }

    def tessellate(self, sections: int = 48, tube: int = 16) -> tuple[Float, Int]:
        """Vertices and faces of the closed surface (``sections`` around the axis, ``tube``
        around the tube)."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        psi = 2 * np.pi * np.arange(tube) / tube
        verts = np.concatenate(
            [
                self.center
                + (self.major_radius + self.minor_radius * np.cos(q)) * e
                + self.minor_radius * np.sin(q) * self.axis
                for q in psi
            ]
        )
        return verts, ring_mesh(psi, sections, closed_rows=True)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the surface."""
        t, rho = axial(points, self.center, self.axis)
        return np.abs(np.hypot(rho - self.major_radius, t) - self.minor_radius)

    surface_distance = distance  # the torus is whole


def outward_at(points: Points, center: Float, axis: Float, major_radius: float) -> Points:
    """(n, 3) from the circle of centres (the spine) of the torus ``(center, axis, major_radius)``
    to ``points``, not normalised: the outward side of the tube."""
    x = np.asarray(points, np.float64)
    d = x - center
    spine = center + major_radius * unit(d - (d @ axis)[:, None] * axis)
    return x - spine


def cosines(frames, center: Float, axis: Float, major_radius: float, which=None) -> Float:
    """Cosine of each face normal of ``frames`` with the torus's normal at its centroid (of the
    faces ``which``, an index or mask, when given)."""
    x = frames.centroids if which is None else frames.centroids[which]
    n = frames.normals if which is None else frames.normals[which]
    return np.einsum("ij,ij->i", n, unit(outward_at(x, center, axis, major_radius)))


def _crosses(turn: Float, cut: float) -> bool:
    """Whether a closed loop whose vertices lie at the angles ``turn`` (radians) runs across
    the angle ``cut``, each edge the shorter way round."""
    step = np.mod(np.roll(turn, -1) - turn + np.pi, 2 * np.pi) - np.pi
    to_cut = np.mod(cut - turn + np.pi, 2 * np.pi) - np.pi
    return bool(np.any(((step > 0) & (to_cut > 0) & (to_cut < step)) | ((step < 0) & (to_cut < 0) & (to_cut > step))))


class TorusKind(Kind):
    name = "torus"
    cap = "tori"
    plural = "tori"
    size_fields = ("major_radius", "minor_radius")

    def distance(self, prim, points: Points) -> Float:
        return prim.distance(points)

    def outward(self, prim, points: Points) -> Points:
        return outward_at(points, prim.center, prim.axis, prim.major_radius)

    def refit(self, prim, which, vertices, faces):
        from houghcore.detectors.torus.fit import fit_torus_points  # the detector's own fit

        try:
            c, a, big, small, _ = fit_torus_points(
                region_points(vertices, faces, which),
                init=(prim.center, prim.axis, prim.major_radius, prim.minor_radius),
            )
        except (ValueError, np.linalg.LinAlgError):
            return None
        if not (np.all(np.isfinite(c)) and big > 0 and small > 0):
            return None
        return replace(prim, center=c, axis=a, major_radius=big, minor_radius=small, faces=which)

    def similar(self, a, b, tol: float) -> bool:
        if abs(a.axis @ b.axis) < np.cos(np.radians(3.0)):
            return False
        small = min(a.minor_radius, b.minor_radius)
        lim = max(4 * tol, 0.1 * small)
        return bool(
            np.linalg.norm(a.center - b.center) <= lim
            and abs(a.major_radius - b.major_radius) <= lim
            and abs(a.minor_radius - b.minor_radius) <= lim
        )

    def chart(self, prim, loops) -> Chart:
        """``exp(sigma(psi)) (cos phi, sin phi)``, the tube angle ``psi`` cut where no loop is,
        on the side of the loops' left; a region that wraps round the tube (a pipe elbow's
        bend, between two of its meridian circles) has no such cut, and its chart is the
        tube's: ``exp(k phi) (cos s(psi), sin s(psi))``, the angle about the axis ``phi`` cut
        where no loop is (an annulus, as a cylinder's band is)."""
        probe = loops[0][0]
        probe_ch = self._chart(prim, probe, 0.0)
        phi_psi = [probe_ch.angles(lp) for lp in loops]
        for coordinate, make in ((1, self._chart), (0, self._tube_chart)):
            turns = [np.mod(pp[coordinate], 2 * np.pi) for pp in phi_psi]
            ang = np.sort(np.concatenate(turns))
            gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * np.pi]]))
            for g in np.argsort(-gaps)[:4]:
                cut = float(ang[g] + 0.5 * gaps[g])
                if any(_crosses(t, cut) for t in turns):
                    continue  # a loop runs across the cut (round the tube: the gap is between its vertices)
                ch = make(prim, probe, cut)
                if sum(signed_area(ch.forward(lp)) for lp in loops) > 0:
                    return ch
        raise ValueError("a torus's loops bound no region on it that does not wrap round both its circles")

    def _tube_chart(self, prim, probe, cut: float) -> Chart:
        """The chart of a region that wraps round the tube, ``phi`` cut at ``cut``: the tube
        angle ``psi`` is the polar angle (by ``sigma``, scaled to a full turn) and ``phi`` the
        log-radius, scaled by ``k`` (conformal, unless the region is so long that the radii
        would span more than :data:`CHART_SPAN`)."""
        big, small, a, o = prim.major_radius, prim.minor_radius, prim.axis, prim.center
        tau = np.linspace(0, 2 * np.pi, 4097)
        dens = small / (big + small * np.cos(tau))
        sigma = np.concatenate([[0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(tau))])
        turn = 2 * np.pi / sigma[-1]  # sigma over a full turn of the tube, to 2 pi
        k = min(turn, CHART_SPAN / (2 * np.pi))

        def angles(x):
            phi, t, _, _ = axial_angles(x, o, a)
            d = x - o
            rho = np.linalg.norm(d - t[:, None] * a, axis=1)
            return np.mod(phi - cut, 2 * np.pi), np.mod(np.arctan2(t, rho - big), 2 * np.pi)

        def fwd(x):
            phi, psi = angles(x)
            e = np.exp(k * (phi - np.pi))
            polar = turn * np.interp(psi, tau, sigma)
            return np.stack([e * np.cos(polar), e * np.sin(polar)], 1)

        def inv(w):
            u, v = plane_basis(a)
            phi = cut + np.pi + np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300)) / k
            psi = np.interp(np.mod(np.arctan2(w[:, 1], w[:, 0]), 2 * np.pi) / turn, sigma, tau)
            ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
            return o + (big + small * np.cos(psi))[:, None] * ring + (small * np.sin(psi))[:, None] * a

        ch = Chart(partial(self.outward, prim), fwd, inv, probe)
        ch.angles = angles
        return ch

    def _chart(self, prim, probe, cut: float) -> Chart:
        big, small, a, o = prim.major_radius, prim.minor_radius, prim.axis, prim.center
        tau = np.linspace(0, 2 * np.pi, 4097)
        dens = small / (big + small * np.cos(cut + tau))
        sigma = np.concatenate([[0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(tau))])

        def angles(x):
            phi, t, u, v = axial_angles(x, o, a)
            d = x - o
            radial = d - t[:, None] * a
            rho = np.linalg.norm(radial, axis=1)
            psi = np.arctan2(t, rho - big)
            return phi, np.mod(psi - cut, 2 * np.pi)

        def fwd(x):
            phi, psi = angles(x)
            e = np.exp(np.interp(psi, tau, sigma))
            return np.stack([e * np.cos(phi), e * np.sin(phi)], 1)

        def inv(w):
            u, v = plane_basis(a)
            phi = np.arctan2(w[:, 1], w[:, 0])
            psi = cut + np.interp(np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300)), sigma, tau)
            ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
            return o + (big + small * np.cos(psi))[:, None] * ring + (small * np.sin(psi))[:, None] * a

        ch = Chart(partial(self.outward, prim), fwd, inv, probe)
        ch.angles = angles
        return ch

    def curvature_radius(self, prim, loops) -> float:
        return prim.minor_radius

    def whole(self, prim, segments: int, patch):
        return prim.tessellate(
            max(8, math.ceil(segments * (prim.major_radius + prim.minor_radius) / prim.minor_radius)), segments
        )

    def surface_points(self, prim, loops, target: float, along: float | None = None) -> Points:
        k = max(3, math.ceil(2 * math.pi * prim.minor_radius / target))
        psi = 2 * np.pi * np.arange(k) / k
        u, v = plane_basis(prim.axis)
        out = []
        for q in psi:
            rad = prim.major_radius + prim.minor_radius * math.cos(q)
            n = max(3, math.ceil(2 * math.pi * rad / target))
            phi = 2 * np.pi * np.arange(n) / n
            out.append(
                prim.center
                + prim.minor_radius * math.sin(q) * prim.axis
                + rad * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
            )
        return np.concatenate(out)

    def project(self, prim, q, normals):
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
        foot = p[ok] - prim.center
        rho_p = np.linalg.norm(foot - (foot @ prim.axis)[:, None] * prim.axis, axis=1)
        jac = np.zeros(len(q))
        jac[ok] = (prim.minor_radius / d[ok]) * (rho_p / rho[ok]) * np.abs(np.einsum("ij,ij->i", normals[ok], dirn))
        return p, jac

    def full(self, prim, n, rng):
        """Area-uniform on the torus: the tube angle ``v`` by rejection on ``R + r cos v``."""
        big, small = prim.major_radius, prim.minor_radius
        out = np.zeros(0)
        while len(out) < n:
            v = 2 * math.pi * rng.random(2 * n)
            keep = rng.random(2 * n) * (big + small) <= big + small * np.cos(v)
            out = np.concatenate([out, v[keep]])
        v = out[:n]
        phi = 2 * math.pi * rng.random(n)
        u, w = ring_basis(prim.axis)
        ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * w
        pts = prim.center + (big + small * np.cos(v))[:, None] * ring + (small * np.sin(v))[:, None] * prim.axis
        return pts, np.full(n, 4 * math.pi**2 * big * small / n)

    def parse(self, numbers):
        if len(numbers) != 8:
            return None
        return Torus(np.array(numbers[0:3]), np.array(numbers[3:6]), numbers[6], numbers[7])

    def describe(self, prim) -> str:
        return (
            f"centre {vec(prim.center)} direction {vec(prim.axis)} "
            f"radii R {prim.major_radius:.6g} r {prim.minor_radius:.6g}"
        )

    def summary(self, prim) -> str:
        return f"R={prim.major_radius:.4g} r={prim.minor_radius:.4g}"

    def centre(self, prim):
        return prim.center


TORUS = TorusKind()

__all__ = ["TORUS", "Torus", "TorusKind", "cosines", "outward_at"]

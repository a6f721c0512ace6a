"""Conformal charts of the primitives' surfaces, in which their boundary loops are polygons.

Each chart keeps the orientation of the primitive's outside and maps the region to a bounded
domain:

- plane: in-plane coordinates;
- cylinder: ``exp(-h / r) (cos a, sin a)`` (angle about the axis, height): a band is an annulus;
- cone: ``s ** (-1 / sin alpha) (cos a, sin a)`` (slant distance from the apex);
- sphere: the stereographic projection from a pole outside the region;
- torus: ``exp(sigma(psi)) (cos phi, sin phi)``, the tube angle ``psi`` cut where no loop is.

A long cylinder or a slender cone is stretched to :data:`CHART_SPAN` (no longer conformal).
For the sphere and the torus, whose charts could hold either side of the loops, the side is
the one on the loops' left (their orientation, :mod:`houghcore.model.loops`).
:mod:`houghcore.model.trimmed` triangulates inside the loops in these charts.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.model.loops import outward
from houghcore.typed import Points

#: Widest range of log-radius a cylinder's chart spans (beyond it the chart is stretched
#: along the axis, no longer conformal: the radii would span more than double precision holds).
CHART_SPAN = 6.0


class Chart:
    """``forward(points) -> (n, 2)`` and ``inverse(w) -> (n, 3)`` of one primitive, made
    orientation-preserving for its outside on construction."""

    #: A torus chart's ``angles(points) -> (phi, psi)`` (set by :func:`_torus_chart` only).
    angles: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

    def __init__(self, prim, forward, inverse, probe, *, sign: float | None = None) -> None:
        self.forward_raw, self.inverse_raw, self.sign = forward, inverse, 1.0
        if sign is not None:  # known already (a sphere's charts all turn alike)
            self.sign = sign
            return
        p = np.asarray(probe, np.float64).reshape(1, 3)
        o = outward(prim, p)[0]
        o = o / np.linalg.norm(o)
        t1, t2 = plane_basis(o)
        eps = 1e-6 * max(1.0, float(np.linalg.norm(p)))
        w0, w1, w2 = forward(p)[0], forward(p + eps * t1)[0], forward(p + eps * t2)[0]
        d1, d2 = w1 - w0, w2 - w0
        if d1[0] * d2[1] - d1[1] * d2[0] < 0:
            self.sign = -1.0

    def forward(self, points) -> np.ndarray:
        w = self.forward_raw(np.asarray(points, np.float64).reshape(-1, 3))
        return w * np.array([1.0, self.sign])

    def inverse(self, w) -> Points:
        return self.inverse_raw(np.asarray(w, np.float64).reshape(-1, 2) * np.array([1.0, self.sign]))


def _axial(points, origin, axis):
    u, v = plane_basis(axis)
    d = np.asarray(points, np.float64) - origin
    return np.arctan2(d @ v, d @ u), d @ axis, u, v


def _plane_chart(p, probe) -> Chart:
    u, v = plane_basis(p.normal)
    c = p.offset * p.normal
    return Chart(p, lambda x: np.stack([(x - c) @ u, (x - c) @ v], 1), lambda w: c + w[:, :1] * u + w[:, 1:] * v, probe)


def _cylinder_chart(p, probe, loops) -> Chart:
    a, o = p.axis, p.axis_point
    h = np.concatenate([(lp - o) @ a for lp in loops])
    hm = 0.5 * float(h.min() + h.max())
    r = p.radius * max(1.0, float(h.max() - h.min()) / (p.radius * CHART_SPAN))  # a long part: not conformal

    def fwd(x):
        ang, h, _, _ = _axial(x, o, a)
        rho = np.exp(-(h - hm) / r)
        return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

    def inv(w):
        u, v = plane_basis(a)
        ang = np.arctan2(w[:, 1], w[:, 0])
        h = hm - r * np.log(np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300))
        return o + h[:, None] * a + p.radius * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)

    return Chart(p, fwd, inv, probe)


def _cone_chart(p, probe, loops) -> Chart:
    s_al, c_al, a, o = math.sin(p.half_angle), math.cos(p.half_angle), p.axis, p.apex
    s = np.concatenate([(lp - o) @ a for lp in loops]) / c_al
    sref = float(np.sqrt(max(s.min(), 1e-12 * s.max()) * s.max())) if s.max() > 0 else 1.0
    span = math.log(max(s.max(), 1e-300) / max(s.min(), 1e-12 * s.max(), 1e-300))
    k = min(1.0 / s_al, CHART_SPAN / span) if span > 0 else 1.0 / s_al  # a slender cone: not conformal

    def fwd(x):
        ang, t, _, _ = _axial(x, o, a)
        rho = (np.maximum(t / c_al, 0) / sref) ** k
        return np.stack([rho * np.cos(ang), rho * np.sin(ang)], 1)

    def inv(w):
        u, v = plane_basis(a)
        ang = np.arctan2(w[:, 1], w[:, 0])
        s = sref * np.hypot(w[:, 0], w[:, 1]) ** (1 / k)
        return o + (s * c_al)[:, None] * a + (s * s_al)[:, None] * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)

    return Chart(p, fwd, inv, probe)


def _sphere_chart(p, probe, n, sign: float | None = None) -> Chart:
    c, r = p.center, p.radius
    u, v = plane_basis(n)

    def fwd(x):
        d = x - c
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        den = 1 + d @ n
        return np.stack([d @ u, d @ v], 1) / den[:, None]

    def inv(w):
        q = (w * w).sum(1)
        xn = (1 - q) / (1 + q)
        return c + r * ((2 * w[:, :1] / (1 + q)[:, None]) * u + (2 * w[:, 1:] / (1 + q)[:, None]) * v + xn[:, None] * n)

    return Chart(p, fwd, inv, probe, sign=sign)


def _torus_chart(p, probe, cut) -> Chart:
    big, small, a, o = p.major_radius, p.minor_radius, p.axis, p.center
    tau = np.linspace(0, 2 * np.pi, 4097)
    dens = small / (big + small * np.cos(cut + tau))
    sigma = np.concatenate([[0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(tau))])

    def angles(x):
        phi, t, u, v = _axial(x, o, a)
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

    ch = Chart(p, fwd, inv, probe)
    ch.angles = angles
    return ch


def signed_area(w) -> float:
    x, y = w[:, 0], w[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def chart(p, loops) -> Chart:
    """The chart of primitive ``p`` for its ``loops`` ((k, 3) each, oriented as written)."""
    probe = loops[0][0]
    k = p.kind
    if k == "plane":
        return _plane_chart(p, probe)
    if k == "cylinder":
        return _cylinder_chart(p, probe, loops)
    if k == "cone":
        return _cone_chart(p, probe, loops)
    if k == "sphere":
        # stereographic from the pole -n: the pole must lie off the region (then the loops,
        # region on their left, enclose a positive area) and as far from every loop as can
        # be. Candidates: the loops' mean direction (a cap), the flattest direction of their
        # points (a band about the equator, the wall of a hole through a plate), and each
        # loop's own direction (a sphere with holes: the pole in one of them), either sign.
        pts = np.concatenate(loops) - p.center
        unit = pts / np.maximum(np.linalg.norm(pts, axis=1, keepdims=True), 1e-300)
        dirs = [
            pts.mean(axis=0),
            np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][-1],
            outward(p, probe[None])[0],
        ] + [(lp - p.center).mean(axis=0) for lp in loops]
        sizes = np.array([len(lp) for lp in loops])
        nxt = np.arange(len(pts)) + 1
        ends = np.cumsum(sizes) - 1
        nxt[ends] = ends - sizes + 1  # each loop's last point is followed by its first
        best, clearance, sign = None, -np.inf, None
        for d in dirs:
            if not np.linalg.norm(d) > 1e-9 * p.radius:
                continue
            for cand in (d / np.linalg.norm(d), -d / np.linalg.norm(d)):
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a loop point at the pole
                    ch = _sphere_chart(p, probe, cand, sign)  # stereographic charts all turn alike
                    sign = ch.sign
                    w = ch.forward(pts + p.center)  # every loop in one pass
                    area = 0.5 * float(np.sum(w[:, 0] * w[nxt, 1] - w[nxt, 0] * w[:, 1]))
                if not (np.isfinite(area) and area > 0):
                    continue
                gap = float(np.min(1 + unit @ cand))  # 0 where a loop point is at the pole
                if gap > clearance:
                    best, clearance = ch, gap
        if best is not None:
            return best
        raise ValueError("a sphere's loops bound no region on it")
    if k == "torus":
        probe_ch = _torus_chart(p, probe, 0.0)
        psi = np.sort(np.concatenate([probe_ch.angles(lp)[1] for lp in loops]))
        gaps = np.diff(np.concatenate([psi, [psi[0] + 2 * np.pi]]))
        for g in np.argsort(-gaps)[:4]:
            cut = float(psi[g] + 0.5 * gaps[g])
            ch = _torus_chart(p, probe, cut)
            if sum(signed_area(ch.forward(lp)) for lp in loops) > 0:
                return ch
        raise ValueError("a torus's loops bound no region on it that does not wrap round the tube")
    raise ValueError(f"cannot tessellate a {k} inside loops")


def curvature_radius(p, loops) -> float:
    """The smallest radius of curvature of the primitive over its loops (inf for a plane)."""
    k = p.kind
    if k == "sphere":
        return p.radius
    if k == "cylinder":
        return p.radius
    if k == "torus":
        return p.minor_radius
    if k == "cone":
        t = np.concatenate([(lp - p.apex) @ p.axis for lp in loops]) if loops else np.array([p.t1])
        return max(
            float(np.max(t)) * math.tan(p.half_angle) * 0.25, float(np.min(np.maximum(t, 0))) * math.tan(p.half_angle)
        )
    return math.inf


__all__ = ["CHART_SPAN", "Chart", "chart", "curvature_radius", "signed_area"]

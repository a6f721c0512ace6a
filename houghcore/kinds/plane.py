"""The plane: ``normal . x = offset``, bounded by its outline (or, in a file, its loops); its
record :class:`Plane` and its kind :data:`PLANE`."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, vec
from houghcore.kinds._chart import Chart
from houghcore.kinds._record import _Record, _vector
from houghcore.model.area import draw_samples, face_areas
from houghcore.model.frames import frozen_faces, plane_basis
from houghcore.typed import Float, Int, Points


@dataclass(frozen=True)
class Plane(_Record):
    """A planar patch substituted for mesh faces: ``normal . x = offset`` inside ``outline``.

    Parameters
    ----------
    normal : (3,) float64
        Normalised on construction; points to the side the replaced faces face.
    offset : float
        Signed distance of the plane from the origin along ``normal``.
    outline : (k, 3) float64, optional
        The patch boundary, a simple polygon in order (the detector stores the convex hull of
        the replaced faces; a plane read back by :func:`houghcore.model.decode.read_simplified` has
        its outer boundary loop, the holes being its other loops), projected onto the plane on
        construction. Empty (the default): the infinite plane. The simplified OBJ writes a
        plane without it, bounded by its ``#loop`` records (:mod:`houghcore.model.loops`).
    faces : (k,) int64
        Indices of the *input* faces the plane replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.
    """

    normal: Float
    offset: float
    outline: Float = field(default_factory=lambda: np.zeros((0, 3)))
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "plane"
    FIELDS = ("normal", "offset", "outline")

    def __post_init__(self) -> None:
        self._own_info()
        n = np.array(self.normal, dtype=np.float64).reshape(3)
        nn = float(np.linalg.norm(n))
        if not (np.isfinite(nn) and nn > 0):
            raise ValueError(f"a plane needs a non-zero finite normal, got {n}")
        n = n / nn
        d = float(self.offset) / nn
        if not np.isfinite(d):
            raise ValueError(f"a plane needs a finite offset, got {self.offset}")
        o = np.array(self.outline, dtype=np.float64).reshape(-1, 3)
        if len(o) and (len(o) < 3 or not np.all(np.isfinite(o))):
            raise ValueError(f"a plane outline needs at least 3 finite points, got {len(o)}")
        o = o - (o @ n - d)[:, None] * n
        n.setflags(write=False)
        o.setflags(write=False)
        for name, value in (("normal", n), ("offset", d), ("outline", o), ("faces", frozen_faces(self.faces))):
            object.__setattr__(self, name, value)

    @property
    def bounded(self) -> bool:
        return len(self.outline) > 0

    def numbers(self) -> tuple:
        """``#plane nx ny nz d``."""
        return (*self.normal, self.offset)

    def obj_line(self, number_format: str = "%.6f") -> str:
        """One OBJ comment line: ``#plane nx ny nz d`` then, when bounded, ``k x1 y1 z1 ... xk yk zk``."""
        line = super().obj_line(number_format)
        if not self.bounded:
            return line
        pts = " ".join(number_format % v for v in self.outline.reshape(-1))
        return f"{line} {len(self.outline)} {pts}"

    def fields(self) -> dict:
        return {"normal": _vector(self.normal), "offset": self.offset, "outline": self.outline.tolist()}

    def tessellate(self, size: float = 1.0) -> tuple[Float, Int]:
        """A fan of the outline (exact for the convex outlines the detector stores); an
        unbounded plane gives a square of side ``size`` about the point nearest the origin."""
        if self.bounded:
            k = len(self.outline)
            i = np.arange(1, k - 1)
            return self.outline.copy(), np.stack([np.zeros(k - 2, np.int64), i, i + 1], 1).astype(np.int64)
        u, v = plane_basis(self.normal)
        c = self.offset * self.normal
        h = 0.5 * size
        verts = np.array([c + h * (sx * u + sy * v) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        return verts, np.array([[0, 1, 2], [0, 2, 3]], np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the patch inside the outline (to the whole plane
        when unbounded)."""
        p = np.asarray(points, dtype=np.float64)
        h = p @ self.normal - self.offset
        if not self.bounded:
            return np.abs(h)
        u, v = plane_basis(self.normal)
        flat = p.reshape(-1, 3)
        q = np.stack([flat @ u, flat @ v], axis=-1)
        poly = np.stack([self.outline @ u, self.outline @ v], axis=-1)
        a, b = poly, np.roll(poly, -1, axis=0)
        out = np.empty(len(q))
        for s in range(0, len(q), 4096):  # (points x edges) in chunks
            x = q[s : s + 4096, None, :]
            ab = b - a
            t = np.clip(np.einsum("pej,ej->pe", x - a, ab) / np.maximum((ab * ab).sum(1), 1e-300), 0, 1)
            edge = np.sqrt(((x - (a + t[..., None] * ab)) ** 2).sum(-1)).min(axis=1)
            ya, yb = a[:, 1], b[:, 1]
            cross = (ya > x[..., 1]) != (yb > x[..., 1])
            xint = a[:, 0] + (x[..., 1] - ya) * (b[:, 0] - a[:, 0]) / np.where(yb == ya, 1.0, yb - ya)
            inside = (np.sum(cross & (x[..., 0] < xint), axis=1) % 2) == 1
            out[s : s + 4096] = np.where(inside, 0.0, edge)
        return np.hypot(h.reshape(-1), out).reshape(h.shape)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the unbounded plane (whatever the outline)."""
        return np.abs(np.asarray(points, dtype=np.float64) @ self.normal - self.offset)


class PlaneKind(Kind):
    name = "plane"
    cap = "planes"
    flat = True
    anchored = True

    def outward(self, prim, points: Points) -> Points:
        return np.broadcast_to(prim.normal, np.shape(points))

    normal = outward  # unit already

    def rebuild(self, prim, which, vertices, faces):
        from houghcore.detectors._common.plane_fit import plane_outline  # the detector's outline of its faces

        outline = plane_outline(region_points(vertices, faces, which), prim.normal, prim.offset)
        return replace(prim, outline=outline, faces=which)

    def refit(self, prim, which, vertices, faces):
        """The plane fitted on the faces of ``which`` whose normals agree with it
        (:func:`houghcore.detectors._common.plane_fit.fit_agreeing`) and rebuilt on those: two candidates of
        one face, one of them holding a fillet's first facet row, merge into the face's plane."""
        from houghcore.detectors._common.plane_fit import fit_agreeing  # the detector's own fit

        got = fit_agreeing(vertices, faces, np.asarray(which, np.int64), prim.normal)
        if got is None:
            return None
        n, d, kept = got
        return self.rebuild(replace(prim, normal=n, offset=d), kept, vertices, faces)

    def agreement(self, prim, which, vertices, faces, frames, max_angle: float):
        """The spread of its faces' normals and their noise
        (:func:`houghcore.detectors._common.plane_fit.plane_agreement`)."""
        from houghcore.detectors._common.plane_fit import plane_agreement

        return plane_agreement(vertices, faces, frames, which, prim.normal, prim.offset, max_angle=max_angle)

    def similar(self, a, b, tol: float) -> bool:
        return bool(a.normal @ b.normal >= np.cos(np.radians(2.0)) and abs(a.offset - b.offset) <= 2 * tol)

    def chart(self, prim, loops) -> Chart:
        """In-plane coordinates."""
        u, v = plane_basis(prim.normal)
        c = prim.offset * prim.normal
        return Chart(
            partial(self.outward, prim),
            lambda x: np.stack([(x - c) @ u, (x - c) @ v], 1),
            lambda w: c + w[:, :1] * u + w[:, 1:] * v,
            loops[0][0],
        )

    def whole(self, prim, segments: int, patch):
        """Its outline's patch (nothing when unbounded)."""
        if not prim.bounded:
            return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
        return patch(prim, [prim.outline], segments)

    def project(self, prim, q, normals):
        """Orthogonal projection and its area scaling ``|n_face . n|`` (the detector's outline is
        the hull of the replaced faces, so their projections lie on the patch)."""
        return q - (q @ prim.normal - prim.offset)[:, None] * prim.normal, np.abs(normals @ prim.normal)

    def full(self, prim, n, rng):
        if not prim.bounded:
            raise ValueError("an unbounded plane has no finite surface to sample (region='full')")
        v, f = prim.tessellate()
        areas = face_areas(v, f)
        return draw_samples(v, f, areas, n, rng)[0], np.full(n, areas.sum() / n)

    def features(self, prim, triangles):
        """A plane's distance is linear on a face: it peaks at a vertex."""
        return np.zeros((0, 3))

    def parse(self, numbers):
        """``nx ny nz d``, then, when bounded, ``k x1 y1 z1 ... xk yk zk``."""
        if len(numbers) == 4:
            return Plane(np.array(numbers[:3]), numbers[3])
        if len(numbers) < 5 or numbers[4] != int(numbers[4]) or len(numbers) != 5 + 3 * int(numbers[4]):
            return None
        return Plane(np.array(numbers[:3]), numbers[3], np.array(numbers[5:]).reshape(-1, 3))

    def line(self, prim, number_format: str) -> str:
        """``#plane nx ny nz d``: without the convex-hull outline (its loops bound it)."""
        if prim.bounded:
            prim = replace(prim, outline=np.zeros((0, 3)))
        return prim.obj_line(number_format)

    def describe(self, prim) -> str:
        return f"normal {vec(prim.normal)} offset {prim.offset:.6g} outline {len(prim.outline)} points"

    def summary(self, prim) -> str:
        n = ", ".join(f"{v:.2f}" for v in prim.normal)
        return f"n=({n}) d={prim.offset:.4g}"

    def centre(self, prim):
        return prim.outline.mean(axis=0) if prim.bounded else prim.offset * prim.normal


PLANE = PlaneKind()

__all__ = ["PLANE", "Plane", "PlaneKind"]

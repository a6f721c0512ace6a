"""The plane: ``normal . x = offset``, bounded by its outline (or, in a file, its loops)."""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import numpy as np

from houghcore.kinds._base import Kind, region_points, vec
from houghcore.kinds._chart import Chart
from houghcore.model.area import draw_samples, face_areas
from houghcore.model.frames import plane_basis
from houghcore.model.primitives import Plane
from houghcore.typed import Points


class PlaneKind(Kind):
    name = "plane"
    cap = "planes"
    flat = True
    anchored = True

    def outward(self, prim, points: Points) -> Points:
        return np.broadcast_to(prim.normal, np.shape(points))

    normal = outward  # unit already

    def rebuild(self, prim, which, vertices, faces):
        from houghcore.detectors.plane import plane_outline  # the detector's outline of its faces

        outline = plane_outline(region_points(vertices, faces, which), prim.normal, prim.offset)
        return replace(prim, outline=outline, faces=which)

    def refit(self, prim, which, vertices, faces):
        """The plane fitted on the faces of ``which`` whose normals agree with it
        (:func:`houghcore.detectors.plane.fit_agreeing`) and rebuilt on those: two candidates of
        one face, one of them holding a fillet's first facet row, merge into the face's plane."""
        from houghcore.detectors.plane import fit_agreeing  # the detector's own fit

        got = fit_agreeing(vertices, faces, np.asarray(which, np.int64), prim.normal)
        if got is None:
            return None
        n, d, kept = got
        return self.rebuild(replace(prim, normal=n, offset=d), kept, vertices, faces)

    def agreement(self, prim, which, vertices, faces, frames, max_angle: float):
        """The spread of its faces' normals and their noise
        (:func:`houghcore.detectors.plane.plane_agreement`)."""
        from houghcore.detectors.plane import plane_agreement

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

__all__ = ["PLANE", "PlaneKind"]

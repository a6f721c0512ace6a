"""The built-in detectors of the engine (:mod:`houghcore.detectors.engine`), registered once each:
each kind's detector runs its finder, in its own module.

- **sphere**: :func:`houghcore.detectors.sphere.propose_spheres` (the paper's Hough transform of
  face-normal lines) at every scale of :func:`sphere_grids` (one cube size when the user
  fixes ``cell_size`` or ``resolution``, as in the paper; else coarse to fine, so a head
  of 30 % of the model and a hole of 2 % come out in one run).
- **cylinder**: :func:`houghcore.detectors.cylinder.detector.find_cylinders` (axis Hough on the direction sphere,
  circle Hough across the axis) over the faces still in the mesh.
- **plane**: :func:`houghcore.detectors.plane.find_planes` (direction and offset Hough).
- **cone**: :func:`houghcore.detectors.cone.detector.find_cones` (axis Hough of normal triples on the direction
  sphere, apex Hough of the normal lines, robust refit).
- **torus**: :func:`houghcore.detectors.torus.detector.find_tori` (tube-radius Hough of the principal curvatures,
  axis Hough of the parallel directions, circle-of-centres Hough of the focal points, refit).

Each proposes primitives with their provenance in ``info``; the engine decides their
regions under the budget, their bytes and their errors.
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors._common.active import on_active
from houghcore.detectors.protocol import Detector

#: Cubes along the longest bounding-box edge of the sphere scales, coarse to fine, when the
#: user fixes neither the cube size nor the resolution.
SPHERE_SCALES = (32, 64, 128)


def sphere_grids(mesh, params) -> list:
    """The accumulator grids of the sphere detector: the one the parameters fix, else one
    per :data:`SPHERE_SCALES`."""
    from dataclasses import replace

    from houghcore.parameters import make_grid

    if params.cell_size is not None or params.resolution is not None:
        return [make_grid(mesh.bounds, params)]
    return [make_grid(mesh.bounds, replace(params, resolution=r)) for r in SPHERE_SCALES]


class SphereDetector(Detector):
    """The paper's votes at every scale of :func:`sphere_grids`, their peaks fitted
    (:func:`houghcore.detectors.sphere.propose_spheres`, which keeps the votes and the fits
    from round to round in the engine's memory of the kind)."""

    kind = "sphere"
    refresh_on_accept = True  # cheap: votes updated, unchanged peaks' fits reused

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.sphere import propose_spheres

        mem = ctx.memory[self.kind]
        return propose_spheres(ctx, active, mem, mem.setdefault("grids", sphere_grids(ctx.mesh, ctx.params)))


class CylinderDetector(Detector):
    kind = "cylinder"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.cylinder.detector import find_cylinders

        facets = ctx.objective == "coverage"  # the frames are facets' (Context.round_frames)
        return on_active(
            lambda *a, **k: [f.cylinder for f in find_cylinders(*a, options=ctx.params.cylinder, facets=facets, **k)],
            ctx,
            active,
            ctx.round_frames(active),
        )


class PlaneDetector(Detector):
    """The planes of the direction and offset Hough (:func:`houghcore.detectors.plane.find_planes`);
    last, with the objective ``coverage``, the flat patches every kind left, however small
    (:meth:`rest`)."""

    kind = "plane"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.plane import find_planes

        return on_active(lambda *a, **k: [f.plane for f in find_planes(*a, options=ctx.params.plane, **k)], ctx, active)

    def rest(self, ctx, active) -> list:
        """The flat patches of the faces no detector's Hough took (:func:`houghcore.detectors.flat.flat_patches`):
        a pocket's short walls, two triangles each."""
        from houghcore.detectors.flat import flat_patches

        return flat_patches(ctx.frames, ctx.adjacency, np.array(active), min_faces=ctx.min_faces)


class ConeDetector(Detector):
    kind = "cone"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.cone.detector import find_cones

        return on_active(
            lambda *a, **k: [
                f.cone for f in find_cones(*a, options=ctx.params.cone, facets=ctx.objective == "coverage", **k)
            ],
            ctx,
            active,
            ctx.round_frames(active),
        )


class TorusDetector(Detector):
    kind = "torus"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.torus.detector import find_tori

        return on_active(
            lambda *a, **k: [f.torus for f in find_tori(*a, options=ctx.params.torus, **k)],
            ctx,
            active,
            ctx.round_frames(active),
        )


#: The built-in detectors, kind -> detector, in the ranking's tie-break order (the kinds'
#: order, :data:`houghcore.kinds.KINDS`).
BUILTIN: dict = {
    d.kind: d for d in (SphereDetector(), CylinderDetector(), PlaneDetector(), ConeDetector(), TorusDetector())
}

__all__ = [
    "BUILTIN",
    "ConeDetector",
    "CylinderDetector",
    "PlaneDetector",
    "SPHERE_SCALES",
    "SphereDetector",
    "TorusDetector",
    "sphere_grids",
]

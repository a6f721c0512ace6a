"""The built-in detectors of the engine (:mod:`houghcore.detectors.engine`), registered once each.

- **sphere**: the paper's Hough transform of face-normal lines. Votes are cast by the faces
  still in the mesh at every scale of :func:`sphere_grids` (one cube size when the user
  fixes ``cell_size`` or ``resolution``, as in the paper; else coarse to fine, so a head
  of 30 % of the model and a hole of 2 % come out in one run); the top peaks of each scale
  are fitted (:func:`houghcore.detectors.sphere.fit_sphere_at_peak`). Peaks that hold no sphere are
  remembered and excluded from later rounds. After each accepted sphere it votes again
  without the faces taken (the votes updated, the fits of unchanged peaks reused).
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

from houghcore.detectors.protocol import Detector
from houghcore.kinds import Sphere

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


def _same_sphere(point, sphere, cell_size: float) -> bool:
    """Is a peak at ``point`` the centre of ``sphere`` seen again (within 3 cubes or r/10)?"""
    return bool(np.linalg.norm(point - sphere.center) <= max(3 * cell_size, 0.1 * sphere.radius))


class SphereDetector(Detector):
    kind = "sphere"
    refresh_on_accept = True  # cheap: votes updated, unchanged peaks' fits reused

    def propose(self, ctx, active) -> list:
        from dataclasses import replace

        mesh, params, mem = ctx.mesh, ctx.params, ctx.memory[self.kind]
        grids = mem.setdefault("grids", sphere_grids(mesh, params))
        out = []
        evidence = mem.setdefault("votes", {})
        for gi, grid in enumerate(grids):
            failed = mem.setdefault(("failed", gi), [])
            excluded = np.array(failed, np.int64).reshape(-1, 3)
            votes = self._votes(mem, gi, grid, ctx, active)
            peaks = votes.find_peaks(
                min_distance=params.min_distance, num_peaks=params.peaks_per_sphere, exclude=excluded
            )
            votes = votes.data  # the dense array, or the sparse votes
            evidence[gi] = (grid, votes, peaks)
            found: list[Sphere] = []
            for cell, v, centre in zip(peaks.cells, peaks.votes, peaks.centers):
                if any(_same_sphere(centre, s, grid.cell_size) for s in found):
                    continue  # split votes of a sphere already fitted
                fit = self._fit(mem, gi, grid, cell, v, ctx, active)
                if fit is None:
                    failed.append(tuple(int(x) for x in cell))
                    continue
                s = fit.sphere
                found.append(s)
                out.append(replace(s, info={**s.info, "cell_size": float(grid.cell_size), "scale": gi}))
        return out

    @staticmethod
    def _votes(mem, gi, grid, ctx, active):
        """The :class:`~houghcore.vote.votes.Votes` of the ``active`` faces (sparse when the dense
        grid does not fit). Dense counts (not area weights) are updated from the last
        round's by taking away the lines of the faces taken since: exact, and a round after
        an acceptance costs the lines it removes, not the whole mesh."""
        from houghcore.vote.votes import Votes, cast_votes

        weighted = ctx.params.area_weighted
        last = mem.setdefault("cast", {}).get(gi)
        if last is not None and not weighted and not last[1].is_sparse and not (active & ~last[0]).any():
            gone = last[0] & ~active
            votes = (
                Votes(grid, last[1].data - cast_votes(ctx.frames, grid, active=gone, sparse=False).data)
                if gone.any()
                else last[1]
            )
        else:
            last = mem["cast"].pop(gi, None)  # let the last votes go before casting anew
            del last
            mem.get("votes", {}).pop(gi, None)  # (sparse votes of a huge grid are large)
            votes = cast_votes(ctx.frames, grid, active=active, area_weighted=weighted)
        mem["cast"][gi] = (np.array(active), votes)
        return votes

    @staticmethod
    def _fit(mem, gi, grid, cell, votes, ctx, active):
        """The peak's sphere; a fit from an earlier round is reused while the peak has the same
        votes and every face it read (the lines near the cube, the faces it took) is still in
        the mesh, so it would come out the same."""
        from houghcore.detectors.sphere import fit_sphere_at_peak

        key = (gi, tuple(int(x) for x in cell))
        cache = mem.setdefault("fits", {})
        hit = cache.get(key)
        if hit is not None and hit[0] == votes and active[hit[2]].all():
            return hit[1]
        fit = fit_sphere_at_peak(
            ctx.vertices, ctx.faces, ctx.frames, grid, cell, votes=votes, active=active, options=ctx.params.sphere
        )
        if fit is not None:
            cache[key] = (votes, fit, np.union1d(fit.candidates, fit.faces))
        return fit


#: A finder runs on the sub-mesh of the faces still in the mesh when they are fewer than this
#: fraction of it (:func:`on_active`).
COMPACT = 0.75


def on_active(find, ctx, active) -> list:
    """The primitives ``find(vertices, faces, frames, active=...)`` returns, run on the
    sub-mesh of the ``active`` faces (their vertices, ascending, and their frames) when they
    are fewer than :data:`COMPACT` of the mesh, their faces numbered in the mesh again.

    The finders read only the active faces (they vote, are fitted and assigned; the local
    frame is their bounding box), in ascending order: on the sub-mesh they see the same
    numbers in the same order and find the same primitives, without the passes over the
    whole mesh each fit and assignment makes (a part's last few hundred faces cost as much
    as its first hundred thousand).
    """
    from houghcore.detectors._common.assign import compact_faces
    from houghcore.model.frames import frozen_faces
    from houghcore.vote.normals import FaceFrames

    active = np.array(active, bool)
    k = int(active.sum())
    if k == 0 or k >= COMPACT * len(active):
        return find(ctx.vertices, ctx.faces, ctx.frames, active=active)
    idx = np.flatnonzero(active)
    used, ff = compact_faces(ctx.faces[idx], len(ctx.vertices))
    fr = ctx.frames
    sub = FaceFrames(fr.centroids[idx], fr.normals[idx], fr.areas[idx], fr.valid[idx])
    out = find(ctx.vertices[used], ff, sub, active=np.ones(len(idx), bool))
    for prim in out:
        object.__setattr__(prim, "faces", frozen_faces(idx[np.asarray(prim.faces, np.int64)]))
    return out


class CylinderDetector(Detector):
    kind = "cylinder"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.cylinder.detector import find_cylinders

        return on_active(
            lambda *a, **k: [f.cylinder for f in find_cylinders(*a, options=ctx.params.cylinder, **k)], ctx, active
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

        return on_active(lambda *a, **k: [f.cone for f in find_cones(*a, options=ctx.params.cone, **k)], ctx, active)


class TorusDetector(Detector):
    kind = "torus"

    def propose(self, ctx, active) -> list:
        from houghcore.detectors.torus.detector import find_tori

        return on_active(lambda *a, **k: [f.torus for f in find_tori(*a, options=ctx.params.torus, **k)], ctx, active)


#: The built-in detectors, kind -> detector, in the ranking's tie-break order (the kinds'
#: order, :data:`houghcore.kinds.KINDS`).
BUILTIN: dict = {
    d.kind: d for d in (SphereDetector(), CylinderDetector(), PlaneDetector(), ConeDetector(), TorusDetector())
}

__all__ = [
    "BUILTIN",
    "COMPACT",
    "ConeDetector",
    "CylinderDetector",
    "PlaneDetector",
    "SPHERE_SCALES",
    "SphereDetector",
    "TorusDetector",
    "on_active",
    "sphere_grids",
]

"""The assignment / refit rounds of a cylinder seed (:func:`refine_cylinder`): each round
measures a robust tolerance and a normal angle on the faces assigned, takes the faces within
them (:func:`~houghcore.detectors._common.assign.assign_faces`), then refits the cylinder to
their vertices weighted by the area each stands for; the result is a :class:`Refined`.

Notes
-----
Inputs are in the detector's local units (:mod:`houghcore.detectors._inputs`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.assign import (
    MAD_TO_SIGMA,
    assign_faces,
    orientation,
    quantile,
    vertex_areas,
    weighted_median,
)
from houghcore.detectors.cylinder._kernels import cylinder_terms
from houghcore.detectors.cylinder.fit import fit_cylinder_points
from houghcore.typed import Float, Int


@dataclass(frozen=True)
class Refined:
    """A cylinder and its faces after the assignment / refit rounds (local units).

    Attributes
    ----------
    point : (3,) float64
        A point on the axis.
    axis : (3,) float64
        Unit axis direction.
    radius : float
    faces : (k,) int64
        The faces assigned to it.
    tolerance : float
        The last round's distance tolerance.
    max_angle : float
        The last round's normal angle bound, degrees.
    orientation : int
        +1 the faces face outwards, -1 inwards, 0 mixed.
    """

    point: Float
    axis: Float
    radius: float
    faces: Int = field(repr=False)
    tolerance: float
    max_angle: float
    orientation: int


def refine_cylinder(v, f, frames, alive, seed, x0, a, r, opt, max_r, peak=None) -> Refined | None:
    """Alternate assignment and refit (local units); ``None`` when the fit leaves the scene,
    or the axis peak ``peak`` (a refit whose axis turns past ``peak_separation`` from it is
    abandoned at once: it is about another axis, and the search there will find it)."""
    assigned, tol, angle, sign = seed, 0.0, opt.max_angle, 0
    used, vw = vertex_areas(f, assigned, frames.areas, len(v))  # of ``assigned``, kept up to date
    min_cos = np.cos(np.radians(opt.peak_separation))
    for it in range(opt.iterations):
        if not (np.all(np.isfinite(x0)) and np.isfinite(r) and 0 < r <= max_r):
            return None
        if peak is not None and abs(float(a @ peak)) < min_cos:
            return None
        res, cos = cylinder_terms(v, frames.centroids, frames.normals, x0, a, r)  # numba, one pass
        sigma = MAD_TO_SIGMA * weighted_median(np.abs(res[used]), vw)
        tol = max(opt.tolerance_sigmas * sigma, opt.min_tolerance * r)
        if tol > opt.max_tolerance * r:
            return None  # the faces are no cylinder of this radius
        ok = assigned[frames.valid[assigned]]
        sign = orientation(cos[ok], frames.areas[ok])
        ang = np.degrees(np.arccos(np.clip(sign * cos[ok] if sign else np.abs(cos[ok]), -1, 1)))
        angle = float(np.clip(1.5 * quantile(ang, 0.9), opt.min_angle, opt.max_angle)) if len(ang) else opt.max_angle
        new = assign_faces(
            res, f, frames, cos, tolerance=tol, max_angle=angle, sign=sign, allowed=alive, min_patch=opt.min_patch
        )
        if len(new) < opt.min_faces:
            return None
        converged = np.array_equal(new, assigned)
        assigned = new
        if converged or it == opt.iterations - 1:
            break
        try:
            used, vw = vertex_areas(f, assigned, frames.areas, len(v))  # also the next round's
            x0, a, r, _ = fit_cylinder_points(v[used], init=(x0, a, r), weights=vw, f_scale=max(tol, 1e-12))
        except ValueError:
            return None
    return Refined(x0, a, r, assigned, tol, angle, sign)

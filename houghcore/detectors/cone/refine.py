"""The assignment / refit rounds of a cone seed (:func:`refine_cone`): the faces near the
fitted cone first, then rounds of reassignment (:func:`houghcore.detectors._axial_fit.reassign`)
and refit to the assigned faces' vertices, weighted by the area each stands for; the result is
a :class:`Refined`.

Notes
-----
Inputs are in the detector's local units (:mod:`houghcore.detectors._inputs`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._axial_fit import cosines_near, reassign
from houghcore.detectors._common.assign import vertex_areas
from houghcore.detectors.cone.fit import cone_residuals, fit_cone_points
from houghcore.kinds.cone import cosines as cone_cosines
from houghcore.typed import Float, Int


@dataclass(frozen=True)
class Refined:
    """A cone and its faces after the assignment / refit rounds (local units).

    Attributes
    ----------
    apex : (3,) float64
    axis : (3,) float64
        Unit axis direction, opening to the faces' nappe.
    half_angle : float
        Radians.
    faces : (k,) int64
        The faces assigned to it.
    tolerance : float
        The last round's distance tolerance.
    size : float
        The faces' mean radius about the axis (the length the tolerances scale).
    """

    apex: Float
    axis: Float
    half_angle: float
    faces: Int = field(repr=False)
    tolerance: float
    size: float


def refine_cone(v, ff, loc, alive, apex, a, alpha, opt):
    """Tolerance and faces of the cone (local units), alternating with the refit: a
    :class:`Refined`, or None when the faces are no cone."""
    assigned = None
    tol = 0.0
    for it in range(4):
        res = cone_residuals(v, apex, a, alpha)
        if assigned is None:
            close = np.flatnonzero(alive & loc.valid & (np.abs(res) <= 0.02)[ff].all(axis=1))
            sel = close[np.abs(cone_cosines(loc, apex, a, alpha, close)) >= np.cos(np.radians(opt.max_normal))]
            if len(sel) < opt.min_faces:
                return None
            assigned = sel
        used, vw = vertex_areas(ff, assigned, loc.areas, len(v))
        t = (v[used] - apex) @ a
        size = float(np.average(t, weights=vw)) * np.tan(alpha)
        if not size > 0:
            return None
        cos = cosines_near(res, ff, alive, assigned, opt.max_tolerance * size, cone_cosines, loc, apex, a, alpha)
        got = reassign(res, used, vw, size, cos, assigned, ff, loc, alive, opt)
        if got is None:
            return None  # the faces are no cone
        new, tol = got
        done = np.array_equal(new, assigned)
        assigned = new
        if done or it == 3:
            break
        used, vw = vertex_areas(ff, assigned, loc.areas, len(v))
        apex, a, alpha, _ = fit_cone_points(
            v[used], init=(apex, a, alpha), weights=vw, f_scale=max(tol, 1e-9), max_points=5000
        )
        if not np.radians(opt.min_angle) <= alpha <= np.radians(opt.max_angle):
            return None
    assert assigned is not None  # the first round assigns or returns
    return Refined(apex, a, alpha, assigned, tol, size)

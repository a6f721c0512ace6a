"""The refit / assignment rounds of a torus seed (:func:`refine_torus`): each round refits the
torus to the assigned faces' vertices, weighted by the area each stands for, then reassigns the
faces near it (:func:`houghcore.detectors._axial_fit.reassign`); the result is a :class:`Refined`.

Notes
-----
Inputs are in the detector's local units (:mod:`houghcore.detectors._inputs`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._axial_fit import cosines_near, reassign
from houghcore.detectors._common.assign import vertex_areas
from houghcore.detectors.torus.fit import fit_torus_points, torus_residuals
from houghcore.kinds.torus import cosines as torus_cosines
from houghcore.typed import Float, Int


@dataclass(frozen=True)
class Refined:
    """A torus and its faces after the refit / assignment rounds (local units).

    Attributes
    ----------
    center : (3,) float64
    axis : (3,) float64
        Unit axis direction.
    major, minor : float
        The radius of the circle of tube centres and the tube radius.
    faces : (k,) int64
        The faces assigned to it.
    tolerance : float
        The last round's distance tolerance.
    """

    center: Float
    axis: Float
    major: float
    minor: float
    faces: Int = field(repr=False)
    tolerance: float


#: Vertices (an even stride) each refit of the detection rounds uses, at most: seven
#: parameters are settled by a few thousand points, and scipy's trust region factors the
#: whole Jacobian (an SVD) at every evaluation; the cone step does the same.
FIT_POINTS = 5000


def refine_torus(v, ff, loc, alive, seed, c, a, big, small, opt) -> Refined | None:
    """Alternate refit and assignment (local units); None when the faces are no torus."""
    assigned = seed
    tol = 0.0
    for _ in range(5):
        used, vw = vertex_areas(ff, assigned, loc.areas, len(v))
        c, a, big, small, _ = fit_torus_points(
            v[used], init=(c, a, big, small), weights=vw, f_scale=max(tol, 0.01 * small), max_points=FIT_POINTS
        )
        if not (np.all(np.isfinite(c)) and small > 0 and big >= opt.min_major * small and big < 2.0):
            return None
        res = torus_residuals(v, c, a, big, small)
        cos = cosines_near(res, ff, alive, assigned, opt.max_tolerance * small, torus_cosines, loc, c, a, big)
        got = reassign(res, used, vw, small, cos, assigned, ff, loc, alive, opt)
        if got is None:
            return None  # the faces are no torus of this tube
        new, tol = got
        done = np.array_equal(new, assigned)
        assigned = new
        if done:
            break
    return Refined(c, a, big, small, assigned, tol)

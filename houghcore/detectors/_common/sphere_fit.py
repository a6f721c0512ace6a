"""The geometric least-squares sphere through points (:func:`fit_sphere_points`): the sphere
step's refit, and the test the cylinder, cone and torus gates make that no sphere explains
their faces as well (spheres are the sphere step's).
"""

from __future__ import annotations

import numpy as np

from houghcore.detectors import _sphere_kernels as K
from houghcore.typed import Float, Points


def fit_sphere_points(
    points: Points,
    *,
    init: tuple[Float, float] | None = None,
    f_scale: float | None = None,
    max_points: int = 200_000,
    iterations: int = 50,
) -> tuple[Float, float, float]:
    """Geometric least-squares sphere through points: ``(center, radius, rms)``.

    An algebraic (Kasa) fit, or ``init``, seeds a robust Gauss-Newton refinement of the
    distances ``|p - c| - r`` (iteratively reweighted with the soft-L1 loss of scale
    ``f_scale``). Coordinates are centred and scaled first, so the fit is the same in any unit
    and far from the origin. More than ``max_points`` points are thinned by a fixed stride.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 4:
        raise ValueError(f"a sphere fit needs at least 4 points, got {len(p)}")
    if len(p) > max_points:
        p = p[:: int(np.ceil(len(p) / max_points))]
    mid = p.mean(axis=0)
    q = p - mid
    unit = float(np.sqrt((q * q).sum(axis=1).mean())) or 1.0
    q /= unit
    if init is None:
        A = np.column_stack([2 * q, np.ones(len(q))])
        sol, *_ = np.linalg.lstsq(A, (q * q).sum(axis=1), rcond=None)
        c = sol[:3]
        r = float(np.sqrt(max(sol[3] + c @ c, 1e-12)))
    else:
        c = (np.asarray(init[0], dtype=np.float64) - mid) / unit
        r = float(init[1]) / unit
    fs = 1e-2 * r if f_scale is None else max(f_scale / unit, 1e-9 * r)
    # soft-L1 IRLS Gauss-Newton on |q - c| - r until a step is below 1e-10 (coordinates are
    # scaled to about 1), all rounds in one compiled call
    c, r = K.sphere_fit(q, c, r, fs, iterations)
    r = abs(r)
    res = np.linalg.norm(q - c, axis=1) - r
    rms = float(np.sqrt(np.mean(res**2))) * unit
    return c * unit + mid, r * unit, rms

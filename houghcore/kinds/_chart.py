"""The chart a kind's surface is tessellated in: a map to the plane that keeps the orientation
of the surface's outside (each kind's ``chart`` builds one, :mod:`houghcore.model.charts`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.typed import Points

#: Widest range of log-radius a cylinder's chart spans (beyond it the chart is stretched
#: along the axis, no longer conformal: the radii would span more than double precision holds).
CHART_SPAN = 6.0


class Chart:
    """``forward(points) -> (n, 2)`` and ``inverse(w) -> (n, 3)`` of one primitive, made
    orientation-preserving for its outside (``outward(points) -> (n, 3)``, at ``probe``) on
    construction."""

    #: A torus chart's ``angles(points) -> (phi, psi)`` (set by the torus kind only).
    angles: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

    def __init__(self, outward, forward, inverse, probe, *, sign: float | None = None) -> None:
        self.forward_raw, self.inverse_raw, self.sign = forward, inverse, 1.0
        if sign is not None:  # known already (a sphere's charts all turn alike)
            self.sign = sign
            return
        p = np.asarray(probe, np.float64).reshape(1, 3)
        o = outward(p)[0]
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


def axial_angles(points, origin, axis):
    """Angle about ``axis`` (in its :func:`plane_basis`), height along it from ``origin``, and
    the basis ``u, v``."""
    u, v = plane_basis(axis)
    d = np.asarray(points, np.float64) - origin
    return np.arctan2(d @ v, d @ u), d @ axis, u, v


def signed_area(w) -> float:
    x, y = w[:, 0], w[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


__all__ = ["CHART_SPAN", "Chart", "axial_angles", "signed_area"]

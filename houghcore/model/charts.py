"""Conformal charts of the primitives' surfaces, in which their boundary loops are polygons.

Each chart keeps the orientation of the primitive's outside and maps the region to a bounded
domain; each kind builds its own (:meth:`houghcore.kinds._base.Kind.chart`):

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

from houghcore.kinds import KINDS
from houghcore.kinds._chart import CHART_SPAN, Chart, signed_area


def chart(p, loops) -> Chart:
    """The chart of primitive ``p`` for its ``loops`` ((k, 3) each, oriented as written)."""
    kind = KINDS.get(p.kind)
    if kind is None:
        raise ValueError(f"cannot tessellate a {p.kind} inside loops")
    return kind.chart(p, loops)


def curvature_radius(p, loops) -> float:
    """The smallest radius of curvature of the primitive over its loops (inf for a plane)."""
    return KINDS[p.kind].curvature_radius(p, loops)


__all__ = ["CHART_SPAN", "Chart", "chart", "curvature_radius", "signed_area"]

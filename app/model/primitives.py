"""What the lists and the 3-D view show of a primitive: its surface to draw, a one-line summary,
its centre. Pure functions of a primitive record of :mod:`houghcore.kinds` (no Qt)."""

from __future__ import annotations

import numpy as np

from houghcore.kinds import KINDS, kind_of


def from_peaks(kind: str) -> bool:
    """Are the candidates of ``kind`` (a kind's name, or the selector's "all") the peaks of the
    paper's vote accumulator, with their cells, votes and radius criterion
    (:attr:`houghcore.kinds.Kind.from_peaks`: the sphere's)?"""
    known = KINDS.get(kind)
    return known is not None and known.from_peaks


def ball(prim):
    """``(centre, radius)`` of a primitive drawn whole as a ball (a sphere), else None: its
    kind's :meth:`houghcore.kinds.Kind.ball`."""
    return kind_of(prim).ball(prim)


def surface(prim):
    """``(vertices, faces)`` to draw a primitive other than a ball (a cylinder open and
    tessellated, a plane patch, a cone's frustum, a torus): its kind's
    :meth:`houghcore.kinds.Kind.drawn`."""
    return kind_of(prim).drawn(prim)


def trimmed_surface(prim, vertices, faces):
    """``(vertices, faces)`` of what the written file holds of a primitive: its surface inside
    the boundary loops of its region (on the working vertices and faces of
    :func:`houghcore.io.objsize.working_parts`), as ``houghcore decode`` rebuilds it. A
    fillet's cylinder is then its quarter turn, not the whole cylinder; a torus its corner.
    The whole surface (:func:`surface`) when the loops cannot be triangulated."""
    from houghcore.model.decode import DEFAULT_SEGMENTS
    from houghcore.model.loops import primitive_loops
    from houghcore.model.trimmed import patch

    v = np.asarray(vertices, np.float64)
    loops = primitive_loops(prim, v, faces)
    if not loops:
        return surface(prim)
    try:
        return patch(prim, [v[lp] for lp in loops], DEFAULT_SEGMENTS)
    except ValueError:
        return surface(prim)


def summary(prim) -> str:
    """A primitive's parameters in one short line: its kind's."""
    kind = KINDS.get(prim.kind)
    return kind.summary(prim) if kind is not None else prim.obj_line("%.4g")


def center_of(prim) -> tuple:
    """A point to centre a view of the primitive on: its kind's."""
    kind = KINDS.get(prim.kind)
    c = kind.centre(prim) if kind is not None else np.asarray(prim.tessellate()[0]).mean(axis=0)
    return tuple(float(v) for v in np.asarray(c))

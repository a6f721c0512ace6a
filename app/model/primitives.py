"""What the lists and the 3-D view show of a primitive: its surface to draw, a one-line summary,
its centre. Pure functions of a :mod:`houghcore.model.primitives` object (no Qt)."""

from __future__ import annotations

import numpy as np


def surface(prim):
    """``(vertices, faces)`` to draw a primitive other than a sphere (a cylinder open and
    tessellated, a plane patch, a cone's frustum, a torus)."""
    if prim.kind == "cylinder":
        return prim.tessellate(48)
    return prim.tessellate()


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
    """A primitive's parameters in one short line."""
    if prim.kind == "sphere":
        return f"r={prim.radius:.4g}"
    if prim.kind == "cylinder":
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"r={prim.radius:.4g} h={prim.height:.4g} axis ({a})"
    if prim.kind == "plane":
        n = ", ".join(f"{v:.2f}" for v in prim.normal)
        return f"n=({n}) d={prim.offset:.4g}"
    if prim.kind == "cone":
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"half-angle {np.degrees(prim.half_angle):.3g}° axis ({a})"
    if prim.kind == "torus":
        return f"R={prim.major_radius:.4g} r={prim.minor_radius:.4g}"
    return prim.obj_line("%.4g")


def center_of(prim) -> tuple:
    if prim.kind == "sphere":
        c = prim.center
    elif prim.kind == "cylinder":
        c = prim.axis_point + 0.5 * (prim.h0 + prim.h1) * prim.axis
    elif prim.kind == "plane":
        c = prim.outline.mean(axis=0) if prim.bounded else prim.offset * prim.normal
    elif prim.kind == "cone":
        c = prim.apex + 0.5 * (prim.t0 + prim.t1) * prim.axis
    elif prim.kind == "torus":
        c = prim.center
    else:
        c = np.asarray(prim.tessellate()[0]).mean(axis=0)
    return tuple(float(v) for v in np.asarray(c))

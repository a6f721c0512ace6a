"""One module per kind of surface, and the table they register in.

Everything the rest of the code asks of a sphere, a cylinder, a plane, a cone or a torus lives
in that kind's module, as one :class:`houghcore.kinds._base.Kind` object (CGAL's
``Shape_base``): its distance, normal and outward side, its region geometry (rebuild, refit,
similarity), its chart and tessellation, its error patch, its OBJ line and parse, its
description, plural and cap. :data:`KINDS` is the table every caller looks a kind up in
(:func:`kind_of`); a new kind is a new module and one entry here.

The kinds sit above :mod:`houghcore.model.primitives` and :mod:`houghcore.model.frames` (their
records and frames) and below the model's other modules and the detectors, which ask them. A
kind's refit runs its detector's own point fit, imported when called (the one import upwards;
no module it reaches imports the kinds back).
"""

from __future__ import annotations

from houghcore.kinds._base import Kind
from houghcore.kinds.cone import CONE
from houghcore.kinds.cylinder import CYLINDER
from houghcore.kinds.plane import PLANE
from houghcore.kinds.sphere import SPHERE
from houghcore.kinds.torus import TORUS

#: Every kind by name, in the order the files and the outputs list them.
KINDS: dict[str, Kind] = {k.name: k for k in (SPHERE, CYLINDER, PLANE, CONE, TORUS)}


def kind_of(prim) -> Kind:
    """The kind of the primitive ``prim`` (its ``kind``).

    Raises
    ------
    KeyError
        No kind of that name is registered.
    """
    return KINDS[prim.kind]


__all__ = ["KINDS", "Kind", "kind_of"]

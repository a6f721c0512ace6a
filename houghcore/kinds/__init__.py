"""One module per kind of surface, and the table they register in.

Everything the rest of the code asks of a sphere, a cylinder, a plane, a cone or a torus lives
in that kind's module: its primitive record (:class:`Sphere`, :class:`Cylinder`, :class:`Plane`,
:class:`Cone`, :class:`Torus`, each a :class:`houghcore.kinds._record._Record`: its parameters,
the faces it replaces, its OBJ line, JSON and tessellation) and one
:class:`houghcore.kinds._base.Kind` object (CGAL's ``Shape_base``): its distance, normal and
outward side, its region geometry (rebuild, refit, similarity), its chart and tessellation, its
error patch, its OBJ line and parse, its description, plural and cap. :data:`KINDS` is the table
every caller looks a kind up in (:func:`kind_of`); a new kind is a new module and one entry here
(and its detector).

The kinds sit above :mod:`houghcore.model.frames` and :mod:`houghcore.model.area` (their frames
and face areas) and below the rest of the model and the detectors, which ask them and build
their records. A kind's refit runs its detector's own point fit, imported when called (the one
import upwards): a module of the detector's that builds no record
(:mod:`houghcore.detectors._common.sphere_fit`, :mod:`houghcore.detectors._common.plane_fit`,
the ``fit`` module of the cylinder's, cone's and torus's), so no module it reaches imports the
kinds back.
"""

from __future__ import annotations

from houghcore.kinds._base import Kind
from houghcore.kinds.cone import CONE, Cone
from houghcore.kinds.cylinder import CYLINDER, Cylinder
from houghcore.kinds.plane import PLANE, Plane
from houghcore.kinds.sphere import SPHERE, Sphere
from houghcore.kinds.torus import TORUS, Torus

#: Every kind by name, in the order the files and the outputs list them.
KINDS: dict[str, Kind] = {k.name: k for k in (SPHERE, CYLINDER, PLANE, CONE, TORUS)}

#: A primitive record of a built-in kind.
Primitive = Sphere | Cylinder | Plane | Cone | Torus


def kind_of(prim) -> Kind:
    """The kind of the primitive ``prim`` (its ``kind``).

    Raises
    ------
    KeyError
        No kind of that name is registered.
    """
    return KINDS[prim.kind]


__all__ = ["KINDS", "Cone", "Cylinder", "Kind", "Plane", "Primitive", "Sphere", "Torus", "kind_of"]

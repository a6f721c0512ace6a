"""What the rest of the code asks of a kind of surface: the :class:`Kind` each kind module fills in.

A kind is one object (CGAL's ``Shape_base``) with everything the rest of the code asks of it:

- geometry: the unbounded distance to its surface, its normal and its outward side;
- the region steps (:mod:`houghcore.detectors.regions`): rebuild, refit and similarity;
- tessellation (:mod:`houghcore.model.charts`, :mod:`houghcore.model.trimmed`): the chart
  ``decode`` tessellates in, its whole surface, points on it, whether it is flat;
- the error's patch (:mod:`houghcore.model.patches`): projection of face points, samples of the
  whole surface, the feature points of a face;
- text: its line in the simplified OBJ, its parse, its description (the command line's and the
  viewer's), its JSON, its plural and the :class:`houghcore.parameters.Parameters` field capping it;
- the viewer and the assessment: whether its candidates are the paper's vote peaks, its size's
  fields and radius, the ball it is, the surface drawn until trimmed.

The primitive it is about is the record its own module holds beside it (a
:class:`houghcore.kinds._record._Record` whose ``kind`` is :attr:`Kind.name`:
:class:`houghcore.kinds.sphere.Sphere` beside :data:`houghcore.kinds.sphere.SPHERE`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from houghcore.model.frames import plane_basis
from houghcore.typed import Faces, Float, Int, Points


def unit(x: Points) -> Points:
    """Rows of ``x`` scaled to unit length (zero rows stay zero)."""
    n = np.linalg.norm(x, axis=-1, keepdims=True)
    return np.divide(x, n, out=np.zeros_like(x), where=n > 0)


def vec(x) -> str:
    """A vector in words, ``(x, y, z)`` at six significant digits."""
    return "(" + ", ".join(f"{v:.6g}" for v in x) + ")"


def region_points(vertices: Points, faces: Faces, which: Int) -> Points:
    """The distinct vertices of the faces ``which``."""
    return vertices[np.unique(faces[which].reshape(-1))]


def rings(radii, heights, origin, axis, target: float) -> Points:
    """Points about ``target`` apart on the circles of ``radii`` about ``axis`` at ``heights``
    from ``origin``, every other circle turned half a step."""
    u, v = plane_basis(axis)
    out: list = []
    for rad, h in zip(radii, heights):
        k = max(3, math.ceil(2 * math.pi * rad / target))
        phi = 2 * np.pi * (np.arange(k) + 0.5 * (len(out) % 2)) / k
        out.append(origin + h * axis + rad * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
    return np.concatenate(out) if out else np.zeros((0, 3))


#: Barycentric grid (step 1/8) searched for a face's farthest point from a curved surface.
_BARY = np.array([(i / 8, j / 8, 1 - (i + j) / 8) for i in range(9) for j in range(9 - i)])


def ring_basis(axis: Float) -> tuple[Float, Float]:
    """Two unit vectors across ``axis`` (the error's sampling frame, not :func:`plane_basis`)."""
    e = np.eye(3)[np.argmin(np.abs(axis))]
    u = np.cross(axis, e)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


class Kind:
    """One kind of surface. Every method takes the primitive first (a record of this kind).

    Subclasses set :attr:`name` and implement :meth:`distance`, :meth:`outward`, :meth:`refit`,
    :meth:`similar`, :meth:`parse`, :meth:`project` and :meth:`full` (and :meth:`chart` to be
    tessellated inside loops); the others have defaults a kind overrides where it differs.
    """

    #: The primitive's ``kind`` (and its OBJ tag without the ``#``).
    name = ""

    def distance(self, prim, points: Points) -> Float:
        """(n,) unsigned distance from (n, 3) ``points`` to the unbounded surface (a plane's
        whole plane, a cylinder's every height, a cone's whole nappe): the record's own
        ``surface_distance`` unless the kind says otherwise."""
        return prim.surface_distance(points)

    def outward(self, prim, points: Points) -> Points:
        """(n, 3) the surface's geometric outside direction at ``points``, not normalised: away
        from a sphere's centre, a cylinder's or cone's axis, a torus's tube; along a plane's
        normal."""
        raise NotImplementedError

    def normal(self, prim, points: Points) -> Points:
        """(n, 3) unit surface normal at ``points`` (the outward one; a region's faces may face
        either side)."""
        return unit(self.outward(prim, points))

    def rebuild(self, prim, which: Int, vertices: Points, faces: Faces):
        """``prim`` on the faces ``which``, its extent following theirs (a cylinder's heights,
        a plane's outline); a whole surface only changes its faces."""
        return replace(prim, faces=which)

    def refit(self, prim, which: Int, vertices: Points, faces: Faces):
        """``prim`` refitted to the vertices of the faces ``which`` (from its own parameters)
        and rebuilt on them, or None when the fit fails."""
        raise NotImplementedError

    def similar(self, a, b, tol: float) -> bool:
        """Are ``a`` and ``b`` (both of this kind) the same surface within ``tol``?"""
        raise NotImplementedError

    def agreement(self, prim, which: Int, vertices: Points, faces: Faces, frames, max_angle: float):
        """The kind's own bound on how far a face's normal may turn from the surface normal for
        the face to be in the region that grows from the faces ``which`` (its seed), or None
        (the default): the region's ``max_angle``, for every kind. When it has one, a callable
        giving the bound in degrees (at most ``max_angle``) of the faces it is given: a plane
        measures it on its faces (:class:`houghcore.detectors.plane.Agreement`), so that it
        takes no facet row of the curved surface beside it, and the region refits it
        (:meth:`refit`) on the faces that agree."""
        return None

    # ------------------------------------------------------------------ tessellation
    #: A flat kind: ``decode`` adds surface points in its skirt only (a plane's patch is flat).
    flat = False
    #: Its outside is the side its faces faced (a plane's normal is chosen so): ``decode``
    #: orients the other patches from it.
    anchored = False

    def preview(self, prim, subdivisions: int):
        """Vertices and faces of the whole surface for a preview (``subdivisions`` of a sphere)."""
        return prim.tessellate()

    def chart(self, prim, loops):
        """The :class:`houghcore.kinds._chart.Chart` of ``prim`` for its ``loops`` ((k, 3)
        each, oriented as written: the region on their left seen from the outside)."""
        raise ValueError(f"cannot tessellate a {self.name} inside loops")

    def curvature_radius(self, prim, loops) -> float:
        """The smallest radius of curvature of the surface over its ``loops`` (inf when flat)."""
        return math.inf

    def stretch(self, prim, loops, radius: float) -> float:
        """How much longer than :data:`houghcore.kinds._chart.CHART_SPAN` radii ``radius`` the
        ``loops`` run along the surface's axis (at least 1): a long cylinder's or cone's chart
        is stretched along it, and its tessellation refines as much more. 1 for a kind
        without an axis."""
        return 1.0

    def whole(self, prim, segments: int, patch):
        """Vertices and faces of the whole surface (no loops), about ``segments`` edges per
        turn of its smallest radius; ``patch(prim, loops, segments)`` tessellates inside loops
        (a plane's outline)."""
        return prim.tessellate(segments)

    def surface_points(self, prim, loops, target: float, along: float | None = None) -> Points:
        """Points on the surface about ``target`` apart, over the part of it ``loops`` span;
        ``along`` apart along its :meth:`ruling` (default ``target``)."""
        return np.zeros((0, 3))

    def ruling(self, prim) -> Float | None:
        """A direction the surface is straight along everywhere (a cylinder's axis), or None:
        a chord along it lies on the surface, so a patch's edges are measured across it only
        (:func:`houghcore.model.trimmed.patch`); a triangle's chords off the surface are those
        of its span across."""
        return None

    # ------------------------------------------------------------------ the error's patch
    def project(self, prim, q: Points, normals: Points) -> tuple[Points, Float]:
        """Face points ``q`` (of unit face ``normals``) onto the surface, NaN where undefined,
        and the area scaling there: weighted samples of the patch have its exact means."""
        raise NotImplementedError

    def full(self, prim, n: int, rng) -> tuple[Points, Float]:
        """``n`` points uniform on the whole (bounded) surface and the area each stands for."""
        raise NotImplementedError

    def features(self, prim, triangles: Float) -> Points:
        """(k', 3) points of the (k, 3, 3) ``triangles`` where the distance to the surface may
        peak inside a face (the vertices are always added): by default the point of each
        farthest from it on a barycentric grid of step 1/8 (a cone's or torus's distance can
        peak inside a face, where it bows away from the chord)."""
        if not len(triangles):
            return np.zeros((0, 3))
        pts = np.einsum("pc,kcx->kpx", _BARY, triangles)
        d = prim.distance(pts.reshape(-1, 3)).reshape(len(triangles), -1)
        return pts[np.arange(len(triangles)), d.argmax(axis=1)]

    # ------------------------------------------------------------------ text
    #: How the outputs name a list of this kind (the JSON's key); ``name + "s"`` when empty.
    plural = ""
    #: The :class:`houghcore.parameters.Parameters` field capping how many of this kind the
    #: engine takes (None: no cap of its own).
    cap: str | None = None

    @property
    def tag(self) -> str:
        """The OBJ comment tag of its line, ``#`` and the name."""
        return "#" + self.name

    @property
    def plural_name(self) -> str:
        return self.plural or self.name + "s"

    def parse(self, numbers: list[float]):
        """The primitive whose OBJ line holds ``numbers`` (its ``numbers()``; a plane's outline
        after them), or None for the wrong count.

        Raises
        ------
        ValueError
            Numbers that make no valid primitive.
        """
        raise NotImplementedError

    def count_error(self, count: int) -> str:
        """The message for a line of ``count`` numbers that is none of this kind."""
        return f"no {self.name} of {count} numbers"

    def line(self, prim, number_format: str) -> str:
        """Its line in the simplified OBJ (its ``obj_line``; a plane's loops bound it, not its
        outline)."""
        return prim.obj_line(number_format)

    def line_floor(self, prim, number_format: str) -> int:
        """Bytes the :meth:`line` of any :meth:`rebuild` of ``prim`` has at least (what the
        hybrid's early refusal counts on, :meth:`houghcore.detectors.engine.Context.decide`):
        the base's rebuild changes the faces alone and a plane's its outline too, which its
        line leaves out, so it is the line's own; a kind whose rebuild moves a number of its
        line says less."""
        return len(self.line(prim, number_format).encode("utf-8"))

    def describe(self, prim) -> str:
        """The parameters in words, as the command line prints them."""
        return prim.obj_line("%.6g")

    def summary(self, prim) -> str:
        """The parameters in one short line (the viewer's lists)."""
        return prim.obj_line("%.4g")

    def centre(self, prim) -> Float:
        """(3,) a point to centre a view of the primitive on."""
        return np.asarray(prim.tessellate()[0]).mean(axis=0)

    def as_json(self, prim) -> dict:
        """The primitive as the command line's JSON lists it."""
        return prim.as_dict()

    def short_description(self, prim) -> str:
        """The primitive in a few words after a verb (the viewer's undo history): its kind and
        its face count."""
        return f"{self.name} ({len(prim.faces):,} faces)"

    # ------------------------------------------------------------------ the viewer and the assessment
    #: Its candidates are the peaks of the paper's vote accumulator (the sphere's): a candidate's
    #: provenance names its ``cell``, ``cell_size``, ``scale`` and ``votes``, and its detector's
    #: memory (under :attr:`name`) keeps the fit at each peak with its radius criterion curve.
    #: The viewer lists such candidates as peaks and draws the peak's cell, its voting lines,
    #: the votes and the curve; a candidate of another kind has none of them.
    from_peaks = False
    #: The record's fields that give the surface's size, each measured against the true
    #: surface's field of that name (:func:`houghcore.assess.segmentation.relative_radius_error`);
    #: none (the default) for a surface without a size (a plane).
    size_fields: tuple[str, ...] = ()

    def radius(self, prim) -> float | None:
        """The surface's one radius (a sphere's, a cylinder's: the viewer's radius column), or
        None (the default) for a kind without one."""
        return None

    def ball(self, prim) -> tuple[Float, float] | None:
        """``(centre, radius)`` when the primitive is the whole surface of a ball (the viewer
        draws it whole, as a glyph of those two, never trimmed to its region's loops), else
        None (the default)."""
        return None

    def drawn(self, prim):
        """Vertices and faces of the whole surface the viewer draws until it is trimmed to its
        region's loops: the record's own tessellation by default."""
        return prim.tessellate()

    def __repr__(self) -> str:
        return f"<kind {self.name}>"


__all__ = ["Kind", "region_points", "ring_basis", "rings", "unit", "vec"]

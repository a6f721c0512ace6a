"""The patch of a primitive: the part of its exact surface that stands for the faces it
replaces, per primitive kind (sphere, cylinder, plane, cone, torus), and area-uniform sampling of triangles.

Notes
-----
A patch is the projection of the replaced faces onto the primitive's surface (a sphere:
radially from the centre; a cylinder: radially from the axis; a plane: orthogonally; a cone:
orthogonally onto the generator; a torus: from the circle of centres), so it
covers exactly the replaced region; ``region="full"`` takes the whole surface instead. Each
kind gives the projection of face points with its area scaling (so weighted samples of the
patch have the patch's exact means), uniform samples of its whole surface, and the points of
a face where its distance to the surface may peak (its kind's ``project``, ``full`` and
``features``, :class:`houghcore.kinds._base.Kind`); :mod:`houghcore.assess.error` uses them for
the two-sided error.

*Extending.* A new primitive kind needs ``kind``, ``faces`` and ``distance(points)`` (the
:class:`SurfacePrimitive` protocol) and its kind in :data:`houghcore.kinds.KINDS`, with the
projection of face points onto its surface with the area scaling, uniform samples of its whole
surface, and its feature points.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from houghcore.closest import as_mesh
from houghcore.kinds import KINDS, Kind
from houghcore.model.area import draw_samples, face_areas, unit_normals
from houghcore.typed import Float, Int, Points

REGIONS = ("faces", "full")


class SurfacePrimitive(Protocol):
    """What the error needs of a primitive (:class:`houghcore.kinds.sphere.Sphere` is one)."""

    kind: str
    faces: Int

    def distance(self, points) -> Float:
        """(n,) unsigned distance from (n, 3) points to the primitive's surface."""


def sample_count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the number of samples must be a positive integer, got {n!r}")
    return int(n)


def surface_kind(prim) -> Kind:
    """The kind of ``prim``, whose ``project``, ``full`` and ``features`` the error uses."""
    kind = getattr(prim, "kind", None)
    if kind not in KINDS:
        raise ValueError(f"no error model for primitive kind {kind!r} (known: {', '.join(KINDS)})")
    return KINDS[kind]


def sample_primitive(prim, mesh, n: int, rng=None, *, region: str = "faces") -> tuple[Points, Float]:
    """Points on the part of a primitive's exact surface that stands for its faces.

    Parameters
    ----------
    prim : SurfacePrimitive
        With ``faces``, indices into ``mesh.faces``.
    mesh : houghcore.io.load.Mesh
        The mesh the primitive's faces belong to (``vertices``, ``faces``).
    n : int
    rng : None, int or numpy.random.Generator
    region : {"faces", "full"}
        ``"faces"``: the replaced faces' area is sampled and projected onto the surface (for a
        sphere radially from the centre: exact surface points covering exactly the replaced
        region); ``"full"``: the whole surface, uniformly.

    Returns
    -------
    points : (n', 3) float64
        On the surface; ``n' = n`` except points at a sphere's centre, which are dropped.
    weights : (n',) float64
        Area element of each point; they sum to an estimate of the patch's area.
    """
    if region not in REGIONS:
        raise ValueError(f"region must be one of {REGIONS}, got {region!r}")
    n, rng = sample_count(n), np.random.default_rng(rng)
    if region == "full":
        return surface_kind(prim).full(prim, n, rng)
    project = surface_kind(prim).project
    v, f = as_mesh(mesh.vertices, mesh.faces)
    sub = f[np.asarray(prim.faces, np.int64)]
    areas = face_areas(v, sub)
    q, idx = draw_samples(v, sub, areas, n, rng)
    p, jac = project(prim, q, unit_normals(v, sub)[idx])
    keep = np.isfinite(p).all(axis=1)
    return p[keep], (areas.sum() / n * jac)[keep]


__all__ = [
    "REGIONS",
    "SurfacePrimitive",
    "draw_samples",
    "face_areas",
    "sample_primitive",
    "surface_kind",
    "unit_normals",
]

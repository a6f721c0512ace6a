"""Elementary primitives that replace mesh regions: sphere, cylinder, plane, cone and torus.

A primitive knows its parameters, the input faces it replaces, how it is written as one
OBJ comment line (``#sphere cx cy cz r``, ``#cylinder px py pz dx dy dz r h0 h1``,
``#plane nx ny nz d [k x1 y1 z1 ...]``, ``#cone ax ay az dx dy dz half_angle t0 t1``,
``#torus cx cy cz dx dy dz R r``; read back by :mod:`houghcore.model.text`) and how it is
tessellated for a preview.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.model.frames import axial, frozen, frozen_faces, plane_basis, ring_mesh, unit_axis
from houghcore.typed import Float, Int


def _vector(x) -> list[float]:
    return [float(v) for v in x]


class _Record:
    """What every primitive shares: its OBJ comment line (``#kind`` then :meth:`numbers`), its size
    in the output, and its JSON (``kind``, :meth:`fields`, the faces, the provenance).

    The JSON's own keys (:meth:`record_keys`: ``kind``, ``faces`` and :data:`FIELDS`, the keys of
    :meth:`fields`) are the record's alone: a primitive whose ``info`` holds one is refused on
    construction (:meth:`_own_info`), so the provenance merged into :meth:`as_dict` never
    shadows what the primitive is or which faces it replaces."""

    kind = ""
    #: The keys of :meth:`fields`, in order.
    FIELDS: tuple[str, ...] = ()
    faces: Int
    info: dict

    @classmethod
    def record_keys(cls) -> frozenset:
        """The keys :meth:`as_dict` writes of the record itself; ``info`` may use none."""
        return frozenset(("kind", "faces", *cls.FIELDS))

    def _own_info(self) -> None:
        """Keep a copy of ``info`` (the caller's dict may change later); refuse a record key in it."""
        info = dict(self.info)
        clash = sorted(set(info) & self.record_keys())
        if clash:
            raise ValueError(
                f"a {self.kind}'s info may not hold {', '.join(map(repr, clash))}: "
                "the record's own field (the provenance never replaces what the primitive is)"
            )
        object.__setattr__(self, "info", info)

    def numbers(self) -> tuple:
        raise NotImplementedError

    def fields(self) -> dict:
        raise NotImplementedError

    def obj_line(self, number_format: str = "%.6f") -> str:
        """The primitive as one OBJ comment line, e.g. ``#sphere 0.1 0.2 0.3 1.5``."""
        return f"#{self.kind} " + " ".join(number_format % v for v in self.numbers())

    @property
    def bytes(self) -> int:
        """Size of the primitive in the output: the length of its OBJ line (default format)."""
        return len(self.obj_line())

    def as_dict(self, *, with_faces: bool = True) -> dict:
        """``kind``, the parameters (:meth:`fields`), ``faces`` (the input faces replaced, a
        list of indices into the input's faces) unless ``with_faces`` is False, then the
        provenance ``info`` (whose keys are never the record's, :meth:`_own_info`)."""
        d = {"kind": self.kind, **self.fields()}
        if with_faces:
            d["faces"] = [int(v) for v in self.faces]
        for k, v in self.info.items():
            d.setdefault(k, v)  # a record key is refused in info; were one there, the record wins
        return d


@dataclass(frozen=True)
class Sphere(_Record):
    """A sphere substituted for mesh faces.

    Parameters
    ----------
    center : (3,) float64
    radius : float
    faces : (k,) int64
        Indices of the *input* faces the sphere replaces, ascending.
    info : dict
        Detection provenance (votes, cell, paper radius, fit residuals, ...); JSON-ready.
    """

    center: Float
    radius: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "sphere"
    FIELDS = ("center", "radius")

    def __post_init__(self) -> None:
        self._own_info()
        c = np.asarray(self.center, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(c)) and np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"a sphere needs a finite centre and a positive radius, got {c}, {self.radius}")
        c.setflags(write=False)
        f = frozen_faces(self.faces)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "faces", f)

    def numbers(self) -> tuple:
        """``#sphere cx cy cz r``."""
        return (*self.center, self.radius)

    def fields(self) -> dict:
        return {"center": _vector(self.center), "radius": self.radius}

    def tessellate(self, subdivisions: int = 3) -> tuple[Float, Int]:
        """Vertices and faces of an icosphere approximating the sphere."""
        import trimesh

        ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=self.radius)
        return np.asarray(ico.vertices) + self.center, np.asarray(ico.faces, dtype=np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the sphere surface."""
        p = np.asarray(points, dtype=np.float64)
        return np.abs(np.linalg.norm(p - self.center, axis=-1) - self.radius)

    surface_distance = distance  # the sphere is whole


@dataclass(frozen=True)
class Cylinder(_Record):
    """A finite open cylinder (the lateral surface only, no caps) substituted for mesh faces.

    Parameters
    ----------
    axis_point : (3,) float64
        A point on the axis; heights are measured from it.
    axis : (3,) float64
        Axis direction; normalised on construction.
    radius : float
    h0, h1 : float
        The surface spans ``axis_point + t * axis`` for ``h0 <= t <= h1`` (``h0 <= h1``).
    faces : (k,) int64
        Indices of the *input* faces the cylinder replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.

    Notes
    -----
    The primitive is the full turn about the axis; a partial cylinder (a fillet) records its
    angular span in ``info["arc"]`` only.
    """

    axis_point: Float
    axis: Float
    radius: float
    h0: float
    h1: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "cylinder"
    FIELDS = ("axis_point", "axis", "radius", "h0", "h1")

    def __post_init__(self) -> None:
        self._own_info()
        p = frozen(self.axis_point, 3, "a cylinder's axis point")
        a = np.array(self.axis, dtype=np.float64).reshape(3)
        na = float(np.linalg.norm(a))
        if not (np.isfinite(na) and na > 0):
            raise ValueError(f"a cylinder needs a non-zero finite axis, got {a}")
        a = frozen(a / na, 3, "a cylinder's axis")
        r, h0, h1 = float(self.radius), float(self.h0), float(self.h1)
        if not (np.isfinite(r) and r > 0):
            raise ValueError(f"a cylinder needs a positive radius, got {self.radius}")
        if not (np.isfinite(h0) and np.isfinite(h1) and h0 <= h1):
            raise ValueError(f"a cylinder needs finite heights h0 <= h1, got {h0}, {h1}")
        for name, value in (
            ("axis_point", p),
            ("axis", a),
            ("radius", r),
            ("h0", h0),
            ("h1", h1),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    @property
    def height(self) -> float:
        return self.h1 - self.h0

    def numbers(self) -> tuple:
        """``#cylinder px py pz dx dy dz r h0 h1``."""
        return (*self.axis_point, *self.axis, self.radius, self.h0, self.h1)

    def fields(self) -> dict:
        return {
            "axis_point": _vector(self.axis_point),
            "axis": _vector(self.axis),
            "radius": self.radius,
            "h0": self.h0,
            "h1": self.h1,
        }

    def tessellate(self, sections: int = 32) -> tuple[Float, Int]:
        """Vertices and faces of the open lateral surface (``sections`` quads, two triangles each)."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        ring = self.radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
        verts = np.concatenate(
            [self.axis_point + self.h0 * self.axis + ring, self.axis_point + self.h1 * self.axis + ring]
        )
        i = np.arange(sections)
        j = (i + 1) % sections
        faces = np.concatenate([np.stack([i, j, sections + j], 1), np.stack([i, sections + j, sections + i], 1)])
        return verts, faces.astype(np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the finite open surface (rims included, no caps)."""
        p = np.asarray(points, dtype=np.float64) - self.axis_point
        t = p @ self.axis
        rho = np.linalg.norm(p - t[..., None] * self.axis, axis=-1)
        dt = t - np.clip(t, self.h0, self.h1)
        return np.hypot(dt, rho - self.radius)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the unbounded surface (whatever the heights)."""
        _, rho = axial(points, self.axis_point, self.axis)
        return np.abs(rho - self.radius)


# --------------------------------------------------------------------------- plane
@dataclass(frozen=True)
class Plane(_Record):
    """A planar patch substituted for mesh faces: ``normal . x = offset`` inside ``outline``.

    Parameters
    ----------
    normal : (3,) float64
        Normalised on construction; points to the side the replaced faces face.
    offset : float
        Signed distance of the plane from the origin along ``normal``.
    outline : (k, 3) float64, optional
        The patch boundary, a simple polygon in order (the detector stores the convex hull of
        the replaced faces; a plane read back by :func:`houghcore.model.decode.read_simplified` has
        its outer boundary loop, the holes being its other loops), projected onto the plane on
        construction. Empty (the default): the infinite plane. The simplified OBJ writes a
        plane without it, bounded by its ``#loop`` records (:mod:`houghcore.model.loops`).
    faces : (k,) int64
        Indices of the *input* faces the plane replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.
    """

    normal: Float
    offset: float
    outline: Float = field(default_factory=lambda: np.zeros((0, 3)))
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "plane"
    FIELDS = ("normal", "offset", "outline")

    def __post_init__(self) -> None:
        self._own_info()
        n = np.array(self.normal, dtype=np.float64).reshape(3)
        nn = float(np.linalg.norm(n))
        if not (np.isfinite(nn) and nn > 0):
            raise ValueError(f"a plane needs a non-zero finite normal, got {n}")
        n = n / nn
        d = float(self.offset) / nn
        if not np.isfinite(d):
            raise ValueError(f"a plane needs a finite offset, got {self.offset}")
        o = np.array(self.outline, dtype=np.float64).reshape(-1, 3)
        if len(o) and (len(o) < 3 or not np.all(np.isfinite(o))):
            raise ValueError(f"a plane outline needs at least 3 finite points, got {len(o)}")
        o = o - (o @ n - d)[:, None] * n
        n.setflags(write=False)
        o.setflags(write=False)
        for name, value in (("normal", n), ("offset", d), ("outline", o), ("faces", frozen_faces(self.faces))):
            object.__setattr__(self, name, value)

    @property
    def bounded(self) -> bool:
        return len(self.outline) > 0

    def numbers(self) -> tuple:
        """``#plane nx ny nz d``."""
        return (*self.normal, self.offset)

    def obj_line(self, number_format: str = "%.6f") -> str:
        """One OBJ comment line: ``#plane nx ny nz d`` then, when bounded, ``k x1 y1 z1 ... xk yk zk``."""
        line = super().obj_line(number_format)
        if not self.bounded:
            return line
        pts = " ".join(number_format % v for v in self.outline.reshape(-1))
        return f"{line} {len(self.outline)} {pts}"

    def fields(self) -> dict:
        return {"normal": _vector(self.normal), "offset": self.offset, "outline": self.outline.tolist()}

    def tessellate(self, size: float = 1.0) -> tuple[Float, Int]:
        """A fan of the outline (exact for the convex outlines the detector stores); an
        unbounded plane gives a square of side ``size`` about the point nearest the origin."""
        if self.bounded:
            k = len(self.outline)
            i = np.arange(1, k - 1)
            return self.outline.copy(), np.stack([np.zeros(k - 2, np.int64), i, i + 1], 1).astype(np.int64)
        u, v = plane_basis(self.normal)
        c = self.offset * self.normal
        h = 0.5 * size
        verts = np.array([c + h * (sx * u + sy * v) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        return verts, np.array([[0, 1, 2], [0, 2, 3]], np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the patch inside the outline (to the whole plane
        when unbounded)."""
        p = np.asarray(points, dtype=np.float64)
        h = p @ self.normal - self.offset
        if not self.bounded:
            return np.abs(h)
        u, v = plane_basis(self.normal)
        flat = p.reshape(-1, 3)
        q = np.stack([flat @ u, flat @ v], axis=-1)
        poly = np.stack([self.outline @ u, self.outline @ v], axis=-1)
        a, b = poly, np.roll(poly, -1, axis=0)
        out = np.empty(len(q))
        for s in range(0, len(q), 4096):  # (points x edges) in chunks
            x = q[s : s + 4096, None, :]
            ab = b - a
            t = np.clip(np.einsum("pej,ej->pe", x - a, ab) / np.maximum((ab * ab).sum(1), 1e-300), 0, 1)
            edge = np.sqrt(((x - (a + t[..., None] * ab)) ** 2).sum(-1)).min(axis=1)
            ya, yb = a[:, 1], b[:, 1]
            cross = (ya > x[..., 1]) != (yb > x[..., 1])
            xint = a[:, 0] + (x[..., 1] - ya) * (b[:, 0] - a[:, 0]) / np.where(yb == ya, 1.0, yb - ya)
            inside = (np.sum(cross & (x[..., 0] < xint), axis=1) % 2) == 1
            out[s : s + 4096] = np.where(inside, 0.0, edge)
        return np.hypot(h.reshape(-1), out).reshape(h.shape)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the unbounded plane (whatever the outline)."""
        return np.abs(np.asarray(points, dtype=np.float64) @ self.normal - self.offset)


@dataclass(frozen=True)
class Cone(_Record):
    """A finite open circular cone (the lateral surface of a frustum) substituted for mesh faces.

    Parameters
    ----------
    apex : (3,) float64
    axis : (3,) float64
        Normalised on construction; points from the apex into the nappe the surface is on.
    half_angle : float
        Radians, ``0 < half_angle < pi / 2``: the angle between the axis and a generator.
    t0, t1 : float
        The surface spans heights ``0 <= t0 <= t <= t1`` along the axis from the apex (radius
        ``t tan(half_angle)`` at height ``t``).
    faces : (k,) int64
        Indices of the *input* faces the cone replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.
    """

    apex: Float
    axis: Float
    half_angle: float
    t0: float
    t1: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "cone"
    FIELDS = ("apex", "axis_direction", "half_angle", "t0", "t1")

    def __post_init__(self) -> None:
        self._own_info()
        p = frozen(self.apex, 3, "a cone's apex")
        a = unit_axis(self.axis, "a cone")
        alpha, t0, t1 = float(self.half_angle), float(self.t0), float(self.t1)
        if not (np.isfinite(alpha) and 0 < alpha < np.pi / 2):
            raise ValueError(f"a cone needs a half-angle in (0, pi/2) radians, got {self.half_angle}")
        if not (np.isfinite(t0) and np.isfinite(t1) and 0 <= t0 <= t1):
            raise ValueError(f"a cone needs finite heights 0 <= t0 <= t1, got {t0}, {t1}")
        for name, value in (
            ("apex", p),
            ("axis", a),
            ("half_angle", alpha),
            ("t0", t0),
            ("t1", t1),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    def radius_at(self, t) -> Float:
        """Radius of the cone at height ``t`` from the apex."""
        return np.asarray(t, np.float64) * np.tan(self.half_angle)

    def numbers(self) -> tuple:
        """``#cone ax ay az dx dy dz half_angle t0 t1``."""
        return (*self.apex, *self.axis, self.half_angle, self.t0, self.t1)

    def fields(self) -> dict:
        return {
            "apex": _vector(self.apex),
            "axis_direction": _vector(self.axis),
            "half_angle": self.half_angle,
            "t0": self.t0,
            "t1": self.t1,
        }

    def tessellate(self, sections: int = 32, rings: int = 4) -> tuple[Float, Int]:
        """Vertices and faces of the open lateral surface between ``t0`` and ``t1``."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        ts = np.linspace(self.t0, self.t1, rings + 1)
        verts = np.concatenate([self.apex + t * self.axis + self.radius_at(t) * e for t in ts])
        return verts, ring_mesh(ts, sections)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the finite open surface (rims included)."""
        t, rho = axial(points, self.apex, self.axis)
        c, s = np.cos(self.half_angle), np.sin(self.half_angle)
        along = np.clip(t * c + rho * s, self.t0 / c, self.t1 / c)  # slant distance of the foot
        return np.hypot(t - along * c, rho - along * s)

    def surface_distance(self, points) -> Float:
        """Unsigned distance from points to the whole nappe (every height from the apex on)."""
        t, rho = axial(points, self.apex, self.axis)
        c, s = np.cos(self.half_angle), np.sin(self.half_angle)
        along = np.maximum(t * c + rho * s, 0.0)
        return np.hypot(t - along * c, rho - along * s)


@dataclass(frozen=True)
class Torus(_Record):
    """A full torus substituted for mesh faces: the points at ``minor_radius`` from the circle
    of radius ``major_radius`` about the axis through ``center``.

    Parameters
    ----------
    center : (3,) float64
    axis : (3,) float64
        Normalised on construction.
    major_radius, minor_radius : float
        ``R > 0`` (the circle of centres), ``r > 0`` (the tube).
    faces : (k,) int64
        Indices of the *input* faces the torus replaces, ascending.
    info : dict
        Detection provenance; JSON-ready.

    Notes
    -----
    The primitive is the whole torus; a partial one (a fillet, a groove) records the faces it
    replaces only.
    """

    center: Float
    axis: Float
    major_radius: float
    minor_radius: float
    faces: Int = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    info: dict = field(default_factory=dict)

    kind = "torus"
    FIELDS = ("center", "axis_direction", "major_radius", "minor_radius")

    def __post_init__(self) -> None:
        self._own_info()
        c = frozen(self.center, 3, "a torus's centre")
        a = unit_axis(self.axis, "a torus")
        big, small = float(self.major_radius), float(self.minor_radius)
        if not (np.isfinite(big) and big > 0 and np.isfinite(small) and small > 0):
            raise ValueError(f"a torus needs positive radii, got {self.major_radius}, {self.minor_radius}")
        for name, value in (
            ("center", c),
            ("axis", a),
            ("major_radius", big),
            ("minor_radius", small),
            ("faces", frozen_faces(self.faces)),
        ):
            object.__setattr__(self, name, value)

    def numbers(self) -> tuple:
        """``#torus cx cy cz dx dy dz R r``."""
        return (*self.center, *self.axis, self.major_radius, self.minor_radius)

    def fields(self) -> dict:
        return {
            "center": _vector(self.center),
            "axis_direction": _vector(self.axis),
            "major_radius": self.major_radius,
            "minor_radius": self.minor_radius,
        }

    def tessellate(self, sections: int = 48, tube: int = 16) -> tuple[Float, Int]:
        """Vertices and faces of the closed surface (``sections`` around the axis, ``tube``
        around the tube)."""
        u, v = plane_basis(self.axis)
        phi = 2 * np.pi * np.arange(sections) / sections
        e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        psi = 2 * np.pi * np.arange(tube) / tube
        verts = np.concatenate(
            [
                self.center
                + (self.major_radius + self.minor_radius * np.cos(q)) * e
                + self.minor_radius * np.sin(q) * self.axis
                for q in psi
            ]
        )
        return verts, ring_mesh(psi, sections, closed_rows=True)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the surface."""
        t, rho = axial(points, self.center, self.axis)
        return np.abs(np.hypot(rho - self.major_radius, t) - self.minor_radius)

    surface_distance = distance  # the torus is whole


Primitive = Sphere | Cylinder | Plane | Cone | Torus

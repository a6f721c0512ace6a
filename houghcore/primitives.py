"""Elementary primitives that replace mesh regions, and their compact text form.

A primitive knows its parameters, the input faces it replaces, how it is written as one
OBJ comment line (``#sphere cx cy cz r``) and how it is tessellated for a preview.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .typed import Float, Int


@dataclass(frozen=True)
class Sphere:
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

    def __post_init__(self) -> None:
        c = np.asarray(self.center, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(c)) and np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"a sphere needs a finite centre and a positive radius, got {c}, {self.radius}")
        c.setflags(write=False)
        f = np.unique(np.asarray(self.faces, dtype=np.int64).reshape(-1))
        f.setflags(write=False)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "faces", f)

    def obj_line(self, number_format: str = "%.6f") -> str:
        """The primitive as one OBJ comment line, e.g. ``#sphere 0.1 0.2 0.3 1.5``."""
        nums = " ".join(number_format % v for v in (*self.center, self.radius))
        return f"#sphere {nums}"

    def as_dict(self, *, with_faces: bool = True) -> dict:
        d = {"kind": self.kind, "center": [float(v) for v in self.center], "radius": self.radius}
        if with_faces:
            d["faces"] = [int(v) for v in self.faces]
        d.update(self.info)
        return d

    def tessellate(self, subdivisions: int = 3) -> tuple[Float, Int]:
        """Vertices and faces of an icosphere approximating the sphere."""
        import trimesh

        ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=self.radius)
        return np.asarray(ico.vertices) + self.center, np.asarray(ico.faces, dtype=np.int64)

    def distance(self, points) -> Float:
        """Unsigned distance from points to the sphere surface."""
        p = np.asarray(points, dtype=np.float64)
        return np.abs(np.linalg.norm(p - self.center, axis=-1) - self.radius)


def parse_primitive_line(line: str) -> Sphere | None:
    """Read a primitive back from its OBJ comment line; ``None`` when the line is not one."""
    parts = line.strip().split()
    if not parts or parts[0] != "#sphere" or len(parts) != 5:
        return None
    try:
        cx, cy, cz, r = (float(v) for v in parts[1:])
        return Sphere(np.array([cx, cy, cz]), r)
    except ValueError:
        return None


Primitive = Sphere

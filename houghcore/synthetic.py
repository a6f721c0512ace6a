"""Synthetic meshes with known ground truth: spheres, partial spheres, boxes, cylinders.

Used by the tests (every kind of difficulty the method meets), the benchmarks and the
built-in demo. Each builder returns a :class:`Part`; :func:`combine` concatenates parts and
keeps, per face, which part it came from.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .typed import Faces, Int, Points


@dataclass(frozen=True)
class Part:
    vertices: Points
    faces: Faces
    kind: str                      # "sphere", "box", "cylinder", ...
    center: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.0


@dataclass(frozen=True)
class Scene:
    vertices: Points
    faces: Faces
    labels: Int                    # (m,) index of the part each face belongs to
    parts: list = field(default_factory=list)

    def faces_of(self, part: int) -> Int:
        return np.flatnonzero(self.labels == part)

    def spheres(self) -> list[tuple[int, Part]]:
        return [(i, p) for i, p in enumerate(self.parts) if p.kind == "sphere"]


def _tm():
    import trimesh

    return trimesh


def icosphere(center=(0, 0, 0), radius=1.0, subdivisions=3) -> Part:
    m = _tm().creation.icosphere(subdivisions=subdivisions, radius=radius)
    return Part(np.asarray(m.vertices) + center, np.asarray(m.faces, np.int64), "sphere",
                tuple(map(float, center)), float(radius))


def uv_sphere(center=(0, 0, 0), radius=1.0, count=(24, 48)) -> Part:
    """Latitude-longitude sphere: very thin triangles at the two poles."""
    m = _tm().creation.uv_sphere(radius=radius, count=list(count))
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    # trimesh leaves duplicate pole vertices and zero-area pole faces; keep them: real files do too
    return Part(v + center, f, "sphere", tuple(map(float, center)), float(radius))


def sphere_cap(center=(0, 0, 0), radius=1.0, subdivisions=4, min_z=0.0, axis=(0, 0, 1)) -> Part:
    """The part of an icosphere whose face centroids satisfy ``dot(c - center, axis)/r > min_z``."""
    m = _tm().creation.icosphere(subdivisions=subdivisions, radius=radius)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    keep = (v[f].mean(axis=1) @ (np.asarray(axis, float) / np.linalg.norm(axis))) / radius > min_z
    v, f = _compact(v, f[keep])
    return Part(v + center, f, "sphere", tuple(map(float, center)), float(radius))


def box(center=(0, 0, 0), extents=(1, 1, 1), subdivisions=2) -> Part:
    tm = _tm()
    m = tm.creation.box(extents=extents)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    for _ in range(subdivisions):
        v, f = tm.remesh.subdivide(v, f)
    return Part(np.asarray(v) + center, np.asarray(f, np.int64), "box", tuple(map(float, center)))


def cylinder(center=(0, 0, 0), radius=0.5, height=2.0, sections=32, axis=(0, 0, 1)) -> Part:
    tm = _tm()
    m = tm.creation.cylinder(radius=radius, height=height, sections=sections)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    rot = tm.geometry.align_vectors([0, 0, 1], a)
    m.apply_transform(rot)
    return Part(np.asarray(m.vertices) + center, np.asarray(m.faces, np.int64), "cylinder",
                tuple(map(float, center)), float(radius))


def _compact(v, f):
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def combine(*parts: Part) -> Scene:
    vs, fs, labels, offset = [], [], [], 0
    for i, p in enumerate(parts):
        vs.append(np.asarray(p.vertices, np.float64))
        fs.append(np.asarray(p.faces, np.int64) + offset)
        labels.append(np.full(len(p.faces), i, np.int64))
        offset += len(p.vertices)
    return Scene(np.concatenate(vs), np.concatenate(fs), np.concatenate(labels), list(parts))


def add_noise(scene: Scene, sigma: float, rng=None) -> Scene:
    """Gaussian noise of standard deviation ``sigma`` (mesh units) on every vertex."""
    rng = np.random.default_rng(rng)
    v = scene.vertices + rng.normal(scale=sigma, size=scene.vertices.shape)
    return Scene(v, scene.faces, scene.labels, scene.parts)


def transform(scene: Scene, *, scale=1.0, rotation=None, translation=(0, 0, 0)) -> Scene:
    """``x -> scale * R x + t`` on every vertex; parts' centres and radii follow."""
    R = np.eye(3) if rotation is None else np.asarray(rotation, float)
    t = np.asarray(translation, float)
    v = scale * scene.vertices @ R.T + t
    parts = [Part(scale * p.vertices @ R.T + t, p.faces, p.kind,
                  tuple(scale * R @ np.asarray(p.center) + t), scale * p.radius) for p in scene.parts]
    return Scene(v, scene.faces, scene.labels, parts)


def random_rotation(rng=None):
    rng = np.random.default_rng(rng)
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def demo_figure() -> Scene:
    """The built-in demo: a toy figure of spheres, cylinders and boxes (head, body, limbs)."""
    return combine(
        icosphere((0, 0, 3.2), 0.8, 4),                           # head
        cylinder((0, 0, 1.6), 0.6, 1.8, 48),                      # body
        sphere_cap((0, 0, 0.7), 0.6, 4, min_z=-0.05, axis=(0, 0, -1)),  # belly
        cylinder((-1.05, 0, 1.9), 0.22, 1.6, 32, axis=(1, 0, 0.6)),     # arms
        cylinder((1.05, 0, 1.9), 0.22, 1.6, 32, axis=(-1, 0, 0.6)),
        icosphere((-1.75, 0, 1.45), 0.3, 3),                      # hands
        icosphere((1.75, 0, 1.45), 0.3, 3),
        box((-0.35, 0, -0.6), (0.35, 0.5, 1.2), 3),               # legs
        box((0.35, 0, -0.6), (0.35, 0.5, 1.2), 3),
        box((0, 0, -1.3), (2.4, 1.4, 0.2), 3),                    # plinth
    )

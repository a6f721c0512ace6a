"""Parts and scenes: a part's vertices and faces with its ground truth, parts combined into a scene
(each face knowing its part), noise, rigid transforms and welding."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.typed import Faces, Int, Points


@dataclass(frozen=True)
class Part:
    vertices: Points
    faces: Faces
    kind: str  # "sphere", "box", "cylinder", ...
    center: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.0


@dataclass(frozen=True)
class Scene:
    vertices: Points
    faces: Faces
    labels: Int  # (m,) index of the part each face belongs to
    parts: list = field(default_factory=list)

    def faces_of(self, part: int) -> Int:
        return np.flatnonzero(self.labels == part)

    def spheres(self) -> list[tuple[int, Part]]:
        return [(i, p) for i, p in enumerate(self.parts) if p.kind == "sphere"]


def trimesh_module():
    import trimesh

    return trimesh


def compact(v, f):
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
    parts = [
        Part(
            scale * p.vertices @ R.T + t, p.faces, p.kind, tuple(scale * R @ np.asarray(p.center) + t), scale * p.radius
        )
        for p in scene.parts
    ]
    return Scene(v, scene.faces, scene.labels, parts)


def random_rotation(rng=None):
    rng = np.random.default_rng(rng)
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def weld(scene: Scene, *, tolerance: float | None = None) -> Scene:
    """Merge vertices closer than ``tolerance`` (default 1e-9 of the bounding-box diagonal);
    faces, labels and parts are kept (a face may become degenerate)."""
    v = scene.vertices
    if tolerance is None:
        tolerance = 1e-9 * float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)) or 1.0)
    key = np.round((v - v.min(axis=0)) / tolerance).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # keep the first vertex of each group, in order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return Scene(v[first[order]], rank[inverse.reshape(-1)][scene.faces], scene.labels, scene.parts)

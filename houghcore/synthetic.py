"""Synthetic meshes with known ground truth: spheres, partial spheres, boxes, cylinders, cones,
tori.

Used by the tests (every kind of difficulty the method meets), the benchmarks and the
built-in demo. Each builder returns a :class:`Part`; :func:`combine` concatenates parts and
keeps, per face, which part it came from.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.typed import Faces, Int, Points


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


# --------------------------------------------------------------------------- cylinders, planes
# Builders for the cylinder and plane detectors. Walls are ring grids (``rings`` rows of
# ``sections`` quads, two triangles each, outward normals unless ``inward``); builders of
# several surfaces return a tuple of parts for ``combine(*parts)``, and :func:`weld` merges
# the coincident vertices where they meet, as in a real file.
def _frame(axis):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    e = np.zeros(3)
    e[int(np.argmin(np.abs(a)))] = 1.0
    u = np.cross(a, e)
    u /= np.linalg.norm(u)
    return a, u, np.cross(a, u)


def _grid_faces(n_rows: int, k: int, *, closed: bool = True, flip: bool = False) -> Faces:
    """Two triangles per quad between consecutive rows of ``k`` vertices (rows stored in order)."""
    i = np.arange(n_rows - 1)[:, None] * k
    j = np.arange(k if closed else k - 1)[None, :]
    j1 = (j + 1) % k
    a, b, c, d = i + j, i + j1, i + k + j1, i + k + j
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return (f[:, ::-1] if flip else f).astype(np.int64)


def _fan(ring_start: int, k: int, apex: int, *, flip: bool = False) -> Faces:
    j = np.arange(k)
    f = np.stack([ring_start + j, ring_start + (j + 1) % k, np.full(k, apex)], 1)
    return (f[:, ::-1] if flip else f).astype(np.int64)


def _ring(center, a, u, v, radius, h, phi):
    return center + h * a + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)


def open_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, axis=(0, 0, 1),
                  *, inward: bool = False) -> Part:
    """The lateral surface only (no caps) of a cylinder about ``center`` along ``axis``."""
    a, u, v = _frame(axis)
    c = np.asarray(center, float)
    phi = 2 * np.pi * np.arange(sections) / sections
    verts = np.concatenate([_ring(c, a, u, v, radius, h, phi)
                            for h in np.linspace(-height / 2, height / 2, rings + 1)])
    return Part(verts, _grid_faces(rings + 1, sections, flip=inward), "cylinder", tuple(map(float, c)),
                float(radius))


def disk(center=(0, 0, 0), radius=0.5, sections=48, rings=3, normal=(0, 0, 1), *, inner_radius=0.0) -> Part:
    """A flat disk (a fan about the centre) or, with ``inner_radius > 0``, an annulus."""
    a, u, v = _frame(normal)
    c = np.asarray(center, float)
    phi = 2 * np.pi * np.arange(sections) / sections
    radii = np.linspace(radius, inner_radius, rings + 1)
    if inner_radius > 0:
        verts = np.concatenate([_ring(c, a, u, v, r, 0.0, phi) for r in radii])
        faces = _grid_faces(rings + 1, sections)
    else:
        verts = np.concatenate([_ring(c, a, u, v, r, 0.0, phi) for r in radii[:-1]] + [c[None]])
        faces = np.concatenate([_grid_faces(rings, sections),
                                _fan((rings - 1) * sections, sections, rings * sections)])
    return Part(verts, faces, "plane", tuple(map(float, c)))


def closed_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, axis=(0, 0, 1)):
    """``(wall, bottom cap, top cap)``: an open cylinder and two disks (weld to close it)."""
    a, _, _ = _frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c, radius, height, sections, rings, a)
    bottom = disk(c - a * height / 2, radius, sections, 3, -a)
    top = disk(c + a * height / 2, radius, sections, 3, a)
    return wall, bottom, top


def _hemisphere(base, a, u, v, radius, sections, rings, sign):
    """UV hemisphere over the ring at ``base`` towards ``sign * a``; outward normals."""
    phi = 2 * np.pi * np.arange(sections) / sections
    theta = np.linspace(0, np.pi / 2, rings + 1)[:-1]
    verts = [base + radius * (np.cos(t) * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v) + sign * np.sin(t) * a)
             for t in theta]
    verts = np.concatenate(verts + [(base + sign * radius * a)[None]])
    faces = np.concatenate([_grid_faces(rings, sections, flip=sign < 0),
                            _fan((rings - 1) * sections, sections, rings * sections, flip=sign < 0)])
    return verts, faces


def capsule(center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, cap_rings=8, axis=(0, 0, 1)):
    """``(wall, bottom hemisphere, top hemisphere)``; ``height`` is the wall's length."""
    a, u, v = _frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c, radius, height, sections, rings, a)
    parts = [wall]
    for sign in (-1, 1):
        base = c + sign * a * height / 2
        hv, hf = _hemisphere(base, a, u, v, radius, sections, cap_rings, sign)
        parts.append(Part(hv, hf, "sphere", tuple(map(float, base)), float(radius)))
    return tuple(parts)


def tube(center=(0, 0, 0), inner_radius=0.3, outer_radius=0.5, height=2.0, sections=48, rings=8,
         axis=(0, 0, 1)):
    """``(outer wall, inner wall, bottom annulus, top annulus)``: a thick-walled pipe; the
    inner wall's normals point at the axis."""
    a, _, _ = _frame(axis)
    c = np.asarray(center, float)
    outer = open_cylinder(c, outer_radius, height, sections, rings, a)
    inner = open_cylinder(c, inner_radius, height, sections, rings, a, inward=True)
    ends = [disk(c + s * a * height / 2, outer_radius, sections, 2, s * a, inner_radius=inner_radius)
            for s in (-1, 1)]
    return outer, inner, *ends


def bent_pipe(joint=(0, 0, 0), radius=0.5, length=2.0, angle=60.0, sections=48, rings=8, axis=(0, 0, 1)):
    """``(first section, second section)``: two open cylinders of length ``length`` (along
    their axes) mitred at ``joint``; the second turns by ``angle`` degrees from ``axis``.

    The first runs along ``axis`` and ends at the joint, the second starts there; the mitre
    ellipse (the rims' shared vertices) lies in the plane that halves the bend. Each part's
    ``center`` is the midpoint of its axis segment.
    """
    a1, u, v = _frame(axis)
    t = np.radians(angle)
    a2 = np.cos(t) * a1 + np.sin(t) * u
    j = np.asarray(joint, float)
    m = a1 + a2
    m /= np.linalg.norm(m)
    phi = 2 * np.pi * np.arange(sections) / sections
    e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    q = j + radius * e - (radius * (e @ m) / (a1 @ m))[:, None] * a1        # the mitre ellipse
    s = np.linspace(0, 1, rings + 1)[:, None, None]
    first = q[None] - (1 - s) * (length + (q - j) @ a1)[None, :, None] * a1
    second = q[None] + s * (length - (q - j) @ a2)[None, :, None] * a2
    faces = _grid_faces(rings + 1, sections)
    return (Part(first.reshape(-1, 3), faces, "cylinder", tuple(j - a1 * length / 2), float(radius)),
            Part(second.reshape(-1, 3), faces, "cylinder", tuple(j + a2 * length / 2), float(radius)))


def plane_sheet(center=(0, 0, 0), size=(2.0, 2.0), divisions=(8, 8), normal=(0, 0, 1)) -> Part:
    """A flat rectangle of ``divisions`` quads (two triangles each) facing ``normal``."""
    a, u, v = _frame(normal)
    c = np.asarray(center, float)
    nu, nv = divisions
    x = np.linspace(-size[0] / 2, size[0] / 2, nu + 1)
    y = np.linspace(-size[1] / 2, size[1] / 2, nv + 1)
    verts = (c + y[:, None, None] * v + x[None, :, None] * u).reshape(-1, 3)
    return Part(verts, _grid_faces(nv + 1, nu + 1, closed=False), "plane", tuple(map(float, c)))


def weld(scene: Scene, *, tolerance: float | None = None) -> Scene:
    """Merge vertices closer than ``tolerance`` (default 1e-9 of the bounding-box diagonal);
    faces, labels and parts are kept (a face may become degenerate)."""
    v = scene.vertices
    if tolerance is None:
        tolerance = 1e-9 * float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)) or 1.0)
    key = np.round((v - v.min(axis=0)) / tolerance).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)                        # keep the first vertex of each group, in order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return Scene(v[first[order]], rank[inverse.reshape(-1)][scene.faces], scene.labels, scene.parts)


def terrain(n_faces: int, *, size=10.0, amplitude=0.4, rng=0) -> Part:
    """A bumpy height field of about ``n_faces`` triangles over a ``size`` square (a
    scan-like surface with no sphere in it: its normal lines cross nowhere in particular)."""
    rng = np.random.default_rng(rng)
    k = max(int(np.sqrt(n_faces / 2.0)), 1)
    x = np.linspace(-size / 2, size / 2, k + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    waves = sum(rng.uniform(0.3, 1.0) * np.sin(rng.uniform(0.3, 1.5) * gx + rng.uniform(0, 6))
                * np.cos(rng.uniform(0.3, 1.5) * gy + rng.uniform(0, 6)) for _ in range(4))
    z = amplitude * waves / 4.0
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    return Part(verts, _grid_faces(k + 1, k + 1, closed=False), "terrain")


def scan(n_faces: int, *, noise=2e-3, rng=0) -> Scene:
    """A scan-sized benchmark scene of about ``n_faces`` triangles: a bumpy terrain holding
    at least a third of them, a sphere of radius 1.5 (another third, as a finely subdivided UV
    sphere with its thin pole triangles) and a box, with vertex noise of ``noise`` times
    the sphere radius. Ground truth: the sphere at (0, 0, 2.5), radius 1.5."""
    third = max(n_faces // 3, 8)
    rows = max(int(np.sqrt(third / 8.0)), 4)                     # about 8 rows^2 faces
    ball = uv_sphere((0.0, 0.0, 2.5), 1.5, (rows, 2 * rows))
    block = box((3.0, 3.0, 1.0), (1.5, 1.5, 1.5), subdivisions=max(int(np.log(third / 12.0) / np.log(4.0)), 0))
    ground = terrain(max(n_faces - len(ball.faces) - len(block.faces), 2), rng=rng)   # the rest
    parts = [ground, ball, block]
    scene = combine(*parts)
    return add_noise(scene, noise * 1.5, rng=rng) if noise else scene


# --------------------------------------------------------------------------- cones, tori
def cone(apex=(0, 0, 0), half_angle=30.0, t0=0.5, t1=2.0, sections=48, rings=8, axis=(0, 0, 1), *,
         inward: bool = False) -> Part:
    """The lateral surface of a frustum of the cone with ``apex``, ``axis`` (into the nappe)
    and ``half_angle`` degrees, between heights ``t0`` and ``t1`` from the apex; outward
    normals unless ``inward`` (a countersink). ``center`` is the apex, ``radius`` the
    half-angle in radians."""
    a, u, v = _frame(axis)
    c = np.asarray(apex, float)
    k = np.tan(np.radians(half_angle))
    phi = 2 * np.pi * np.arange(sections) / sections
    verts = np.concatenate([_ring(c, a, u, v, k * h, h, phi) for h in np.linspace(t0, t1, rings + 1)])
    return Part(verts, _grid_faces(rings + 1, sections, flip=inward), "cone", tuple(map(float, c)),
                float(np.radians(half_angle)))


def torus(center=(0, 0, 0), major_radius=1.0, minor_radius=0.3, sections=64, tube=24, axis=(0, 0, 1), *,
          tube_range=(0.0, 360.0), inward: bool = False) -> Part:
    """A torus about ``axis`` (``sections`` around it, ``tube`` around the tube); with
    ``tube_range`` (degrees from the outer equator towards ``+axis``) a band of it, e.g. a
    fillet; outward normals unless ``inward`` (a groove). ``radius`` is the major radius."""
    a, u, v = _frame(axis)
    c = np.asarray(center, float)
    phi = 2 * np.pi * np.arange(sections) / sections
    e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    lo, hi = np.radians(tube_range[0]), np.radians(tube_range[1])
    full = np.isclose(hi - lo, 2 * np.pi)
    psi = lo + (hi - lo) * np.arange(tube + (0 if full else 1)) / tube
    verts = np.concatenate([c + (major_radius + minor_radius * np.cos(q)) * e + minor_radius * np.sin(q) * a
                            for q in psi])
    faces = _grid_faces(len(psi), sections, flip=inward)
    if full:
        n = len(psi) * sections
        last = np.arange(sections)
        top = (len(psi) - 1) * sections
        extra = np.concatenate([np.stack([top + last, top + (last + 1) % sections, (last + 1) % sections], 1),
                                np.stack([top + last, (last + 1) % sections, last], 1)])
        faces = np.concatenate([faces, extra[:, ::-1] if inward else extra]) % n
    return Part(verts, faces.astype(np.int64), "torus", tuple(map(float, c)), float(major_radius))


def chamfered_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, chamfer=0.1, sections=48, rings=8,
                       axis=(0, 0, 1)):
    """``(wall, chamfer cone, top cap, bottom cap)``: a cylinder whose top edge is chamfered at
    45 degrees by ``chamfer`` (weld to close it); the cone's apex is on the axis above."""
    a, _, _ = _frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c - a * chamfer / 2, radius, height - chamfer, sections, rings, a)
    top_z = height / 2
    apex = c + a * (top_z - chamfer + radius)            # 45 degrees: apex at radius above the ring
    ring = cone(apex, 45.0, radius - chamfer, radius, sections, 2, -a)
    top = disk(c + a * top_z, radius - chamfer, sections, 3, a)
    bottom = disk(c - a * top_z, radius, sections, 3, -a)
    return wall, ring, top, bottom


def filleted_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, fillet=0.15, sections=48, rings=8, tube=6,
                      axis=(0, 0, 1)):
    """``(wall, fillet torus band, top cap, bottom cap)``: a cylinder whose top edge is rounded
    by a quarter torus of tube radius ``fillet`` (``R = radius - fillet``; weld to close it)."""
    a, _, _ = _frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c - a * fillet / 2, radius, height - fillet, sections, rings, a)
    band = torus(c + a * (height / 2 - fillet), radius - fillet, fillet, sections, tube, a, tube_range=(0.0, 90.0))
    top = disk(c + a * height / 2, radius - fillet, sections, 3, a)
    bottom = disk(c - a * height / 2, radius, sections, 3, -a)
    return wall, band, top, bottom


def arc_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, arc=(0.0, 90.0), sections=12, rings=4, axis=(0, 0, 1),
                 *, inward: bool = False) -> Part:
    """A partial lateral surface (a fillet along a straight edge): the angles ``arc`` (degrees,
    about ``axis`` from the frame's first direction) of a cylinder, ``sections`` quads round."""
    a, u, v = _frame(axis)
    c = np.asarray(center, float)
    phi = np.radians(np.linspace(arc[0], arc[1], sections + 1))
    verts = np.concatenate([_ring(c, a, u, v, radius, h, phi)
                            for h in np.linspace(-height / 2, height / 2, rings + 1)])
    return Part(verts, _grid_faces(rings + 1, sections + 1, closed=False, flip=inward), "cylinder",
                tuple(map(float, c)), float(radius))


def plate_with_holes(holes, size=(2.0, 1.5), thickness=0.1, sections=32, divisions=(16, 12)):
    """A machined plate across ``z``: top and bottom sheets, four side walls and one bore
    (:func:`open_cylinder`, facing inward) per ``(x, y, r)`` of ``holes``, all sharing the axis
    ``z``. The sheets are not cut (their normals are along the axis, off every bore's band)."""
    w, d = size
    t = thickness
    walls = [plane_sheet((0, 0, t / 2), size, divisions, (0, 0, 1)),
             plane_sheet((0, 0, -t / 2), size, divisions, (0, 0, -1))]
    for sign in (-1, 1):
        walls.append(plane_sheet((sign * w / 2, 0, 0), (d, t), (divisions[1], 1), (sign, 0, 0)))
        walls.append(plane_sheet((0, sign * d / 2, 0), (w, t), (divisions[0], 1), (0, sign, 0)))
    bores = [open_cylinder((x, y, 0), r, t, sections, 2, (0, 0, 1), inward=True) for x, y, r in holes]
    return tuple(walls + bores)


def countersunk_plate(holes, thickness=0.1, sections=32, angle=45.0, divisions=(16, 12)):
    """:func:`plate_with_holes` with a countersink on each bore: a one-ring frustum of the
    cone of half-angle ``angle`` (degrees) widening from the bore's radius ``r`` to ``2 r``
    up to the top sheet, facing into the hole (:func:`cone`, ``inward``); the sheets of
    ``divisions`` quads as there. Returns ``(parts, cones)`` with ``cones`` the ``(apex,
    half-angle in radians)`` of each."""
    t = thickness
    parts, cones = list(plate_with_holes(holes, thickness=t, sections=sections, divisions=divisions)), []
    k = np.tan(np.radians(angle))
    for x, y, r in holes:
        apex = (x, y, t / 2 - 2 * r / k)
        parts.append(cone(apex=apex, half_angle=angle, t0=r / k, t1=2 * r / k, sections=sections, rings=1,
                          inward=True))
        cones.append((np.array(apex, float), float(np.radians(angle))))
    return tuple(parts), cones


def pocket_grid(shape=(3, 3), pitch=0.8, size=(0.6, 0.5), depth=0.1, fillet=0.08, sections=6):
    """A plate with ``shape`` rounded-rectangle pockets milled ``depth`` deep, ``pitch``
    apart: per pocket a floor, four flat walls one quad high (two triangles each) and four
    corner fillets of radius ``fillet`` (quarter cylinders of ``sections`` facets, one quad
    high), all facing into the pocket; the plate's top and bottom sheets are not cut.

    Every fillet shares the axis ``z`` with the others and with the walls' band, and the
    pockets stand in rows, so many fillets' normal lines meet the same points across the
    axis: the case of a milled part. Returns ``(parts, fillets)`` with ``fillets`` the
    ``(corner point, radius)`` of each quarter cylinder."""
    nx, ny = shape
    hx, hy = size[0] / 2, size[1] / 2
    r = fillet
    parts, fillets = [], []
    width, height = nx * pitch, ny * pitch
    parts.append(plane_sheet((0, 0, 0), (width, height), (2 * nx, 2 * ny), (0, 0, 1)))
    parts.append(plane_sheet((0, 0, -3 * depth), (width, height), (2 * nx, 2 * ny), (0, 0, -1)))
    a, u, v = _frame((0, 0, 1))
    for i in range(nx):
        for j in range(ny):
            cx, cy = (i - (nx - 1) / 2) * pitch, (j - (ny - 1) / 2) * pitch
            parts.append(plane_sheet((cx, cy, -depth), size, (2, 2), (0, 0, 1)))
            for sign in (-1, 1):
                parts.append(plane_sheet((cx + sign * hx, cy, -depth / 2), (2 * (hy - r), depth), (1, 1),
                                         (-sign, 0, 0)))
                parts.append(plane_sheet((cx, cy + sign * hy, -depth / 2), (2 * (hx - r), depth), (1, 1),
                                         (0, -sign, 0)))
            for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                corner = np.array([cx + sx * (hx - r), cy + sy * (hy - r), -depth / 2])
                start = float(np.degrees(np.arctan2(np.array([sx, 0, 0]) @ v, np.array([sx, 0, 0]) @ u)))
                turn = 90.0 if sx * sy > 0 else -90.0
                lo, hi = sorted((start, start + turn))
                parts.append(arc_cylinder(corner, r, depth, (lo, hi), sections, 1, (0, 0, 1), inward=True))
                fillets.append((corner, r))
    return tuple(parts), fillets


def filleted_block(extents=(1.0, 0.8, 0.5), fillet=0.1, sections=8, rings=4):
    """A block whose four edges along ``z`` are rounded by quarter cylinders of radius
    ``fillet`` (:func:`arc_cylinder`): four flat side walls, four fillets, top and bottom
    sheets (rectangles; their normals are along the fillets' axis)."""
    ex, ey, ez = extents
    fx, fy = ex / 2 - fillet, ey / 2 - fillet
    parts = [plane_sheet((0, 0, ez / 2), (ex, ey), (8, 8), (0, 0, 1)),
             plane_sheet((0, 0, -ez / 2), (ex, ey), (8, 8), (0, 0, -1))]
    for sign in (-1, 1):
        parts.append(plane_sheet((sign * ex / 2, 0, 0), (2 * fy, ez), (6, rings), (sign, 0, 0)))
        parts.append(plane_sheet((0, sign * ey / 2, 0), (2 * fx, ez), (6, rings), (0, sign, 0)))
    a, u, v = _frame((0, 0, 1))
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        corner = np.array([sx * fx, sy * fy, 0.0])
        start = float(np.degrees(np.arctan2(np.array([sx, 0, 0]) @ v, np.array([sx, 0, 0]) @ u)))
        turn = 90.0 if sx * sy > 0 else -90.0
        lo, hi = sorted((start, start + turn))
        parts.append(arc_cylinder(corner, fillet, ez, (lo, hi), sections, rings, (0, 0, 1)))
    return tuple(parts)

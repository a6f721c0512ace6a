"""The elementary shapes, each with its ground truth: spheres and caps, boxes, cylinders (open,
closed, capsules, tubes, bent pipes), disks, sheets, cones and tori."""

from __future__ import annotations

import numpy as np

from houghcore.synthetic._scene import Part, compact, trimesh_module
from houghcore.typed import Faces


def icosphere(center=(0, 0, 0), radius=1.0, subdivisions=3) -> Part:
    m = trimesh_module().creation.icosphere(subdivisions=subdivisions, radius=radius)
    return Part(
        np.asarray(m.vertices) + center,
        np.asarray(m.faces, np.int64),
        "sphere",
        tuple(map(float, center)),
        float(radius),
    )


def uv_sphere(center=(0, 0, 0), radius=1.0, count=(24, 48)) -> Part:
    """Latitude-longitude sphere: very thin triangles at the two poles."""
    m = trimesh_module().creation.uv_sphere(radius=radius, count=list(count))
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    # trimesh leaves duplicate pole vertices and zero-area pole faces; keep them: real files do too
    return Part(v + center, f, "sphere", tuple(map(float, center)), float(radius))


def sphere_cap(center=(0, 0, 0), radius=1.0, subdivisions=4, min_z=0.0, axis=(0, 0, 1)) -> Part:
    """The part of an icosphere whose face centroids satisfy ``dot(c - center, axis)/r > min_z``."""
    m = trimesh_module().creation.icosphere(subdivisions=subdivisions, radius=radius)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    keep = (v[f].mean(axis=1) @ (np.asarray(axis, float) / np.linalg.norm(axis))) / radius > min_z
    v, f = compact(v, f[keep])
    return Part(v + center, f, "sphere", tuple(map(float, center)), float(radius))


def box(center=(0, 0, 0), extents=(1, 1, 1), subdivisions=2) -> Part:
    tm = trimesh_module()
    m = tm.creation.box(extents=extents)
    v, f = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    for _ in range(subdivisions):
        v, f = tm.remesh.subdivide(v, f)
    return Part(np.asarray(v) + center, np.asarray(f, np.int64), "box", tuple(map(float, center)))


def cylinder(center=(0, 0, 0), radius=0.5, height=2.0, sections=32, axis=(0, 0, 1)) -> Part:
    tm = trimesh_module()
    m = tm.creation.cylinder(radius=radius, height=height, sections=sections)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    rot = tm.geometry.align_vectors([0, 0, 1], a)
    m.apply_transform(rot)
    return Part(
        np.asarray(m.vertices) + center,
        np.asarray(m.faces, np.int64),
        "cylinder",
        tuple(map(float, center)),
        float(radius),
    )


# --------------------------------------------------------------------------- cylinders, planes
# Builders for the cylinder and plane detectors. Walls are ring grids (``rings`` rows of
# ``sections`` quads, two triangles each, outward normals unless ``inward``); builders of
# several surfaces return a tuple of parts for ``combine(*parts)``, and :func:`weld` merges
# the coincident vertices where they meet, as in a real file.
def axis_frame(axis):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    e = np.zeros(3)
    e[int(np.argmin(np.abs(a)))] = 1.0
    u = np.cross(a, e)
    u /= np.linalg.norm(u)
    return a, u, np.cross(a, u)


def grid_faces(n_rows: int, k: int, *, closed: bool = True, flip: bool = False) -> Faces:
    """Two triangles per quad between consecutive rows of ``k`` vertices (rows stored in order)."""
    i = np.arange(n_rows - 1)[:, None] * k
    j = np.arange(k if closed else k - 1)[None, :]
    j1 = (j + 1) % k
    a, b, c, d = i + j, i + j1, i + k + j1, i + k + j
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return (f[:, ::-1] if flip else f).astype(np.int64)


def fan_faces(ring_start: int, k: int, apex: int, *, flip: bool = False) -> Faces:
    j = np.arange(k)
    f = np.stack([ring_start + j, ring_start + (j + 1) % k, np.full(k, apex)], 1)
    return (f[:, ::-1] if flip else f).astype(np.int64)


def ring_points(center, a, u, v, radius, h, phi):
    return center + h * a + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)


def open_cylinder(
    center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, axis=(0, 0, 1), *, inward: bool = False
) -> Part:
    """The lateral surface only (no caps) of a cylinder about ``center`` along ``axis``."""
    a, u, v = axis_frame(axis)
    c = np.asarray(center, float)
    phi = 2 * np.pi * np.arange(sections) / sections
    verts = np.concatenate(
        [ring_points(c, a, u, v, radius, h, phi) for h in np.linspace(-height / 2, height / 2, rings + 1)]
    )
    return Part(verts, grid_faces(rings + 1, sections, flip=inward), "cylinder", tuple(map(float, c)), float(radius))


def disk(center=(0, 0, 0), radius=0.5, sections=48, rings=3, normal=(0, 0, 1), *, inner_radius=0.0) -> Part:
    """A flat disk (a fan about the centre) or, with ``inner_radius > 0``, an annulus."""
    a, u, v = axis_frame(normal)
    c = np.asarray(center, float)
    phi = 2 * np.pi * np.arange(sections) / sections
    radii = np.linspace(radius, inner_radius, rings + 1)
    if inner_radius > 0:
        verts = np.concatenate([ring_points(c, a, u, v, r, 0.0, phi) for r in radii])
        faces = grid_faces(rings + 1, sections)
    else:
        verts = np.concatenate([ring_points(c, a, u, v, r, 0.0, phi) for r in radii[:-1]] + [c[None]])
        faces = np.concatenate(
            [grid_faces(rings, sections), fan_faces((rings - 1) * sections, sections, rings * sections)]
        )
    return Part(verts, faces, "plane", tuple(map(float, c)))


def closed_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, axis=(0, 0, 1)):
    """``(wall, bottom cap, top cap)``: an open cylinder and two disks (weld to close it)."""
    a, _, _ = axis_frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c, radius, height, sections, rings, a)
    bottom = disk(c - a * height / 2, radius, sections, 3, -a)
    top = disk(c + a * height / 2, radius, sections, 3, a)
    return wall, bottom, top


def _hemisphere(base, a, u, v, radius, sections, rings, sign):
    """UV hemisphere over the ring at ``base`` towards ``sign * a``; outward normals."""
    phi = 2 * np.pi * np.arange(sections) / sections
    theta = np.linspace(0, np.pi / 2, rings + 1)[:-1]
    circles = [
        base + radius * (np.cos(t) * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v) + sign * np.sin(t) * a)
        for t in theta
    ]
    verts = np.concatenate(circles + [(base + sign * radius * a)[None]])
    faces = np.concatenate(
        [
            grid_faces(rings, sections, flip=sign < 0),
            fan_faces((rings - 1) * sections, sections, rings * sections, flip=sign < 0),
        ]
    )
    return verts, faces


def capsule(center=(0, 0, 0), radius=0.5, height=2.0, sections=48, rings=8, cap_rings=8, axis=(0, 0, 1)):
    """``(wall, bottom hemisphere, top hemisphere)``; ``height`` is the wall's length."""
    a, u, v = axis_frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c, radius, height, sections, rings, a)
    parts = [wall]
    for sign in (-1, 1):
        base = c + sign * a * height / 2
        hv, hf = _hemisphere(base, a, u, v, radius, sections, cap_rings, sign)
        parts.append(Part(hv, hf, "sphere", tuple(map(float, base)), float(radius)))
    return tuple(parts)


def tube(center=(0, 0, 0), inner_radius=0.3, outer_radius=0.5, height=2.0, sections=48, rings=8, axis=(0, 0, 1)):
    """``(outer wall, inner wall, bottom annulus, top annulus)``: a thick-walled pipe; the
    inner wall's normals point at the axis."""
    a, _, _ = axis_frame(axis)
    c = np.asarray(center, float)
    outer = open_cylinder(c, outer_radius, height, sections, rings, a)
    inner = open_cylinder(c, inner_radius, height, sections, rings, a, inward=True)
    ends = [disk(c + s * a * height / 2, outer_radius, sections, 2, s * a, inner_radius=inner_radius) for s in (-1, 1)]
    return outer, inner, *ends


def bent_pipe(joint=(0, 0, 0), radius=0.5, length=2.0, angle=60.0, sections=48, rings=8, axis=(0, 0, 1)):
    """``(first section, second section)``: two open cylinders of length ``length`` (along
    their axes) mitred at ``joint``; the second turns by ``angle`` degrees from ``axis``.

    The first runs along ``axis`` and ends at the joint, the second starts there; the mitre
    ellipse (the rims' shared vertices) lies in the plane that halves the bend. Each part's
    ``center`` is the midpoint of its axis segment.
    """
    a1, u, v = axis_frame(axis)
    t = np.radians(angle)
    a2 = np.cos(t) * a1 + np.sin(t) * u
    j = np.asarray(joint, float)
    m = a1 + a2
    m /= np.linalg.norm(m)
    phi = 2 * np.pi * np.arange(sections) / sections
    e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    q = j + radius * e - (radius * (e @ m) / (a1 @ m))[:, None] * a1  # the mitre ellipse
    s = np.linspace(0, 1, rings + 1)[:, None, None]
    first = q[None] - (1 - s) * (length + (q - j) @ a1)[None, :, None] * a1
    second = q[None] + s * (length - (q - j) @ a2)[None, :, None] * a2
    faces = grid_faces(rings + 1, sections)
    return (
        Part(first.reshape(-1, 3), faces, "cylinder", tuple(j - a1 * length / 2), float(radius)),
        Part(second.reshape(-1, 3), faces, "cylinder", tuple(j + a2 * length / 2), float(radius)),
    )


def plane_sheet(center=(0, 0, 0), size=(2.0, 2.0), divisions=(8, 8), normal=(0, 0, 1)) -> Part:
    """A flat rectangle of ``divisions`` quads (two triangles each) facing ``normal``."""
    a, u, v = axis_frame(normal)
    c = np.asarray(center, float)
    nu, nv = divisions
    x = np.linspace(-size[0] / 2, size[0] / 2, nu + 1)
    y = np.linspace(-size[1] / 2, size[1] / 2, nv + 1)
    verts = (c + y[:, None, None] * v + x[None, :, None] * u).reshape(-1, 3)
    return Part(verts, grid_faces(nv + 1, nu + 1, closed=False), "plane", tuple(map(float, c)))


# --------------------------------------------------------------------------- cones, tori
def cone(
    apex=(0, 0, 0), half_angle=30.0, t0=0.5, t1=2.0, sections=48, rings=8, axis=(0, 0, 1), *, inward: bool = False
) -> Part:
    """The lateral surface of a frustum of the cone with ``apex``, ``axis`` (into the nappe)
    and ``half_angle`` degrees, between heights ``t0`` and ``t1`` from the apex; outward
    normals unless ``inward`` (a countersink). ``center`` is the apex, ``radius`` the
    half-angle in radians."""
    a, u, v = axis_frame(axis)
    c = np.asarray(apex, float)
    k = np.tan(np.radians(half_angle))
    phi = 2 * np.pi * np.arange(sections) / sections
    verts = np.concatenate([ring_points(c, a, u, v, k * h, h, phi) for h in np.linspace(t0, t1, rings + 1)])
    return Part(
        verts, grid_faces(rings + 1, sections, flip=inward), "cone", tuple(map(float, c)), float(np.radians(half_angle))
    )


def torus(
    center=(0, 0, 0),
    major_radius=1.0,
    minor_radius=0.3,
    sections=64,
    tube=24,
    axis=(0, 0, 1),
    *,
    tube_range=(0.0, 360.0),
    arc=(0.0, 360.0),
    inward: bool = False,
) -> Part:
    """A torus about ``axis`` (``sections`` around it, ``tube`` around the tube); with
    ``tube_range`` (degrees from the outer equator towards ``+axis``) a band of it, e.g. a
    fillet; with ``arc`` (degrees about ``axis`` from the frame's first direction, as
    :func:`houghcore.synthetic.arc_cylinder`) a sector of it, e.g. the fillet round a rounded
    corner; outward normals unless ``inward`` (a groove). ``radius`` is the major radius."""
    a, u, v = axis_frame(axis)
    c = np.asarray(center, float)
    around = bool(np.isclose(arc[1] - arc[0], 360.0))
    if around:
        phi = 2 * np.pi * np.arange(sections) / sections
    else:  # a sector: an open grid of sections + 1 meridians
        phi = np.radians(np.linspace(arc[0], arc[1], sections + 1))
    e = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    lo, hi = np.radians(tube_range[0]), np.radians(tube_range[1])
    full = around and bool(np.isclose(hi - lo, 2 * np.pi))
    psi = lo + (hi - lo) * np.arange(tube + (0 if full else 1)) / tube
    verts = np.concatenate(
        [c + (major_radius + minor_radius * np.cos(q)) * e + minor_radius * np.sin(q) * a for q in psi]
    )
    faces = grid_faces(len(psi), len(phi), closed=around, flip=inward)
    if full:
        n = len(psi) * sections
        last = np.arange(sections)
        top = (len(psi) - 1) * sections
        extra = np.concatenate(
            [
                np.stack([top + last, top + (last + 1) % sections, (last + 1) % sections], 1),
                np.stack([top + last, (last + 1) % sections, last], 1),
            ]
        )
        faces = np.concatenate([faces, extra[:, ::-1] if inward else extra]) % n
    return Part(verts, faces.astype(np.int64), "torus", tuple(map(float, c)), float(major_radius))

"""Machined parts and scenes built of the shapes: chamfered, filleted and partial cylinders, plates
with holes and countersinks, pocket grids, filleted blocks, the demo figure, terrains and
scan-like meshes of any size."""

from __future__ import annotations

import numpy as np

from houghcore.synthetic._scene import Part, Scene, add_noise, combine
from houghcore.synthetic._shapes import (
    axis_frame,
    box,
    cone,
    cylinder,
    disk,
    grid_faces,
    icosphere,
    open_cylinder,
    plane_sheet,
    ring_points,
    sphere_cap,
    torus,
    uv_sphere,
)


def demo_figure() -> Scene:
    """The built-in demo: a toy figure of spheres, cylinders and boxes (head, body, limbs)."""
    return combine(
        icosphere((0, 0, 3.2), 0.8, 4),  # head
        cylinder((0, 0, 1.6), 0.6, 1.8, 48),  # body
        sphere_cap((0, 0, 0.7), 0.6, 4, min_z=-0.05, axis=(0, 0, -1)),  # belly
        cylinder((-1.05, 0, 1.9), 0.22, 1.6, 32, axis=(1, 0, 0.6)),  # arms
        cylinder((1.05, 0, 1.9), 0.22, 1.6, 32, axis=(-1, 0, 0.6)),
        icosphere((-1.75, 0, 1.45), 0.3, 3),  # hands
        icosphere((1.75, 0, 1.45), 0.3, 3),
        box((-0.35, 0, -0.6), (0.35, 0.5, 1.2), 3),  # legs
        box((0.35, 0, -0.6), (0.35, 0.5, 1.2), 3),
        box((0, 0, -1.3), (2.4, 1.4, 0.2), 3),  # plinth
    )


def terrain(n_faces: int, *, size=10.0, amplitude=0.4, rng=0) -> Part:
    """A bumpy height field of about ``n_faces`` triangles over a ``size`` square (a
    scan-like surface with no sphere in it: its normal lines cross nowhere in particular)."""
    rng = np.random.default_rng(rng)
    k = max(int(np.sqrt(n_faces / 2.0)), 1)
    x = np.linspace(-size / 2, size / 2, k + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    waves = sum(
        rng.uniform(0.3, 1.0)
        * np.sin(rng.uniform(0.3, 1.5) * gx + rng.uniform(0, 6))
        * np.cos(rng.uniform(0.3, 1.5) * gy + rng.uniform(0, 6))
        for _ in range(4)
    )
    z = amplitude * waves / 4.0
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    return Part(verts, grid_faces(k + 1, k + 1, closed=False), "terrain")


def half_bumpy_sphere(center=(0, 0, 0), radius=1.0, subdivisions=4, *, noise=2e-3, rng=0) -> Part:
    """A closed organic-like surface: an icosphere whose lower half (z below the centre) is
    exactly the sphere and whose upper half carries smooth bumps (up to 16 % of the radius)
    and vertex noise of ``noise`` times the radius, blended in over the lowest 30 % of it, so
    that no primitive fits the upper half and the sphere's region borders faces it cannot
    take. Ground truth: the sphere (``center``, ``radius``) of the lower half."""
    part = icosphere((0, 0, 0), 1.0, subdivisions)
    r = np.asarray(part.vertices, float)
    up = np.clip(r[:, 2:] / 0.3, 0, 1)
    bumps = 1 + up * (0.12 * np.sin(4 * r[:, :1]) * np.cos(3 * r[:, 1:2]) + 0.04 * np.sin(9 * r[:, 2:]))
    jitter = up * np.random.default_rng(rng).normal(scale=noise, size=r.shape)
    v = radius * (r * bumps + jitter) + np.asarray(center, float)
    return Part(v, part.faces, "bumpy", tuple(map(float, center)), float(radius))


def scan(n_faces: int, *, noise=2e-3, rng=0) -> Scene:
    """A scan-sized benchmark scene of about ``n_faces`` triangles: a bumpy terrain holding
    at least a third of them, a sphere of radius 1.5 (another third, as a finely subdivided UV
    sphere with its thin pole triangles) and a box, with vertex noise of ``noise`` times
    the sphere radius. Ground truth: the sphere at (0, 0, 2.5), radius 1.5."""
    third = max(n_faces // 3, 8)
    rows = max(int(np.sqrt(third / 8.0)), 4)  # about 8 rows^2 faces
    ball = uv_sphere((0.0, 0.0, 2.5), 1.5, (rows, 2 * rows))
    block = box((3.0, 3.0, 1.0), (1.5, 1.5, 1.5), subdivisions=max(int(np.log(third / 12.0) / np.log(4.0)), 0))
    ground = terrain(max(n_faces - len(ball.faces) - len(block.faces), 2), rng=rng)  # the rest
    parts = [ground, ball, block]
    scene = combine(*parts)
    return add_noise(scene, noise * 1.5, rng=rng) if noise else scene


def chamfered_cylinder(center=(0, 0, 0), radius=0.5, height=2.0, chamfer=0.1, sections=48, rings=8, axis=(0, 0, 1)):
    """``(wall, chamfer cone, top cap, bottom cap)``: a cylinder whose top edge is chamfered at
    45 degrees by ``chamfer`` (weld to close it); the cone's apex is on the axis above."""
    a, _, _ = axis_frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c - a * chamfer / 2, radius, height - chamfer, sections, rings, a)
    top_z = height / 2
    apex = c + a * (top_z - chamfer + radius)  # 45 degrees: apex at radius above the ring
    ring = cone(apex, 45.0, radius - chamfer, radius, sections, 2, -a)
    top = disk(c + a * top_z, radius - chamfer, sections, 3, a)
    bottom = disk(c - a * top_z, radius, sections, 3, -a)
    return wall, ring, top, bottom


def filleted_cylinder(
    center=(0, 0, 0), radius=0.5, height=2.0, fillet=0.15, sections=48, rings=8, tube=6, axis=(0, 0, 1)
):
    """``(wall, fillet torus band, top cap, bottom cap)``: a cylinder whose top edge is rounded
    by a quarter torus of tube radius ``fillet`` (``R = radius - fillet``; weld to close it)."""
    a, _, _ = axis_frame(axis)
    c = np.asarray(center, float)
    wall = open_cylinder(c - a * fillet / 2, radius, height - fillet, sections, rings, a)
    band = torus(c + a * (height / 2 - fillet), radius - fillet, fillet, sections, tube, a, tube_range=(0.0, 90.0))
    top = disk(c + a * height / 2, radius - fillet, sections, 3, a)
    bottom = disk(c - a * height / 2, radius, sections, 3, -a)
    return wall, band, top, bottom


def arc_cylinder(
    center=(0, 0, 0),
    radius=0.5,
    height=2.0,
    arc=(0.0, 90.0),
    sections=12,
    rings=4,
    axis=(0, 0, 1),
    *,
    inward: bool = False,
) -> Part:
    """A partial lateral surface (a fillet along a straight edge): the angles ``arc`` (degrees,
    about ``axis`` from the frame's first direction) of a cylinder, ``sections`` quads round."""
    a, u, v = axis_frame(axis)
    c = np.asarray(center, float)
    phi = np.radians(np.linspace(arc[0], arc[1], sections + 1))
    verts = np.concatenate(
        [ring_points(c, a, u, v, radius, h, phi) for h in np.linspace(-height / 2, height / 2, rings + 1)]
    )
    return Part(
        verts,
        grid_faces(rings + 1, sections + 1, closed=False, flip=inward),
        "cylinder",
        tuple(map(float, c)),
        float(radius),
    )


def plate_with_holes(holes, size=(2.0, 1.5), thickness=0.1, sections=32, divisions=(16, 12)):
    """A machined plate across ``z``: top and bottom sheets, four side walls and one bore
    (:func:`open_cylinder`, facing inward) per ``(x, y, r)`` of ``holes``, all sharing the axis
    ``z``. The sheets are not cut (their normals are along the axis, off every bore's band)."""
    w, d = size
    t = thickness
    walls = [
        plane_sheet((0, 0, t / 2), size, divisions, (0, 0, 1)),
        plane_sheet((0, 0, -t / 2), size, divisions, (0, 0, -1)),
    ]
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
        parts.append(cone(apex=apex, half_angle=angle, t0=r / k, t1=2 * r / k, sections=sections, rings=1, inward=True))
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
    a, u, v = axis_frame((0, 0, 1))
    for i in range(nx):
        for j in range(ny):
            cx, cy = (i - (nx - 1) / 2) * pitch, (j - (ny - 1) / 2) * pitch
            parts.append(plane_sheet((cx, cy, -depth), size, (2, 2), (0, 0, 1)))
            for sign in (-1, 1):
                parts.append(
                    plane_sheet((cx + sign * hx, cy, -depth / 2), (2 * (hy - r), depth), (1, 1), (-sign, 0, 0))
                )
                parts.append(
                    plane_sheet((cx, cy + sign * hy, -depth / 2), (2 * (hx - r), depth), (1, 1), (0, -sign, 0))
                )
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
    parts = [
        plane_sheet((0, 0, ez / 2), (ex, ey), (8, 8), (0, 0, 1)),
        plane_sheet((0, 0, -ez / 2), (ex, ey), (8, 8), (0, 0, -1)),
    ]
    for sign in (-1, 1):
        parts.append(plane_sheet((sign * ex / 2, 0, 0), (2 * fy, ez), (6, rings), (sign, 0, 0)))
        parts.append(plane_sheet((0, sign * ey / 2, 0), (2 * fx, ez), (6, rings), (0, sign, 0)))
    a, u, v = axis_frame((0, 0, 1))
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        corner = np.array([sx * fx, sy * fy, 0.0])
        start = float(np.degrees(np.arctan2(np.array([sx, 0, 0]) @ v, np.array([sx, 0, 0]) @ u)))
        turn = 90.0 if sx * sy > 0 else -90.0
        lo, hi = sorted((start, start + turn))
        parts.append(arc_cylinder(corner, fillet, ez, (lo, hi), sections, rings, (0, 0, 1)))
    return tuple(parts)


def _quarter(axis, start, end) -> tuple[float, float]:
    """The arc (degrees, in :func:`axis_frame`'s frame of ``axis``) from direction ``start`` to
    ``end``, the short way round, as ``(lo, hi)``."""
    _, u, v = axis_frame(axis)
    a0, a1 = (float(np.degrees(np.arctan2(np.dot(d, v), np.dot(d, u)))) for d in (start, end))
    turn = (a1 - a0 + 180.0) % 360.0 - 180.0
    return min(a0, a0 + turn), max(a0, a0 + turn)


def rounded_plate(size=(2.0, 3.0), thickness=0.12, corner=0.25, fillet=0.06, sections=4, tube=3):
    """A plate with rounded corners (quarter cylinders of radius ``corner`` about ``z``) whose
    bottom edge is rounded by a fillet of radius ``fillet``: straight quarter cylinders along
    the sides, each one long strip across (a CAD export's tessellation), joined round the
    corners by quarter tori (``R = corner - fillet``, ``r = fillet``) of ``sections`` by
    ``tube`` quads. Parts: top, bottom, the four walls, the four corner walls, the four
    straight fillets, the four corner tori (in that order; ``center`` and ``radius`` of a
    torus part are its centre and major radius)."""
    hx, hy = size[0] / 2, size[1] / 2
    t, r, rc = float(thickness), float(fillet), float(corner)
    z = np.array([0.0, 0.0, 1.0])
    parts = [
        plane_sheet((0, 0, t), (2 * (hx - rc), 2 * (hy - rc)), (4, 6), (0, 0, 1)),
        plane_sheet((0, 0, 0), (2 * (hx - rc), 2 * (hy - rc)), (4, 6), (0, 0, -1)),
    ]
    for sign in (-1, 1):
        parts.append(plane_sheet((sign * hx, 0, (t + r) / 2), (2 * (hy - rc), t - r), (6, 1), (sign, 0, 0)))
        parts.append(plane_sheet((0, sign * hy, (t + r) / 2), (2 * (hx - rc), t - r), (4, 1), (0, sign, 0)))
    corners = [(sx, sy) for sx in (1, -1) for sy in (1, -1)]
    for sx, sy in corners:
        c = np.array([sx * (hx - rc), sy * (hy - rc), (t + r) / 2])
        arc = _quarter(z, (sx, 0, 0), (0, sy, 0))
        parts.append(arc_cylinder(c, rc, t - r, arc, 2 * sections, 1, z))
    x_axis, y_axis = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    for sign in (-1, 1):
        c = np.array([sign * (hx - r), 0.0, r])
        parts.append(arc_cylinder(c, r, 2 * (hy - rc), _quarter(y_axis, (sign, 0, 0), (0, 0, -1)), tube, 1, y_axis))
        c = np.array([0.0, sign * (hy - r), r])
        parts.append(arc_cylinder(c, r, 2 * (hx - rc), _quarter(x_axis, (0, sign, 0), (0, 0, -1)), tube, 1, x_axis))
    for sx, sy in corners:
        c = np.array([sx * (hx - rc), sy * (hy - rc), r])
        arc = _quarter(z, (sx, 0, 0), (0, sy, 0))
        parts.append(torus(c, rc - r, r, sections, tube, z, tube_range=(-90.0, 0.0), arc=arc))
    return tuple(parts)

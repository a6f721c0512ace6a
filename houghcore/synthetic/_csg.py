"""Machined parts made as a CAD program makes them: a stock solid, then bores, counterbores,
drilled blind holes, countersinks, chamfers, fillets and grooves cut or added by mesh booleans
(manifold3d, the boolean engine trimesh uses; an optional dependency, imported on use).

Each circle is tessellated as a CAD export does it, by a chord tolerance: ``segments(r)``
edges, so a small hole has fewer than a large boss. Every builder returns a :class:`Machined`:
the watertight part and the ground truth of its curved features (every bore's axis and radius,
every cone's apex and half angle, every fillet's torus), which the tests look for among the
primitives found.

``chord`` sets the tolerance of a builder's export (a coarse export: 0.05 mm, five times the
default). ``creases=True`` keeps what a mesh boolean leaves when two solids meet on one circle
tessellated two ways (a fillet ring whose inner circle is the boss's, a countersink whose
narrow end is the hole's): thin slits, far thinner than any budget, whose two walls face
opposite ways.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from houghcore.synthetic._scene import Part

#: The chord tolerance of the export, in part units (millimetres): 0.01 mm.
CHORD = 0.01


def segments(radius: float, chord: float = CHORD) -> int:
    """Edges of a circle of ``radius`` whose chords stay within ``chord`` of it (at least 12)."""
    return max(12, math.ceil(math.pi / math.acos(max(-1.0, 1.0 - chord / radius))))


@dataclass(frozen=True)
class Machined:
    """A part and the ground truth of its curved features (``dict`` each, with its ``kind``:
    cylinder ``point, axis, radius``; cone ``apex, axis, half_angle``; torus ``center, axis,
    major_radius, minor_radius``)."""

    part: Part
    features: list = field(default_factory=list)


def _manifold():
    import manifold3d

    return manifold3d


def _cylinder(r, h, at=(0.0, 0.0, 0.0), r_top=None, n=None, chord=CHORD):
    """A frustum from radius ``r`` at ``at`` up ``h`` along +z to ``r_top`` (default ``r``),
    ``n`` edges round (default: by the ``chord`` tolerance)."""
    m = _manifold()
    top = r if r_top is None else r_top
    return m.Manifold.cylinder(h, r, top, n or segments(max(r, top), chord)).translate(tuple(map(float, at)))


def _box(lo, hi):
    m = _manifold()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return m.Manifold.cube(tuple((hi - lo).tolist())).translate(tuple(lo.tolist()))


def _revolve(profile, n):
    m = _manifold()
    return m.CrossSection([[tuple(map(float, p)) for p in profile]]).revolve(n)


def _quarter(cx, cz, r, a0, a1, k=10):
    t = np.linspace(a0, a1, k)
    return [(cx + r * math.cos(a), cz + r * math.sin(a)) for a in t]


def _union(parts):
    m = _manifold()
    return m.Manifold.batch_boolean(list(parts), m.OpType.Add)


def _part(solid, kind: str) -> Part:
    g = solid.to_mesh64()
    return Part(np.asarray(g.vert_properties, np.float64)[:, :3].copy(), np.asarray(g.tri_verts, np.int64), kind)


def _z_cylinder(x, y, r):
    return {"kind": "cylinder", "point": (x, y, 0.0), "axis": (0.0, 0.0, 1.0), "radius": r}


def bored_block(grid=(6, 5), size=(120.0, 80.0, 30.0), *, chord: float = CHORD) -> Machined:
    """A block with a grid of holes in three kinds, in turn: a through bore (r 3), a bore
    (r 3.3) with a counterbore (r 5.5, 6 deep), a blind drilled hole (r 2.5, 18 deep) with a
    118 degree drill point (a cone).

    Examples
    --------
    >>> from houghcore import synthetic
    >>> block = synthetic.bored_block(grid=(3, 1))
    >>> sorted({f["kind"] for f in block.features}), len(block.features)
    (['cone', 'cylinder'], 5)
    """
    sx, sy, sz = size
    cuts, truth = [], []
    for i in range(grid[0]):
        for j in range(grid[1]):
            x, y = sx * (i + 0.5) / grid[0], sy * (j + 0.5) / grid[1]
            kind = (i + j) % 3
            if kind == 0:
                cuts.append(_cylinder(3.0, sz + 2, (x, y, -1), chord=chord))
                truth.append(_z_cylinder(x, y, 3.0))
            elif kind == 1:
                cuts += [
                    _cylinder(3.3, sz + 2, (x, y, -1), chord=chord),
                    _cylinder(5.5, 7.0, (x, y, sz - 6), chord=chord),
                ]
                truth += [_z_cylinder(x, y, 3.3), _z_cylinder(x, y, 5.5)]
            else:
                depth, r, half = 18.0, 2.5, math.radians(59.0)
                tip = r / math.tan(half)
                cuts += [
                    _cylinder(r, depth + 1, (x, y, sz - depth), chord=chord),
                    _cylinder(0.0, tip, (x, y, sz - depth - tip), r_top=r, n=segments(r, chord), chord=chord),
                ]
                truth += [
                    _z_cylinder(x, y, r),
                    {"kind": "cone", "apex": (x, y, sz - depth - tip), "axis": (0.0, 0.0, 1.0), "half_angle": half},
                ]
    return Machined(_part(_box((0, 0, 0), size) - _union(cuts), "bored_block"), truth)


def bearing_holder(*, creases: bool = False, chord: float = CHORD) -> Machined:
    """A base plate (100 x 60 x 12) with four countersunk bolt holes, a boss (r 25, 30 high)
    filleted to the plate (r 4: a torus), a through bore (r 16) chamfered at its bottom (a
    cone) and a bearing seat (r 20, 10 deep) at its top.

    Examples
    --------
    >>> from houghcore import synthetic
    >>> holder = synthetic.bearing_holder()
    >>> [f["kind"] for f in holder.features].count("cone")
    5
    """
    fillet, boss, bore = 4.0, 25.0, 16.0
    n_boss = segments(boss, chord)
    ring = [(boss, 12.0), (boss + fillet, 12.0)] + _quarter(boss + fillet, 12 + fillet, fillet, -math.pi / 2, -math.pi)[
        1:
    ]
    body = _union(
        [
            _box((-50, -30, 0), (50, 30, 12)),
            _cylinder(boss, 30.0, (0, 0, 12), n=n_boss, chord=chord),
            _revolve(ring, segments(boss + fillet, 2 * chord) if creases else n_boss),
        ]
    )
    cuts = [
        _cylinder(bore, 50.0, (0, 0, -1), chord=chord),
        _cylinder(20.0, 10.01, (0, 0, 32), chord=chord),
        _cylinder(
            bore + 1.5, 1.5, (0, 0, -1e-4), r_top=bore, n=None if creases else segments(bore, chord), chord=chord
        ),
    ]
    truth = [
        _z_cylinder(0, 0, boss),
        _z_cylinder(0, 0, bore),
        _z_cylinder(0, 0, 20.0),
        {
            "kind": "torus",
            "center": (0, 0, 12 + fillet),
            "axis": (0, 0, 1),
            "major_radius": boss + fillet,
            "minor_radius": fillet,
        },
        {"kind": "cone", "apex": (0, 0, bore + 1.5), "axis": (0, 0, -1), "half_angle": math.pi / 4},
    ]
    for x in (-40.0, 40.0):
        for y in (-20.0, 20.0):
            r = 3.2
            cuts += [
                _cylinder(r, 14.0, (x, y, -1), chord=chord),
                _cylinder(
                    r, r, (x, y, 12 - r + 1e-4), r_top=2 * r, n=None if creases else segments(r, chord), chord=chord
                ),
            ]
            truth += [
                _z_cylinder(x, y, r),
                {"kind": "cone", "apex": (x, y, 12 - 2 * r), "axis": (0, 0, 1), "half_angle": math.pi / 4},
            ]
    return Machined(_part(body - _union(cuts), "bearing_holder"), truth)


def sensor_housing(*, chord: float = CHORD) -> Machined:
    """A turned housing: a flange (r 35, 8 thick) with six bolt holes (r 2.7), a tube (r 20,
    bore r 12) filleted to the flange (r 4: a torus), a chamfer at its top (a cone), an O-ring
    groove (r 18.2 to 21, 3 wide) and a radial port (r 4) through the tube's wall.

    Examples
    --------
    >>> from houghcore import synthetic
    >>> housing = synthetic.sensor_housing()
    >>> [f["kind"] for f in housing.features].count("cylinder")
    11
    """
    n = segments(35.0, 2 * chord)
    profile = (
        [(12.0, 0.0), (35.0, 0.0), (35.0, 8.0)]
        + _quarter(24.0, 12.0, 4.0, -math.pi / 2, -math.pi)[:-1]
        + [(20.0, 12.0), (20.0, 46.0), (18.5, 47.5), (12.0, 47.5)]
    )
    body = _revolve(profile, n) - _revolve([(18.2, 30), (21, 30), (21, 33), (18.2, 33)], n)
    cuts = [
        _cylinder(2.7, 10.0, (29 * math.cos(a), 29 * math.sin(a), -1), chord=chord)
        for a in (2 * math.pi * k / 6 for k in range(6))
    ]
    cuts.append(_cylinder(4.0, 30.0, chord=chord).rotate((0.0, 90.0, 0.0)).translate((0.0, 0.0, 25.0)))
    truth = [
        _z_cylinder(0, 0, 12.0),
        _z_cylinder(0, 0, 20.0),
        _z_cylinder(0, 0, 18.2),
        _z_cylinder(0, 0, 35.0),
        {"kind": "cylinder", "point": (0, 0, 25.0), "axis": (1.0, 0, 0), "radius": 4.0},
        {"kind": "torus", "center": (0, 0, 12.0), "axis": (0, 0, 1), "major_radius": 24.0, "minor_radius": 4.0},
        {"kind": "cone", "apex": (0, 0, 47.5 + 18.5), "axis": (0, 0, -1), "half_angle": math.pi / 4},
    ]
    truth += [_z_cylinder(29 * math.cos(a), 29 * math.sin(a), 2.7) for a in (2 * math.pi * k / 6 for k in range(6))]
    return Machined(_part(body - _union(cuts), "sensor_housing"), truth)


def pocketed_plate(
    grid=(6, 4), pocket=(10.0, 8.0), corner=1.5, depth=3.0, size=(100.0, 60.0, 10.0), *, chord: float = CHORD
) -> Machined:
    """A plate with a grid of rounded-rectangle pockets milled ``depth`` deep, each with
    four corner fillets of radius ``corner`` (quarter cylinders) and four flat walls. In rows
    the walls are coplanar, so their normal lines coincide, as on a milled part.

    Examples
    --------
    >>> from houghcore import synthetic
    >>> plate = synthetic.pocketed_plate(grid=(2, 1))
    >>> len(plate.features), plate.features[0]["radius"]
    (8, 1.5)
    """
    m = _manifold()
    sx, sy, sz = size
    cuts, truth = [], []
    for i in range(grid[0]):
        for j in range(grid[1]):
            cx, cy = sx * (i + 0.5) / grid[0], sy * (j + 0.5) / grid[1]
            corners = [
                (cx + a * (pocket[0] / 2 - corner), cy + b * (pocket[1] / 2 - corner)) for a in (-1, 1) for b in (-1, 1)
            ]
            posts = [_cylinder(corner, depth + 1, (x, y, sz - depth), chord=chord) for x, y in corners]
            cuts.append(m.Manifold.batch_hull(posts))
            truth += [_z_cylinder(x, y, corner) for x, y in corners]
    return Machined(_part(_box((0, 0, 0), size) - _union(cuts), "pocketed_plate"), truth)


def polygon_pockets(grid=(5, 4), sides=8, radius=4.0, depth=2.0, twist=7.0, size=(100.0, 60.0, 10.0)) -> Machined:
    """A plate with a grid of regular ``sides``-gon pockets ``depth`` deep, each turned
    ``twist`` degrees more than the last: every wall is a plane of its own, a quad of two
    triangles, too small for the plane Hough to see among the plate's big faces.

    Examples
    --------
    >>> from houghcore import synthetic
    >>> plate = synthetic.polygon_pockets(grid=(2, 1))
    >>> plate.part.kind, plate.features
    ('polygon_pockets', [])
    """
    m = _manifold()
    sx, sy, sz = size
    cuts = [
        m.Manifold.cylinder(depth + 1, radius, radius, sides)
        .rotate((0.0, 0.0, twist * (i * grid[1] + j)))
        .translate((sx * (i + 0.5) / grid[0], sy * (j + 0.5) / grid[1], sz - depth))
        for i in range(grid[0])
        for j in range(grid[1])
    ]
    return Machined(_part(_box((0, 0, 0), size) - _union(cuts), "polygon_pockets"), [])


__all__ = [
    "CHORD",
    "Machined",
    "bearing_holder",
    "bored_block",
    "pocketed_plate",
    "polygon_pockets",
    "segments",
    "sensor_housing",
]

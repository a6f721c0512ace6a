"""CAD parts made in a B-rep kernel and tessellated as an STL exporter does, every triangle
labelled with the true surface it was cut from.

The meshes of :mod:`houghcore.synthetic._csg` are made by mesh booleans: their truth is what
the builder put in. Here a part is made as a CAD program makes it, in OpenCascade through
``build123d`` (optional dependencies of the ``bench`` and ``test`` extras, imported inside the
functions, so ``import houghcore`` never needs them): a solid, then holes, counterbores,
countersinks, bosses, slots, chamfers and fillets, the kernel computing every blend. Each
B-rep face is then tessellated by the kernel's mesher (``BRepMesh_IncrementalMesh``, what
exporters call) at a linear deflection given as a fraction of the part's bounding-box
diagonal and an angular deflection, and each triangle records its face and that face's
surface as the kernel knows it (``BRepAdaptor_Surface``): the kind (plane, cylinder, cone,
sphere, torus, or ``other`` for B-splines, offsets, extrusions) and its exact parameters.

Faces lying on one geometric surface (a bore cut in two by a groove, the two halves of a
split plane) are one *surface*: same kind, parameters equal within ``1e-6`` of the diagonal.
The triangles of all faces are welded into one mesh: BRepMesh tessellates an edge shared by
two faces once, so their boundary nodes coincide; they are still merged by position (within
``1e-9`` of the diagonal) to be safe. The triangles on a degenerated edge (the pole of a
corner blend's sphere) collapse to segments and are dropped: the mesh is watertight.

:data:`PARTS` names the builders; :func:`labelled` builds and tessellates one;
:func:`distance` is the distance of points to a recorded surface (the tests check every
triangle against its own); :func:`chord_deviation` how far each surface's triangles leave
it (what an error budget below it cannot accept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "FINE",
    "COARSE",
    "PARTS",
    "Surface",
    "Labelled",
    "plate_holes",
    "bracket",
    "bushing",
    "filleted_block",
    "boss_block",
    "turned_shaft",
    "pocket_plate",
    "grip",
    "pipe_elbow",
    "hex_nut",
    "hex_bolt",
    "flange",
    "washer",
    "ball_bearing",
    "build",
    "tessellate",
    "labelled",
    "distance",
    "chord_deviation",
    "face_distance",
]

#: ``(linear, angular)`` deflections of a fine export: 0.05 % of the diagonal, 0.1 rad.
FINE = (0.0005, 0.1)
#: ``(linear, angular)`` deflections of a coarse export: 1 % of the diagonal, 0.5 rad.
COARSE = (0.01, 0.5)

#: The kinds a face's surface may have; the kernel's other surface types are ``other``.
KINDS = ("plane", "cylinder", "cone", "sphere", "torus", "other")


@dataclass(frozen=True)
class Surface:
    """A true surface of a part: its ``kind`` (:data:`KINDS`), its exact ``parameters``
    (plane ``normal, offset``; cylinder ``point, axis, radius``; cone ``apex, axis,
    half_angle``; sphere ``center, radius``; torus ``center, axis, major_radius,
    minor_radius``; ``other``: its kernel ``type``), its ``area`` (the kernel's, of its
    faces) and the ids of the B-rep ``faces`` on it.

    Directions are unit vectors; a plane's or an axis's sign is made unique (its largest
    component positive), a cone's axis points from its apex into the cone, a cylinder's or a
    torus's point is the one of its axis nearest the origin.
    """

    kind: str
    parameters: dict
    area: float
    faces: tuple = ()


@dataclass(frozen=True)
class Labelled:
    """A tessellated part and the truth of each of its triangles.

    Parameters
    ----------
    name : str
    vertices : ndarray, shape (n, 3)
        Welded: the faces of adjacent B-rep faces share their boundary vertices.
    faces : ndarray of int, shape (m, 3)
        Counter-clockwise seen from outside the solid.
    face_id : ndarray of int, shape (m,)
        The B-rep face each triangle comes from (the kernel's order, from 0).
    face_surface : ndarray of int, shape (m,)
        Each triangle's true surface, an index into ``surfaces``.
    surfaces : list of Surface
    deflection : float
        The linear deflection of the tessellation, in part units.
    angular : float
        Its angular deflection, in radians.
    diagonal : float
        The part's bounding-box diagonal.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_id: np.ndarray
    face_surface: np.ndarray
    surfaces: list = field(default_factory=list)
    deflection: float = 0.0
    angular: float = 0.0
    diagonal: float = 0.0

    @property
    def kinds(self) -> list:
        """The kind of each surface."""
        return [s.kind for s in self.surfaces]


# -- the parts ------------------------------------------------------------------------------


def plate_holes():
    """A plate 80 x 50 x 12 with a through bore (r 6), a counterbored hole (r 3.3, the
    counterbore r 5.5 and 5 deep) and a 90 degree countersunk hole (r 3, the countersink
    r 6): 7 planes, 4 cylinders, 1 cone."""
    from build123d import Box, BuildPart, CounterBoreHole, CounterSinkHole, Hole, Locations

    with BuildPart() as plate:
        Box(80, 50, 12)
        with Locations((-25, 0, 6)):
            Hole(radius=6)
        with Locations((0, 0, 6)):
            CounterBoreHole(radius=3.3, counter_bore_radius=5.5, counter_bore_depth=5)
        with Locations((25, 0, 6)):
            CounterSinkHole(radius=3, counter_sink_radius=6, counter_sink_angle=90)
    return plate.part


def bracket():
    """An angle bracket: a base 8 thick ending in a half round (r 15) with a boss on it
    (r 10, 8 high) and a bore through both (r 5), a through slot (16 between centres, 8
    wide) and an upright wall: 10 planes, 5 cylinders."""
    from build123d import Align, Box, Circle, Cylinder, Pos, Rectangle, SlotCenterToCenter, extrude

    base = extrude(Rectangle(60, 30, align=(Align.MIN, Align.CENTER)) + Pos(60, 0) * Circle(15), 8)
    boss = Pos(60, 0, 8) * Cylinder(10, 8, align=(Align.CENTER, Align.CENTER, Align.MIN))
    wall = Box(8, 30, 40, align=(Align.MIN, Align.CENTER, Align.MIN))
    part = base + boss + wall
    part -= Pos(60, 0, 0) * Cylinder(5, 40)
    part -= Pos(30, 0, 4) * extrude(SlotCenterToCenter(16, 8), 10, both=True)
    return part


def bushing():
    """A flanged bushing turned about z: the flange (r 25, 6 thick), the body (r 15, 36
    long), the bore (r 10), each end's outer and bore edges chamfered 1 x 45 degrees: 3
    planes, 3 cylinders, 4 cones."""
    from build123d import Axis, GeomType, Plane, Polyline, chamfer, make_face, revolve

    profile = [(10, 0), (25, 0), (25, 6), (15, 6), (15, 36), (10, 36)]
    part = revolve(Plane.XZ * make_face(Polyline(*profile, close=True)), Axis.Z)
    circles = list(part.edges().filter_by(GeomType.CIRCLE).group_by(Axis.Z))  # by height, the ends first and last
    return chamfer(circles[-1] + circles[0], 1.0)


def filleted_block():
    """A block 40 x 30 x 20 with every edge filleted (r 4): 6 planes, 12 cylinders (the
    edge fillets) and 8 spheres (the corner blends)."""
    from build123d import Box, fillet

    return fillet(Box(40, 30, 20).edges(), 4)


def boss_block():
    """A block 60 x 40 x 10 with its vertical edges rounded (r 5), a boss on top (r 10, 15
    high) filleted to the block (r 3, a torus) and chamfered at its top (1.5, a cone), a
    bore (r 4) through both: 7 planes, 6 cylinders, 1 torus, 1 cone."""
    from build123d import Align, Axis, Box, Cylinder, GeomType, Pos, chamfer, fillet

    part = Box(60, 40, 10, align=(Align.CENTER, Align.CENTER, Align.MIN))
    part = fillet(part.edges().filter_by(Axis.Z), 5)
    part += Pos(0, 0, 10) * Cylinder(10, 15, align=(Align.CENTER, Align.CENTER, Align.MIN))
    rim = [e for e in part.edges().filter_by(GeomType.CIRCLE) if abs(e.radius - 10) < 1e-9]
    part = fillet([e for e in rim if abs(e.center().Z - 10) < 1e-9], 3)
    rim = [e for e in part.edges().filter_by(GeomType.CIRCLE) if abs(e.radius - 10) < 1e-9]
    part = chamfer([max(rim, key=lambda e: e.center().Z)], 1.5)
    return part - Cylinder(4, 100)


def turned_shaft():
    """A shaft turned about z: a body (r 10, 40 long) with a round groove (a torus, r 2
    about a circle of r 10) and its end chamfered (1, a cone), a taper (a cone, to r 6 over
    15), a neck (r 6) and a domed end (a sphere, r 6): 1 plane, 2 cylinders (the body, cut
    in two faces by the groove, and the neck), 2 cones, 1 torus, 1 sphere."""
    from build123d import Axis, GeomType, Plane, Polyline, Pos, Sphere, Torus, chamfer, make_face, revolve

    profile = [(0, 0), (10, 0), (10, 40), (6, 55), (6, 60), (0, 60)]
    part = revolve(Plane.XZ * make_face(Polyline(*profile, close=True)), Axis.Z)
    part -= Pos(0, 0, 20) * Torus(10, 2)
    part += Pos(0, 0, 60) * Sphere(6)
    return chamfer(part.edges().filter_by(GeomType.CIRCLE).sort_by(Axis.Z)[0], 1.0)


def pocket_plate():
    """A plate 80 x 60 x 15 with a pocket 50 x 30, 8 deep, its vertical corners rounded (r 6)
    and its floor filleted (r 2): the floor's straight fillets are cylinders, its corners
    tori (R 4, r 2): 11 planes, 8 cylinders, 4 tori."""
    from build123d import Align, Axis, Box, Pos, RectangleRounded, extrude, fillet

    part = Box(80, 60, 15, align=(Align.CENTER, Align.CENTER, Align.MIN)) - Pos(0, 0, 7) * extrude(
        RectangleRounded(50, 30, 6), 10
    )
    (floor,) = part.faces().filter_by(Axis.Z).filter_by_position(Axis.Z, 6.9, 7.1)
    return fillet(floor.edges(), 2)


def grip():
    """A handle turned about z whose grip is a B-spline profile revolved (a surface of
    revolution, no primitive kind: ``other``), bored through (r 2): 2 planes, 1 cylinder,
    1 other."""
    from build123d import Axis, BuildLine, BuildSketch, Cylinder, Plane, Polyline, Spline, make_face, revolve

    points = [(4, 0), (7, 10), (5, 25), (8, 40), (4, 45)]
    with BuildSketch(Plane.XZ) as profile:
        with BuildLine(Plane.XZ):
            Spline(*points)
            Polyline(points[-1], (0, 45), (0, 0), points[0])
        make_face()
    return revolve(profile.sketch, Axis.Z) - Cylinder(2, 200)


# -- standard parts, as a parts library holds them ---------------------------------------------


def _hex_chamfer(h: float, across_flats: float, top: bool, bottom: bool):
    """A hexagonal prism ``h`` high, ``across_flats`` wide, its corners chamfered at 30
    degrees at the top and/or bottom as a nut's or a bolt head's are (the solid of revolution
    that cuts them: a cone each end, one B-rep face with six corners)."""
    import math

    from build123d import Axis, Plane, Polyline, RegularPolygon, extrude, make_face, revolve

    body = extrude(RegularPolygon(across_flats / math.sqrt(3), 6), h)
    r0 = 0.95 * across_flats / 2  # the chamfer starts just inside the flats
    big = across_flats / math.sqrt(3) + 1
    rise = (big - r0) * math.tan(math.radians(30))
    low = [(0, 0), (r0, 0), (big, rise)] if bottom else [(0, 0), (big, 0)]
    high = [(big, h - rise), (r0, h), (0, h)] if top else [(big, h), (0, h)]
    return body & revolve(Plane.XZ * make_face(Polyline(*low, *high, close=True)), Axis.Z)


def pipe_elbow():
    """A 90 degree pipe elbow (bend radius 40; the pipe r 12 outside, r 9 inside) with a
    straight stub 20 long at each end: 2 tori (the bend's walls), 4 cylinders (the stubs'
    walls), 2 planes (the annular ends)."""
    from build123d import Axis, Circle, Plane, Pos, extrude, revolve

    def ring(plane):
        return plane * Pos(40, 0) * (Circle(12) - Circle(9))

    return revolve(ring(Plane.XZ), Axis.Z, 90) + extrude(ring(Plane.XZ), 20) + extrude(ring(Plane.YZ), -20)


def hex_nut():
    """A hex nut (13 across the flats, 6.5 high) chamfered at 30 degrees at both ends, bored
    r 4: 8 planes, 1 cylinder, 2 cones."""
    from build123d import Cylinder

    return _hex_chamfer(6.5, 13, True, True) - Cylinder(4, 40)


def hex_bolt():
    """A hex bolt: the head (13 across the flats, 5.3 high, its top chamfered at 30 degrees),
    the shank (r 4, 30 long) with its end chamfered (0.8 x 45 degrees): 9 planes, 1 cylinder,
    2 cones."""
    from build123d import Align, Axis, Cylinder, GeomType, Pos, chamfer

    shank = Pos(0, 0, -30) * Cylinder(4, 30, align=(Align.CENTER, Align.CENTER, Align.MIN))
    shank = chamfer(shank.edges().filter_by(GeomType.CIRCLE).sort_by(Axis.Z)[0], 0.8)
    return _hex_chamfer(5.3, 13, True, False) + shank


def flange():
    """A weld-neck style flange: the disc (r 60, 12 thick) with a raised face (r 54, 2 high:
    a short band of a large cylinder), a hub behind (r 30, 20 long), a bore (r 20) and 8
    bolt holes (r 5 on a circle of r 45): 4 planes, 12 cylinders."""
    from build123d import Align, Cylinder, PolarLocations, Pos

    up = (Align.CENTER, Align.CENTER, Align.MIN)
    part = Cylinder(60, 12, align=up) + Pos(0, 0, 12) * Cylinder(54, 2, align=up)
    part += Pos(0, 0, -20) * Cylinder(30, 20, align=up)
    part -= Cylinder(20, 200)
    for loc in PolarLocations(45, 8):
        part -= loc * Cylinder(5, 200)
    return part


def washer():
    """A plain washer (r 12 outside, r 6.4 inside, 1.6 thick: its walls are short bands):
    2 planes, 2 cylinders."""
    from build123d import Align, Cylinder

    return Cylinder(12, 1.6, align=(Align.CENTER, Align.CENTER, Align.MIN)) - Cylinder(6.4, 10)


def ball_bearing():
    """A deep-groove ball bearing: the outer ring (r 20 to 16, 8 wide) and the inner ring
    (r 12 to 8) with their raceway grooves (one torus, R 14, r 3.3), and 8 balls (r 3.1 on
    the pitch circle, clear of the grooves): 2 planes, 4 cylinders, 1 torus, 8 spheres."""
    from build123d import Cylinder, PolarLocations, Sphere, Torus

    part = Cylinder(20, 8) - Cylinder(16, 20) - Torus(14, 3.3)
    part += Cylinder(12, 8) - Cylinder(8, 20) - Torus(14, 3.3)
    for loc in PolarLocations(14, 8):
        part += loc * Sphere(3.1)
    return part


#: The parts by name, and the surfaces by kind each is built with.
PARTS = {
    "plate_holes": (plate_holes, {"plane": 7, "cylinder": 4, "cone": 1}),
    "bracket": (bracket, {"plane": 10, "cylinder": 5}),
    "bushing": (bushing, {"plane": 3, "cylinder": 3, "cone": 4}),
    "filleted_block": (filleted_block, {"plane": 6, "cylinder": 12, "sphere": 8}),
    "boss_block": (boss_block, {"plane": 7, "cylinder": 6, "torus": 1, "cone": 1}),
    "turned_shaft": (turned_shaft, {"plane": 1, "cylinder": 2, "cone": 2, "torus": 1, "sphere": 1}),
    "pocket_plate": (pocket_plate, {"plane": 11, "cylinder": 8, "torus": 4}),
    "grip": (grip, {"plane": 2, "cylinder": 1, "other": 1}),
    "pipe_elbow": (pipe_elbow, {"plane": 2, "cylinder": 4, "torus": 2}),
    "hex_nut": (hex_nut, {"plane": 8, "cylinder": 1, "cone": 2}),
    "hex_bolt": (hex_bolt, {"plane": 9, "cylinder": 1, "cone": 2}),
    "flange": (flange, {"plane": 4, "cylinder": 12}),
    "washer": (washer, {"plane": 2, "cylinder": 2}),
    "ball_bearing": (ball_bearing, {"plane": 2, "cylinder": 4, "torus": 1, "sphere": 8}),
}


def build(name: str):
    """The B-rep solid (a ``build123d`` shape) of the part ``name`` (a key of :data:`PARTS`)."""
    return PARTS[name][0]()


# -- tessellation and truth -----------------------------------------------------------------


def _vec(v) -> np.ndarray:
    return np.array([v.X(), v.Y(), v.Z()], np.float64)


def _unique_sign(d: np.ndarray) -> np.ndarray:
    return d if d[np.argmax(np.abs(d))] > 0 else -d


def _on_axis(point: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The point of the line through ``point`` along ``axis`` nearest the origin."""
    return point - axis * float(point @ axis)


def _surface_of(face) -> tuple:
    """``(kind, parameters)`` of a ``TopoDS_Face``'s surface, from the kernel's adaptor."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Cone, GeomAbs_Cylinder, GeomAbs_Plane, GeomAbs_Sphere, GeomAbs_Torus

    s = BRepAdaptor_Surface(face)
    t = s.GetType()
    if t == GeomAbs_Plane:
        pl = s.Plane()
        n = _unique_sign(_vec(pl.Axis().Direction()))
        return "plane", {"normal": n, "offset": float(n @ _vec(pl.Location()))}
    if t == GeomAbs_Cylinder:
        c = s.Cylinder()
        a = _unique_sign(_vec(c.Axis().Direction()))
        return "cylinder", {"point": _on_axis(_vec(c.Location()), a), "axis": a, "radius": c.Radius()}
    if t == GeomAbs_Cone:
        c = s.Cone()
        semi = c.SemiAngle()
        a = _vec(c.Axis().Direction()) * math.copysign(1.0, semi)  # from the apex into the cone
        return "cone", {"apex": _vec(c.Apex()), "axis": a, "half_angle": abs(semi)}
    if t == GeomAbs_Sphere:
        c = s.Sphere()
        return "sphere", {"center": _vec(c.Location()), "radius": c.Radius()}
    if t == GeomAbs_Torus:
        c = s.Torus()
        return "torus", {
            "center": _vec(c.Location()),
            "axis": _unique_sign(_vec(c.Axis().Direction())),
            "major_radius": c.MajorRadius(),
            "minor_radius": c.MinorRadius(),
        }
    return "other", {"type": str(t).split(".")[-1]}


def _same(kind: str, p: dict, q: dict, tol: float) -> bool:
    """Whether two parameter sets of one kind are one surface: lengths within ``tol``,
    directions and angles within ``1e-6``."""
    if kind == "other":
        return False
    for key, a in p.items():
        within = 1e-6 if key in ("normal", "axis", "half_angle") else tol
        if np.max(np.abs(np.asarray(a) - np.asarray(q[key]))) > within:
            return False
    return True


def _weld(vertices: np.ndarray, faces: np.ndarray, tol: float) -> tuple:
    """Vertices within ``tol`` merged (the lowest index of each cluster kept), unused dropped."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(vertices).query_pairs(tol, output_type="ndarray")
    n = len(vertices)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, cluster = connected_components(graph, directed=False)
    first = np.full(cluster.max() + 1, n, np.int64)
    np.minimum.at(first, cluster, np.arange(n))
    keep = np.unique(first)
    new = np.searchsorted(keep, first[cluster])
    return vertices[keep], new[faces]


def tessellate(shape, linear: float = FINE[0], angular: float = FINE[1], *, name: str = "") -> Labelled:
    """Tessellate a B-rep solid face by face, as an STL export does, and label every triangle.

    Parameters
    ----------
    shape : build123d shape or TopoDS_Shape
    linear : float
        The linear deflection, a fraction of the bounding-box diagonal (:data:`FINE`: 0.05 %;
        :data:`COARSE`: 1 %).
    angular : float
        The angular deflection, in radians.
    name : str
        Written to the record.

    Returns
    -------
    Labelled
    """
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    solid = getattr(shape, "wrapped", shape)
    box = Bnd_Box()
    BRepBndLib.Add_s(solid, box, False)
    lo, hi = box.CornerMin(), box.CornerMax()
    diagonal = float(np.linalg.norm(_vec(hi) - _vec(lo)))
    deflection = linear * diagonal
    BRepMesh_IncrementalMesh(solid, deflection, False, angular, True)

    verts: list = []
    tris: list = []
    fid: list = []
    surfaces: list = []  # (kind, parameters, area, face ids)
    surface_of_face: list = []
    offset = 0
    explorer = TopExp_Explorer(solid, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face(explorer.Current())
        explorer.Next()
        i = len(surface_of_face)
        kind, params = _surface_of(face)
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props)
        j = next((k for k, s in enumerate(surfaces) if s[0] == kind and _same(kind, s[1], params, 1e-6 * diagonal)), -1)
        if j < 0:
            surfaces.append((kind, params, 0.0, []))
            j = len(surfaces) - 1
        k, p, a, f = surfaces[j]
        surfaces[j] = (k, p, a + props.Mass(), [*f, i])
        surface_of_face.append(j)

        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            continue
        trsf = loc.Transformation()
        nodes = np.array([_vec(tri.Node(n).Transformed(trsf)) for n in range(1, tri.NbNodes() + 1)])
        t = np.array([tri.Triangle(n).Get() for n in range(1, tri.NbTriangles() + 1)], np.int64) - 1
        if face.Orientation() == TopAbs_REVERSED:
            t = t[:, ::-1]
        verts.append(nodes)
        tris.append(t + offset)
        fid.append(np.full(len(t), i, np.int64))
        offset += len(nodes)

    vertices, faces = _weld(np.concatenate(verts), np.concatenate(tris), 1e-9 * diagonal)
    face_id = np.concatenate(fid)
    # a degenerated edge (a sphere's pole at a corner blend, a cone's apex) is one point: the
    # triangles on it collapse to a segment once welded, and are dropped
    whole = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    faces, face_id = faces[whole], face_id[whole]
    return Labelled(
        name=name,
        vertices=vertices,
        faces=faces,
        face_id=face_id,
        face_surface=np.asarray(surface_of_face, np.int64)[face_id],
        surfaces=[Surface(k, p, a, tuple(f)) for k, p, a, f in surfaces],
        deflection=deflection,
        angular=angular,
        diagonal=diagonal,
    )


def labelled(name: str, deflection: tuple = FINE) -> Labelled:
    """The part ``name`` (a key of :data:`PARTS`) built and tessellated at ``deflection``
    (``(linear, angular)``: :data:`FINE` or :data:`COARSE`).

    Examples
    --------
    >>> from houghcore.synthetic import brep
    >>> part = brep.labelled("bushing", brep.COARSE)
    >>> sorted(set(part.kinds)), len(part.surfaces)
    (['cone', 'cylinder', 'plane'], 10)
    """
    return tessellate(build(name), *deflection, name=name)


def distance(surface: Surface, points) -> np.ndarray:
    """The distance of ``points`` ``(n, 3)`` to the (untrimmed) surface; NaN for ``other``."""
    x = np.asarray(points, np.float64)
    p = surface.parameters
    if surface.kind == "plane":
        return np.abs(x @ p["normal"] - p["offset"])
    if surface.kind == "sphere":
        return np.abs(np.linalg.norm(x - p["center"], axis=1) - p["radius"])
    if surface.kind in ("cylinder", "torus", "cone"):
        origin = p["point"] if surface.kind == "cylinder" else p["center" if surface.kind == "torus" else "apex"]
        d = x - origin
        h = d @ p["axis"]
        rho = np.linalg.norm(d - h[:, None] * p["axis"], axis=1)
        if surface.kind == "cylinder":
            return np.abs(rho - p["radius"])
        if surface.kind == "torus":
            return np.abs(np.hypot(rho - p["major_radius"], h) - p["minor_radius"])
        a = p["half_angle"]  # the full cone (both nappes' generator lines through the apex)
        return np.abs(rho * math.cos(a) - np.abs(h) * math.sin(a))
    return np.full(len(x), np.nan)


def chord_deviation(part: Labelled) -> np.ndarray:
    """Per surface, the largest distance of its triangles' centroids and edge midpoints to
    it: the tessellation's chord error (at most the linear deflection); NaN for ``other``."""
    tri = part.vertices[part.faces]
    points = np.stack(
        [tri.mean(axis=1), (tri[:, 0] + tri[:, 1]) / 2, (tri[:, 1] + tri[:, 2]) / 2, (tri[:, 2] + tri[:, 0]) / 2], 1
    )
    out = np.full(len(part.surfaces), np.nan)
    for j, surface in enumerate(part.surfaces):
        if surface.kind != "other":
            out[j] = distance(surface, points[part.face_surface == j].reshape(-1, 3)).max()
    return out


def face_distance(shape, face: int, points) -> np.ndarray:
    """The distance of ``points`` ``(n, 3)`` to the surface of B-rep face ``face`` (the
    order of :func:`tessellate`'s ``face_id``), as the kernel projects them: any kind,
    ``other`` too."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    explorer = TopExp_Explorer(getattr(shape, "wrapped", shape), TopAbs_FACE)
    for _ in range(face):
        explorer.Next()
    surface = BRep_Tool.Surface_s(TopoDS.Face(explorer.Current()))
    return np.array(
        [GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, q)), surface).LowerDistance() for q in np.asarray(points)]
    )

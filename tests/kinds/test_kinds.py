"""The kinds of surface: one table, each kind's geometry consistent with its record, its text
read back, and no import circle through the kinds."""

import ast
from pathlib import Path

import numpy as np
import pytest

import houghcore
from houghcore.kinds import KINDS, Cone, Cylinder, Plane, Sphere, Torus, kind_of
from houghcore.model.text import PRIMITIVE_TAGS, parse_primitive_line
from houghcore.parameters import all_kinds

ROOT = Path(houghcore.__file__).parent

PRIMS = {
    "sphere": Sphere(np.array([0.3, -0.2, 0.5]), 1.5),
    "cylinder": Cylinder(np.array([0.1, 0.2, -0.3]), np.array([1.0, 2.0, 0.5]), 0.8, -1.0, 2.0),
    "plane": Plane(np.array([0.2, -0.4, 1.0]), 0.7),
    "cone": Cone(np.array([0.0, 0.5, 0.2]), np.array([-0.3, 1.0, 0.4]), np.radians(25), 0.5, 3.0),
    "torus": Torus(np.array([0.4, 0.1, -0.2]), np.array([0.5, -0.2, 1.0]), 2.0, 0.6),
}


def test_the_table_holds_every_detected_kind_in_the_engines_order():
    assert tuple(KINDS) == tuple(all_kinds())
    assert PRIMITIVE_TAGS == ("#sphere", "#cylinder", "#plane", "#cone", "#torus")
    assert [KINDS[k].plural_name for k in KINDS] == ["spheres", "cylinders", "planes", "cones", "tori"]
    assert [KINDS[k].cap for k in KINDS] == ["spheres", "cylinders", "planes", "cones", "tori"]


@pytest.mark.parametrize("name", sorted(PRIMS))
def test_a_kinds_surface_points_are_on_it_and_its_normal_is_the_distances_gradient(name):
    """Points of the record's own tessellation lie on the kind's surface (within the chords'
    sagitta), and off it along the unit outward normal by ``h`` the distance grows by ``h``."""
    prim, kind = PRIMS[name], KINDS[name]
    assert kind_of(prim) is kind
    v, _ = prim.tessellate()
    scale = float(np.ptp(v, axis=0).max())
    assert kind.distance(prim, v).max() <= 1e-9 * scale
    n = kind.normal(prim, v)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    out = kind.outward(prim, v)
    assert np.all(np.einsum("ij,ij->i", out, n) > 0)  # the same side
    h = 1e-3 * scale
    assert np.allclose(kind.distance(prim, v + h * n), h, rtol=1e-6)
    assert np.allclose(kind.distance(prim, v - h * n), h, rtol=1e-6)


@pytest.mark.parametrize("name", sorted(PRIMS))
def test_a_kinds_line_reads_back_as_the_same_primitive(name):
    prim = PRIMS[name]
    back = parse_primitive_line(prim.obj_line("%.17g"))
    assert back is not None and back.kind == name
    assert np.allclose(back.numbers(), prim.numbers(), rtol=1e-15, atol=1e-15)
    assert KINDS[name].parse(list(prim.numbers())[:-1]) is None  # one number short: not one


def test_a_kind_is_similar_to_itself_and_not_to_a_moved_copy():
    from dataclasses import replace

    for name, prim in PRIMS.items():
        kind = KINDS[name]
        assert kind.similar(prim, prim, 1e-3), name
    moved = replace(PRIMS["sphere"], center=PRIMS["sphere"].center + 1.0)
    assert not KINDS["sphere"].similar(PRIMS["sphere"], moved, 1e-3)


def _name(path: Path) -> str:
    parts = ("houghcore",) + path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict:
    """Every import of every houghcore module, those inside functions too (a lazy import still
    ties two modules), as module -> the houghcore modules it names."""
    modules = {_name(p): p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts}

    def owner(name: str):
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, path in modules.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            for target in targets:
                o = owner(target) if target.startswith("houghcore.") else None
                if o is not None and o not in (name, "houghcore"):
                    deps.add(o)
        graph[name] = deps
    return graph


def test_what_the_viewer_and_the_assessment_ask_a_kind():
    """Only the sphere's candidates are vote peaks and only it is a ball; a sphere and a
    cylinder have a radius; each curved kind names its size's fields, the plane none."""
    assert [k for k in KINDS if KINDS[k].from_peaks] == ["sphere"]
    s = PRIMS["sphere"]
    ball = {k: KINDS[k].ball(p) for k, p in PRIMS.items()}
    centre, radius = ball.pop("sphere")
    assert np.array_equal(centre, s.center) and radius == s.radius and set(ball.values()) == {None}
    assert {k: KINDS[k].radius(p) for k, p in PRIMS.items()} == {
        "sphere": 1.5,
        "cylinder": 0.8,
        "plane": None,
        "cone": None,
        "torus": None,
    }
    assert {k: KINDS[k].size_fields for k in KINDS} == {
        "sphere": ("radius",),
        "cylinder": ("radius",),
        "plane": (),
        "cone": ("half_angle",),
        "torus": ("major_radius", "minor_radius"),
    }
    assert KINDS["sphere"].short_description(s) == "sphere r=1.5"
    assert KINDS["cone"].short_description(PRIMS["cone"]) == "cone (0 faces)"
    assert len(KINDS["cylinder"].drawn(PRIMS["cylinder"])[1]) == 2 * 48


def test_no_import_circle_runs_through_a_kind():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = _graph()
    names = sorted(graph)
    at = {n: i for i, n in enumerate(names)}
    rows = [at[a] for a in names for b in graph[a]]
    cols = [at[b] for a in names for b in graph[a]]
    _, label = connected_components(
        coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names))), connection="strong"
    )
    sizes = np.bincount(label)
    assert "houghcore.kinds.sphere" in graph["houghcore.detectors.regions"] | graph["houghcore.kinds"]
    circled = [n for n in names if n.startswith("houghcore.kinds") and sizes[label[at[n]]] > 1]
    assert circled == []


def test_the_kinds_and_the_model_import_no_detector_at_load():
    """A kind reaches its detector's point fit inside its refit only; the model never."""
    graph = _graph()
    for name, path in sorted(_modules_under("kinds", "model")):
        top = [n for n in ast.parse(path.read_text()).body if isinstance(n, ast.ImportFrom) and n.module]
        assert not [n.module for n in top if n.module.startswith("houghcore.detectors")], name
    assert not [d for m, deps in graph.items() if m.startswith("houghcore.model") for d in deps if "detectors" in d]


def _modules_under(*folders):
    for folder in folders:
        for p in sorted((ROOT / folder).rglob("*.py")):
            yield _name(p), p


@pytest.mark.parametrize("subdivisions", [0, 1, 2, 3, 5])
@pytest.mark.parametrize("radius", [1.0, 0.37, 1234.5])
def test_the_spheres_icosphere_is_trimeshs_vertex_for_vertex(subdivisions, radius):
    """The sphere tessellates without importing trimesh, into the very icosphere trimesh
    builds: the same vertices bit for bit, in the same order, and the same faces."""
    import trimesh

    from houghcore.kinds.sphere import icosphere

    ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    v, f = icosphere(subdivisions, radius)
    assert np.array_equal(v, np.asarray(ico.vertices)) and np.array_equal(f, np.asarray(ico.faces))
    assert len(f) == 20 * 4**subdivisions

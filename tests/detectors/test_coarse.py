"""Coarse facets (issue 18): a ring of N long flat facets whose corners lie on a cylinder is
that cylinder under ``coverage`` (its vertices within the budget, its facets' normals exact
samples of its normals), whatever the number of triangles per facet; under ``bytes`` the
two-sided Hausdorff to the mesh as given stays the rule, and each written file says which
rule it was made by."""

import numpy as np
import pytest

import houghcore as hc
from houghcore.closest import build_triangles, nearest_faces
from houghcore.detectors.engine import primitive_error
from houghcore.io.decoded import decoded_model
from houghcore.kinds import KINDS
from houghcore.model.budget import TESSELLATION_SLACK
from houghcore.model.decode import parse_simplified

BUDGET = 1e-3
RADIUS, HEIGHT = 10.0, 30.0


def _ring(n: int, rows: int = 1, centre=(0.0, 0.0)):
    """A closed N-gon prism about the z axis: its corners on the cylinder (``RADIUS``), each
    side facet cut into ``2 * rows`` triangles, the two caps fans about their centres.
    Returns ``(vertices, faces, side)`` with ``side`` the side faces' indices."""
    th = 2 * np.pi * np.arange(n) / n
    zs = np.linspace(0.0, HEIGHT, rows + 1)
    v = [[centre[0] + RADIUS * np.cos(t), centre[1] + RADIUS * np.sin(t), z] for z in zs for t in th]
    f = []
    for k in range(rows):
        for i in range(n):
            a, b = k * n + i, k * n + (i + 1) % n
            c, d = (k + 1) * n + (i + 1) % n, (k + 1) * n + i
            f += [[a, b, c], [a, c, d]]
    side = np.arange(len(f))
    c0, c1, top = len(v), len(v) + 1, rows * n
    v += [[centre[0], centre[1], 0.0], [centre[0], centre[1], HEIGHT]]
    for i in range(n):
        f += [[c0, (i + 1) % n, i], [c1, top + i, top + (i + 1) % n]]
    return np.array(v, float), np.array(f, np.int64), side


def _chord(n: int) -> float:
    """How far a facet's middle lies inside the cylinder: the chord's sagitta."""
    return RADIUS * (1 - np.cos(np.pi / n))


@pytest.mark.parametrize("rows", [1, 3])
@pytest.mark.parametrize("n", [8, 12, 16])
def test_a_coarse_ring_is_one_cylinder_under_coverage(n, rows) -> None:
    v, f, side = _ring(n, rows)
    mesh = hc.from_arrays(v, f)
    tol = BUDGET * mesh.diagonal
    assert _chord(n) > tol  # the facets cut the chords deeper than the budget: no Hausdorff fit
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    cylinders = [p for p in res.primitives if p.kind == "cylinder"]
    assert len(cylinders) == 1, [p.kind for p in res.primitives]
    (cyl,) = cylinders
    assert set(np.asarray(cyl.faces).tolist()) == set(side.tolist())  # the whole ring, nothing else
    assert abs(cyl.radius - RADIUS) <= tol  # the true cylinder, as drawn: the corners' one
    assert abs(abs(np.asarray(cyl.axis) @ [0, 0, 1]) - 1) <= 1e-9
    assert not any(p.kind == "plane" and np.isin(p.faces, side).any() for p in res.primitives)
    step = next(c for c in res.steps if c.primitive is cyl)
    assert step.error <= BUDGET  # by its vertices (the rule of coverage) ...
    assert step.hausdorff == pytest.approx(primitive_error(mesh, cyl)) and step.hausdorff > BUDGET  # ... both reported
    assert step.as_dict()["hausdorff_error"] == step.hausdorff


def test_a_square_prism_beside_the_ring_stays_planes() -> None:
    """A square prism's corners lie on a cylinder too, but its sides turn 45 degrees from it
    at their corners (a ring of 12 facets' 15): no cylinder takes them, the ring beside it is
    one cylinder."""
    v, f, side = _ring(12)
    bv, bf, bside = _ring(4, centre=(40.0, 0.0))
    mesh = hc.from_arrays(np.concatenate([v, bv]), np.concatenate([f, bf + len(v)]))
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    prism = bside + len(f)
    assert not any(p.kind != "plane" and np.isin(p.faces, prism).any() for p in res.primitives)
    assert [p.kind for p in res.primitives if np.isin(p.faces, side).any()] == ["cylinder"]


@pytest.mark.parametrize("n", [12])
def test_under_bytes_the_hausdorff_rule_holds_and_each_file_records_its_rule(n, tmp_path) -> None:
    """The same ring under ``bytes``: no primitive leaves its faces by more than the budget
    anywhere on them (no cylinder on the ring: its chords are 4 budgets deep), and the file
    records ``rule=hausdorff``; the ``coverage`` file records ``rule=vertices``, decodes (its
    loops within the budget) and its decoded cylinder is within the budget of the input's
    vertices."""
    v, f, side = _ring(n)
    mesh = hc.from_arrays(v, f)
    tol = BUDGET * mesh.diagonal
    by_bytes = hc.detect(mesh, kinds="all", objective="bytes", max_error=BUDGET)
    assert all(primitive_error(mesh, p) <= BUDGET for p in by_bytes.primitives)
    assert not any(p.kind == "cylinder" for p in by_bytes.primitives)
    files = {}
    by_coverage = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    for objective, result in (("bytes", by_bytes), ("coverage", by_coverage)):
        out = tmp_path / f"{objective}.obj"
        hc.write_simplified(hc.simplify(mesh, result), out)
        files[objective] = parse_simplified(out.read_bytes(), out)
    assert files["bytes"].budget.rule == "hausdorff"
    enc = files["coverage"].budget
    assert enc.rule == "vertices" and enc.tolerance == pytest.approx(tol, rel=1e-8)
    (cyl,) = [p for p in files["coverage"].primitives if p.kind == "cylinder"]
    assert KINDS["cylinder"].distance(cyl, v[np.unique(f[side])]).max() <= tol
    # the decoded model is within the budget (and its tessellation's tenth) of every input vertex,
    # and farther from the facets' middles than the budget: by their chords
    dv, df = decoded_model(mesh, hc.simplify(mesh, by_coverage).simplified)
    tris = build_triangles(np.asarray(dv, float), np.asarray(df, np.int64))
    assert nearest_faces(tris, v)[0].max() <= (1 + TESSELLATION_SLACK) * tol
    middles = v[f[side]].mean(axis=1)
    assert nearest_faces(tris, middles)[0].max() > tol


def test_the_flat_patch_step_takes_no_facet_a_curved_primitive_fits() -> None:
    """Under ``coverage`` the flat patches the plane detector proposes last drop those every
    face of which a curved primitive taken fits (a ring's facet beside its cylinder); the caps
    stay. Under ``bytes`` every patch stays (the Hausdorff rule: a facet is no chord)."""
    from houghcore.detectors.flat import flat_patches

    v, f, side = _ring(12)
    mesh = hc.from_arrays(v, f)
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    ctx = res.state.context
    patches = flat_patches(ctx.frames, ctx.adjacency, np.ones(len(f), bool))
    assert len(patches) == 14  # twelve facets and two caps
    kept = ctx.not_curved(patches, res.steps)
    assert sorted(len(p.faces) for p in kept) == [12, 12]  # the caps
    by_bytes = hc.detect(mesh, kinds="all", objective="bytes", max_error=BUDGET).state.context
    assert len(by_bytes.not_curved(patches, res.steps)) == 14


def test_a_ball_cut_as_coarsely_as_an_icosahedron_is_one_sphere_under_coverage() -> None:
    """Each of an icosahedron's faces is a chord of its circumsphere, alone in its facet: its
    normal turns 37.4 degrees from the sphere's at its corners (more than the 30 a face of a
    facet may) and 41.8 from each neighbour's; its corners lie on the sphere. Under
    ``coverage`` it is that sphere, as a coarse export's ball is (issue 18)."""
    from houghcore.kinds.sphere import icosphere

    radius = 5.0
    v, f = icosphere(0, radius)
    mesh = hc.from_arrays(v, f)
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    assert [p.kind for p in res.primitives] == ["sphere"]
    (ball,) = res.primitives
    assert len(ball.faces) == 20
    assert abs(ball.radius - radius) <= BUDGET * mesh.diagonal
    assert np.linalg.norm(np.asarray(ball.center)) <= BUDGET * mesh.diagonal


def _bands(spans, n: int = 24):
    """Coaxial rings of ``n`` facets on the cylinder of ``RADIUS`` (facing its axis, as a
    bore's), one per ``(z0, z1)`` of ``spans``: a bore cut into bands by grooves."""
    th = 2 * np.pi * np.arange(n) / n
    v, f = [], []
    for z0, z1 in spans:
        b = len(v)
        v += [[RADIUS * np.cos(t), RADIUS * np.sin(t), z] for z in (z0, z1) for t in th]
        for i in range(n):
            a, c, d, e = b + i, b + (i + 1) % n, b + n + (i + 1) % n, b + n + i
            f += [[a, d, c], [a, e, d]]
    return np.array(v, float), np.array(f, np.int64)


def test_a_bore_cut_in_two_by_a_groove_is_a_cylinder_under_coverage() -> None:
    """Two short bands of one bore, a groove between them 4 times as wide as each: together
    they cover a third of the height they span (two rings far apart are no cylinder between
    them), and each alone is short enough for the sphere through its rims to fit its corners
    too; but each band's facets do not turn along the axis, and the sphere's normals would."""
    v, f = _bands(((0.0, 1.0), (5.0, 6.0)))
    mesh = hc.from_arrays(v, f)
    res = hc.detect(mesh, kinds="all", objective="coverage", max_error=BUDGET)
    assert {p.kind for p in res.primitives} == {"cylinder"}
    assert sorted(np.concatenate([np.asarray(p.faces) for p in res.primitives]).tolist()) == list(range(len(f)))
    assert all(abs(p.radius - RADIUS) <= BUDGET * mesh.diagonal for p in res.primitives)

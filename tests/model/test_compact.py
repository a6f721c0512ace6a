"""houghcore.model.compact: the hybrid's loops simplified within the budget, the same on both
sides of every boundary, the decimated rest following them, the file decoding closed."""

import math

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.converged import converged_compare
from houghcore.detectors.engine import run
from houghcore.io.export import simplified_obj_text
from houghcore.io.load import from_arrays
from houghcore.io.objsize import working_parts
from houghcore.kinds import Plane
from houghcore.model.compact import compact_loops, follow, longest_chords, open_border
from houghcore.model.decode import parse_simplified, rebuild
from houghcore.model.hybrid import LOOP_SHARE, decimate_rest
from houghcore.model.loops import primitive_loops
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify


def _chord_gap(points, kept) -> float:
    """The largest distance of a point of the open polyline from the chord of the kept points
    around it."""
    idx = np.flatnonzero(kept)
    worst = 0.0
    for a, b in zip(idx[:-1], idx[1:]):
        seg = points[b] - points[a]
        rel = points[a + 1 : b] - points[a]
        t = np.clip(rel @ seg / (seg @ seg), 0, 1)
        if len(rel):
            worst = max(worst, float(np.linalg.norm(rel - t[:, None] * seg, axis=1).max()))
    return worst


@pytest.mark.parametrize("radius,step,tolerance", [(1.0, 1.0, 1e-3), (3.0, 0.5, 1e-2), (0.2, 2.0, 1e-4)])
def test_an_arc_keeps_the_fewest_chords_the_tolerance_allows(radius, step, tolerance):
    angles = np.radians(np.arange(0.0, 180.0 + step / 2, step))
    pts = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros_like(angles)], 1)
    kept = longest_chords(pts, tolerance)
    # the most steps one chord may span: its points' largest gap from it within the tolerance
    k = 1
    while _chord_gap(pts[: k + 2], np.r_[True, np.zeros(k, bool), True]) <= tolerance:
        k += 1
    steps = len(angles) - 1
    assert np.count_nonzero(kept) - 1 == math.ceil(steps / k)  # the fewest chords of k steps at most
    assert _chord_gap(pts, kept) <= tolerance


def test_a_straight_run_is_written_by_its_ends():
    t = np.linspace(0, 1, 50)[:, None]
    pts = np.array([0.0, 0.0, 0.0]) + t * np.array([1.0, 2.0, 3.0])
    kept = longest_chords(pts, 1e-9)
    assert np.flatnonzero(kept).tolist() == [0, 49]


def _closed_cylinder(sections=256):
    part = S.weld(S.combine(*S.closed_cylinder(radius=0.5, height=2.0, sections=sections)))
    return from_arrays(part.vertices, part.faces, number_format="%.6f")


BUDGET = 0.002


@pytest.fixture(scope="module")
def can():
    mesh = _closed_cylinder()
    result = run(mesh, Parameters(kinds=("cylinder", "plane"), max_error=BUDGET, objective="coverage"))
    assert sorted(p.kind for p in result.primitives) == ["cylinder", "plane", "plane"]
    return mesh, result.primitives


def test_both_sides_of_a_rim_keep_the_same_vertices_within_the_tolerance(can):
    mesh, prims = can
    wv, wf = working_parts(mesh)
    loops = [primitive_loops(p, wv, wf) for p in prims]
    tol = LOOP_SHARE * BUDGET * mesh.diagonal
    out = compact_loops(prims, loops, wv, np.zeros(len(wv), bool), tol)
    rims = {}
    for pl in out:
        for lp in pl:
            rims.setdefault(frozenset(lp.tolist()), []).append(lp)
    assert sorted(len(v) for v in rims.values()) == [2, 2]  # each rim in two loops, the same vertices
    # as few as a polygon within the tolerance needs: 2 pi / (2 acos(1 - tol / r)) chords, and the
    # three canonical anchors a rim without a corner gets
    fewest = math.ceil(math.pi / math.acos(1 - tol / 0.5))
    for whole, short in zip([lp for pl in loops for lp in pl], [lp for pl in out for lp in pl]):
        assert fewest <= len(short) <= fewest + 3 < len(whole) // 4
        kept = np.isin(whole, short)
        start = int(np.flatnonzero(kept)[0])
        ring = np.roll(whole, -start)
        closed = np.r_[ring, ring[:1]]
        assert _chord_gap(wv[closed], np.r_[np.isin(ring, short), True]) <= tol


def test_the_hybrid_of_a_finely_cut_can_is_small_and_decodes_closed_within_the_budget(can):
    mesh, prims = can
    simp = decimate_rest(mesh, simplify(mesh, prims, budget=BUDGET), BUDGET)
    text = simplified_obj_text(mesh, simp)
    v, f = rebuild(parse_simplified(text.encode("utf-8")))
    import trimesh

    assert trimesh.Trimesh(v, f, process=False).is_watertight
    assert converged_compare(mesh, v, f).relative["hausdorff"] <= 1.1 * BUDGET
    n_v = sum(1 for line in text.splitlines() if line.startswith("v "))
    fewest = math.ceil(math.pi / math.acos(1 - LOOP_SHARE * BUDGET * mesh.diagonal / 0.5))
    assert n_v <= 2 * (fewest + 3)  # two rims' compact vertices, nothing else
    whole = simplified_obj_text(mesh, simplify(mesh, prims, budget=BUDGET))  # the paper's file: rims whole
    assert len(text) < len(whole) / 5


def _bump_plate():
    """A square plate whose bottom edge has a bump 0.01 deep and 2 wide, with a hole inside the
    bump: its outer loop, vertices, loops and plane."""
    bump = [(4.0 + 0.25 * i, -0.01) for i in range(9)]
    outer = [(0.0, 0.0), (4.0, 0.0), *bump, (6.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    hole = [(4.9, -0.004), (4.9, -0.006), (5.1, -0.006), (5.1, -0.004)][::-1]
    v = np.array([(x, y, 0.0) for x, y in outer + hole])
    loops = [[np.arange(len(outer)), len(outer) + np.arange(len(hole))]]
    return outer, v, loops, Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0)


def test_a_hole_the_simplified_outer_loop_would_leave_keeps_the_loops_whole():
    # the bump is within the tolerance, and without it the hole would lie outside the plate
    outer, v, loops, plane = _bump_plate()
    out = compact_loops([plane], loops, v, np.zeros(len(v), bool), 0.05)
    assert [lp.tolist() for lp in out[0]] == [lp.tolist() for lp in loops[0]]
    far = [[lp.copy() for lp in loops[0]]]
    v_far = v.copy()
    v_far[len(outer) :, 1] += 5.0  # the same hole in the middle: the bump goes
    got = compact_loops([plane], far, v_far, np.zeros(len(v), bool), 0.05)
    assert len(got[0][0]) == 4 and len(got[0][1]) >= 3  # the square's corners; the hole a triangle at least


def test_a_primitive_is_charted_once_over_the_rounds_of_compaction(monkeypatch):
    """The bump plate's first round crosses (the hole left outside), so a second runs with its
    loops locked: both judge the compact loops in the chart of the same whole loops, made once."""
    import houghcore.model.charts as charts

    _, v, loops, plane = _bump_plate()
    made, real, judged = [], charts.chart, []
    monkeypatch.setattr(charts, "chart", lambda p, lps: made.append(p) or real(p, lps))
    import houghcore.model.compact as C

    sound = C._sound
    monkeypatch.setattr(C, "_sound", lambda *a: judged.append(sound(*a)) or judged[-1])
    out = compact_loops([plane], loops, v, np.zeros(len(v), bool), 0.05)
    assert judged == [False, True] and len(made) == 1  # two rounds, one chart
    assert [lp.tolist() for lp in out[0]] == [lp.tolist() for lp in loops[0]]


def test_the_rest_follows_the_compact_loops_and_a_flip_keeps_its_vertex():
    # a strip of the rest along a straight run of three vertices: dropping the middle one
    # collapses it onto an end; a fan vertex that lies beyond the chord would flip its face
    v = np.array([[0.0, 0, 0], [1.0, 0.001, 0], [2.0, 0, 0], [1.0, 1.0, 0]])
    whole = [[np.array([2, 1, 0])]]
    compact = [[np.array([2, 0])]]
    faces = np.array([[0, 1, 3], [1, 2, 3]])
    got, flipped = follow(faces, whole, compact, v)
    assert not flipped.any() and len(got) == 1 and set(got[0].tolist()) == {0, 2, 3}
    v2 = v.copy()
    v2[3] = [1.0, -0.5, 0.0]  # the apex beyond the run: the faces lie the other side
    faces2 = np.array([[0, 3, 1], [1, 3, 2]])
    got, flipped = follow(faces2, whole, compact, v2)
    assert not flipped.any()  # collapsing onto an end keeps the fan's side
    v3 = np.array([[0.0, 0, 0], [1.0, 0.4, 0], [2.0, 0, 0], [0.2, 0.2, 0], [1.8, 0.2, 0]])
    faces3 = np.array([[0, 1, 3], [1, 4, 3], [1, 2, 4]])
    got, flipped = follow(faces3, [[np.array([2, 1, 0])]], [[np.array([2, 0])]], v3)
    assert flipped[1] and not flipped[[0, 2, 3, 4]].any()  # the middle face would turn over


def test_open_border_marks_the_vertices_of_edges_one_face_uses():
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    assert open_border(faces, 5).tolist() == [True, True, True, True, False]


def test_a_vertex_off_its_primitive_leaves_its_chords_the_rest_of_the_share():
    from houghcore.model.hybrid import loop_tolerances

    plane = Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0)
    v = np.array([[0.0, 0, 0], [1.0, 0, 0.3], [1.0, 1, 0.95], [0.0, 1, 0]])
    got = loop_tolerances([plane], [[np.arange(4)]], v, 1.0)
    np.testing.assert_allclose(got, [LOOP_SHARE, LOOP_SHARE - 0.3, 0.0, LOOP_SHARE])  # 0.95 > the share: none


def test_a_hybrid_that_decodes_past_its_budget_is_built_again_with_more_care(can):
    from dataclasses import replace

    from houghcore.assess.against import against_decimation

    mesh, prims = can
    base = simplify(mesh, prims, budget=BUDGET)
    good = decimate_rest(mesh, base, BUDGET)
    moved = [replace(p, radius=p.radius * 1.2) if p.kind == "cylinder" else p for p in good.primitives]
    bad = replace(good, primitives=tuple(moved))  # its loops far off its cylinder: decode refuses it
    calls = []

    def rebuild(care):
        calls.append(care)
        return good if care == 2 else bad  # the careful share does not help here; whole loops do

    out = against_decimation(mesh, bad, BUDGET, rebuild=rebuild)
    assert calls == [1, 2] and out.choice.written == "hybrid" and out.primitives == good.primitives
    assert out.choice.errors[0] <= 1.1 * BUDGET
    fallback = against_decimation(mesh, bad, BUDGET)  # no careful build: the decimation is written
    assert fallback.primitives == () and fallback.choice.errors[0] == float("inf")

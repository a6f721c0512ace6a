"""houghcore.model.hybrid and the engine's hybrid pricing (rest="decimate"): the rest decimated
within the budget with the loops locked, the written file decoding watertight within the
budget, smaller than the paper's file, and the default path untouched."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.converged import converged_compare
from houghcore.detectors.engine import run, start
from houghcore.io.export import simplified_obj_text
from houghcore.io.load import from_arrays
from houghcore.io.objsize import working_parts
from houghcore.model.decode import parse_simplified, rebuild
from houghcore.model.hybrid import decimate_to_tolerance, rest_parts
from houghcore.model.loops import primitive_loops
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify

# the hybrids (locked decimation to convergence) of a module fixture: about 25 s
pytestmark = pytest.mark.slow

BUDGET = 0.005


def _half_blob(subdivisions=4):
    """The organic-like closed mesh: the exact sphere below, bumps and noise above
    (:func:`houghcore.synthetic.half_bumpy_sphere`), so the sphere's region borders faces it
    cannot take."""
    part = S.half_bumpy_sphere(subdivisions=subdivisions)
    return from_arrays(part.vertices, part.faces, number_format="%.6f")


@pytest.fixture(scope="module")
def models():
    mesh = _half_blob()
    out = {}
    for rest in ("keep", "decimate"):
        result = run(mesh, Parameters(kinds=("sphere",), max_error=BUDGET, rest=rest))
        simp = simplify(mesh, result.primitives, rest=rest, budget=BUDGET)
        out[rest] = (result, simp, simplified_obj_text(mesh, simp))
    return mesh, out


def test_the_hybrid_file_decodes_watertight_within_the_budget_and_is_smaller(models):
    mesh, out = models
    result, simp, text = out["decimate"]
    assert [p.kind for p in result.primitives] == ["sphere"]
    assert simp.rest == "decimate" and 0 < len(simp.faces) < mesh.n_faces // 4
    enc = parse_simplified(text.encode("utf-8"))
    v, f = rebuild(enc)
    import trimesh

    assert trimesh.Trimesh(v, f, process=False).is_watertight  # the input is closed
    err = converged_compare(mesh, v, f).relative["hausdorff"]
    assert err <= 1.1 * BUDGET  # the budget, plus 10 % for the tessellation
    keep = len(out["keep"][2].encode("utf-8"))
    assert len(text.encode("utf-8")) < 0.5 * keep  # the bumpy half decimated, not kept


def test_the_locked_loop_vertices_survive_bit_for_bit(models):
    mesh, out = models
    result, simp, text = out["decimate"]
    wv, wf = working_parts(mesh)
    enc = parse_simplified(text.encode("utf-8"))
    rest = {tuple(x) for x in np.asarray(simp.vertices).tolist()}
    for prim, loops in zip(result.primitives, enc.loops):
        want = primitive_loops(prim, wv, wf)
        assert len(want) == len(loops) >= 1
        for lp, got in zip(want, loops):
            assert all(tuple(x) in rest for x in wv[lp].tolist())  # a vertex of the decimated rest
            np.testing.assert_allclose(got, wv[lp], atol=1e-6)  # as written (6 decimals)


def test_the_rest_is_decimated_within_the_budget_to_convergence(models):
    mesh, out = models
    part = rest_parts(mesh, simplify(mesh, out["decimate"][0].primitives))
    tol = BUDGET * mesh.diagonal
    v, f, err = decimate_to_tolerance(part.vertices, part.faces, tol)
    assert 0 < err <= tol and len(f) < len(part.faces) // 4
    rest = from_arrays(part.vertices, part.faces)
    assert converged_compare(rest, v, f).hausdorff <= 1.01 * tol


def _hybrid_saving(hybrid, cand, n_faces):
    """What the hybrid engine counts ``cand`` (a candidate of the paper's engine) to save."""
    gone = np.zeros(n_faces, bool)
    gone[cand.faces] = True
    return hybrid.context.saving(cand.primitive, gone, hybrid.written, cand.own_bytes, cand.loop_vertices, hybrid.size)


def test_a_primitive_saves_against_the_decimated_cost_of_its_region_not_its_triangles():
    mesh = _half_blob()
    keep = start(mesh, Parameters(kinds=("sphere",), max_error=BUDGET))
    hybrid = start(mesh, Parameters(kinds=("sphere",), max_error=BUDGET, rest="decimate"))
    ranked = keep.ranking()
    big = ranked[0]  # the lower half: 2,848 triangles, 88 kB of f and v lines kept
    assert len(big.faces) > 2500 and big.bytes_saved > 80_000
    assert 500 < _hybrid_saving(hybrid, big, mesh.n_faces) < 0.1 * big.bytes_saved  # decimated: a few kB
    # the bumps' patches (140 to 284 faces) pay 3 to 7 kB against their triangles, not against
    # their decimation: their loops' locked vertices cost more than the decimated triangles
    small = ranked[1:]
    assert len(small) >= 3 and all(c.bytes_saved > 2000 for c in small)
    assert all(_hybrid_saving(hybrid, c, mesh.n_faces) < 0 for c in small)
    assert [len(c.faces) > 2500 for c in hybrid.ranking()] == [True]  # the hybrid's only candidate
    assert keep.context._price is None  # the paper's path never decimates


def test_the_default_is_the_papers_keep_and_a_bad_rest_is_refused(models):
    mesh, out = models
    assert Parameters().rest == "keep" and Parameters().as_dict()["rest"] == "keep"
    result, simp, text = out["keep"]
    assert (
        simp.rest == "keep"
        and simplified_obj_text(mesh, simplify(mesh, result.primitives, budget=result.budget)) == text
    )
    with pytest.raises(ValueError, match="rest must be one of keep, decimate"):
        Parameters(rest="drop")
    with pytest.raises(ValueError, match="rest must be one of"):
        simplify(mesh, (), rest="decimated")


def test_the_hybrid_never_counts_more_than_the_exact_saving_of_keeping_the_faces():
    """Decimating a region never costs more than keeping its triangles: an estimate above the
    exact saving (the octagonal pocket's pricing took 95 primitives against keep's 78) is cut
    to it."""

    class Generous:
        def compact(self, loops):
            return np.concatenate(loops)

        def saving(self, *args):
            return 10**9

    mesh = _half_blob(subdivisions=3)
    keep = start(mesh, Parameters(kinds=("sphere",), max_error=BUDGET))
    hybrid = start(mesh, Parameters(kinds=("sphere",), max_error=BUDGET, rest="decimate"))
    hybrid.context._price = Generous()
    for c in keep.ranking():
        assert _hybrid_saving(hybrid, c, mesh.n_faces) == c.bytes_saved


def test_a_deviation_past_its_bound_stops_at_the_cheaper_side_and_is_exact_otherwise():
    """The bisection asks only "within ``aim``?": a decimation whose own probes are already
    farther stops there (their distance, a lower bound past it); one within is measured both
    ways, as :func:`deviation`. A cap of a coarse sphere against the whole fine one: its own
    probes lie within a sagitta of the sphere, the sphere's far side 1.6 from the cap."""
    from houghcore.closest import point_to_mesh_distance
    from houghcore.model.hybrid import _Deviation, _probes, deviation

    part = S.icosphere((0, 0, 0), 1.0, 3)
    v0, f0 = np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)
    coarse = S.icosphere((0, 0, 0), 1.0, 1)
    v1, f1 = np.asarray(coarse.vertices, float), np.asarray(coarse.faces, np.int64)
    cap = f1[v1[f1].mean(axis=1)[:, 2] > 0.5]
    own = point_to_mesh_distance(_probes(v1, cap), v0, f0).max()  # the cap's probes to the sphere
    full = deviation(v0, f0, v1, cap)
    measure = _Deviation(v0, f0)
    assert own < 0.1 < 1.5 < full
    assert measure(v1, cap) == full and measure(v1, cap, within=2 * full) == full
    assert measure(v1, cap, within=0.5 * own) == own  # past the bound: the source's probes never looked at


def test_the_same_decimation_asked_twice_is_made_once_and_handed_out_as_copies(monkeypatch):
    """The engine's pricing and the file's check ask for the same decimation of the whole mesh,
    the rest's in between: the third call is the first's, and a caller writing into its
    arrays changes nobody else's."""
    import houghcore.model.hybrid as H

    part = S.icosphere((0, 0, 0), 1.0, 3)
    v, f = np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)
    made = []
    real = H._to_tolerance
    monkeypatch.setattr(H, "_to_tolerance", lambda *a: made.append(a[4]) or real(*a))
    monkeypatch.setattr(H, "_MADE", {})
    first = H.decimate_to_tolerance(v, f, 0.02)
    first[0][:] = 0.0  # the caller's own copy
    other = S.icosphere((0, 0, 0), 2.0, 2)
    H.decimate_to_tolerance(np.asarray(other.vertices, float), np.asarray(other.faces, np.int64), 0.02)  # between
    again = H.decimate_to_tolerance(v, f, 0.02)
    assert made == [0.02, 0.02] and np.abs(again[0]).max() > 0.9
    assert len(again[1]) < len(f) and again[2] <= 0.02


def test_the_same_decimation_asked_from_two_threads_is_made_once(monkeypatch):
    """The engine's pricing makes the decimation of the whole mesh on a thread of its own
    (:meth:`houghcore.detectors.engine.Context.rest_price`); the file's check asking for it
    while it is being made waits for it instead of making it again."""
    import threading
    import time

    import houghcore.model.hybrid as H

    part = S.icosphere((0, 0, 0), 1.0, 3)
    v, f = np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)
    made, started, release = [], threading.Event(), threading.Event()
    real = H._to_tolerance

    def slow(*a):
        made.append(threading.current_thread())
        started.set()
        release.wait(timeout=30)  # the first is held until the second has asked
        return real(*a)

    monkeypatch.setattr(H, "_to_tolerance", slow)
    monkeypatch.setattr(H, "_MADE", {})
    got = {}
    first = threading.Thread(target=lambda: got.setdefault("first", H.decimate_to_tolerance(v, f, 0.02)))
    first.start()
    assert started.wait(timeout=30)
    second = threading.Thread(target=lambda: got.setdefault("second", H.decimate_to_tolerance(v, f, 0.02)))
    second.start()
    deadline = time.monotonic() + 1.0
    while len(made) < 2 and time.monotonic() < deadline:  # a second making would show at once
        time.sleep(0.01)
    release.set()
    first.join(timeout=60)
    second.join(timeout=60)
    assert len(made) == 1 and not H._MAKING
    a, b = got["first"], got["second"]
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert a[0] is not b[0]  # each caller its own copy


def test_a_decimation_that_stops_short_of_its_count_stands_for_every_count_below_it(monkeypatch):
    """pyfqmr at aggressiveness 4 stops at its last iteration short of a small count (192
    faces of a 1,280-face sphere of radius 10 for a target of 4: its thresholds are absolute):
    any target below what it kept runs the same iterations to the same mesh. The bisection,
    whose first middle (72) lies below that, makes it once."""
    import houghcore.model.hybrid as H

    part = S.icosphere((0, 0, 0), 10.0, 3)
    v, f = np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)
    floor = H.decimate_locked(v, f, 4, aggressiveness=4.0)
    kept = len(floor[1])
    assert kept > np.sqrt(4 * len(f))  # it stops short, above the bisection's first middle
    for c in (5, kept // 2, kept - 1):
        again = H.decimate_locked(v, f, c, aggressiveness=4.0)
        assert np.array_equal(again[0], floor[0]) and np.array_equal(again[1], floor[1])
    measure = H._Deviation(v, f)
    aim = 0.5 * measure(*floor)  # the floor is not within: the answer lies above it
    asked: list = []
    real = H.decimate_locked
    monkeypatch.setattr(H, "decimate_locked", lambda v0, f0, c, **k: asked.append(c) or real(v0, f0, c, **k))
    got = H._bisect(v, f, aim, 4.0, measure)
    assert asked[0] == 4 and all(c >= kept for c in asked[1:]) and len(asked) == len(set(asked))
    assert got[2][2] <= aim and kept < len(got[2][1]) < len(f)

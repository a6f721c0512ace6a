"""The rest decimation's bisection measure (houghcore.model.hybrid._Deviation): the probes it
measures at, and what a failed measure remembers for the next."""

import numpy as np

from houghcore import synthetic as S
from houghcore.model import hybrid as H


def _sphere(radius, subdivisions):
    part = S.icosphere((0, 0, 0), radius, subdivisions)
    return np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)


def test_the_probes_are_the_vertices_centroids_and_each_edges_midpoint_once_to_the_bit():
    """A closed mesh's edges each border two faces: one midpoint per edge, V + F + E points,
    and as a set the very points a midpoint per face corner gives (``a + b`` is ``b + a``)."""
    v, f = _sphere(1.0, 2)
    got = H._probes(v, f)
    edges = {tuple(sorted(e)) for t in f.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    assert len(got) == len(v) + len(f) + len(edges) and len(edges) == 3 * len(f) // 2
    tri = v[f]
    corners = 0.5 * (tri + np.roll(tri, -1, axis=1)).reshape(-1, 3)
    every = np.concatenate([v, tri.mean(axis=1), corners])
    assert {r.tobytes() for r in got} == {r.tobytes() for r in every}


def test_a_failed_answer_remembers_where_the_source_was_far_and_the_next_looks_there_first(monkeypatch):
    """A cap of a coarse sphere is within its own probes' bound but the source's far side is
    1.6 away: the first "within 0.5?" searches all the source's probes, says no and keeps the
    farthest (at most FAR_PROBES); the next decimation failing there is told from those alone.
    Within the bound the answer is yes, as the deviation says."""
    import houghcore.closest as C

    v0, f0 = _sphere(1.0, 3)
    v1, f1 = _sphere(1.0, 1)
    cap = f1[v1[f1].mean(axis=1)[:, 2] > 0.5]
    measure = H._Deviation(v0, f0)
    full = H.deviation(v0, f0, v1, cap)
    sizes: list = []
    real, real_beyond = C.nearest_faces, C.beyond
    monkeypatch.setattr(C, "nearest_faces", lambda tree, q: sizes.append(len(q)) or real(tree, q))
    monkeypatch.setattr(C, "beyond", lambda tree, q, b: sizes.append(len(q)) or real_beyond(tree, q, b))
    assert not measure.within(v1, cap, 0.5) and sizes[-1] == len(measure.probes)  # the whole source
    assert 0 < len(measure.far) <= H.FAR_PROBES
    sizes.clear()
    assert not measure.within(v1, cap[:-1], 0.5)  # another decimation failing at the far side
    assert sizes[-1] == len(measure.far)  # told by the remembered probes alone
    assert measure.within(v1, cap, full) and not measure.within(v1, cap, np.nextafter(full, 0))


def test_within_distance_is_the_nearest_distance_against_the_bound_to_the_bit():
    """Every point within the bound exactly when the largest nearest distance is, at the very
    distance too (the search stops early only where a point is within it)."""
    from houghcore.closest import build_triangles, nearest_faces, within_distance

    v, f = _sphere(1.0, 2)
    tree = build_triangles(v, f)
    pts = np.random.default_rng(0).normal(size=(3000, 3)) * 0.6
    worst = float(nearest_faces(tree, pts)[0].max())
    assert within_distance(tree, pts, worst) and not within_distance(tree, pts, np.nextafter(worst, 0))
    assert within_distance(tree, pts[:0], 0.0)  # no point: none beyond


def test_the_bisection_answers_with_the_deviation_of_its_answer_measured_whole(monkeypatch):
    """Each step is only told within or not (:meth:`_Deviation.within`); the count the
    bisection settles on is measured once, exactly: the deviation :func:`deviation` gives."""
    v, f = _sphere(1.0, 3)
    measure = H._Deviation(v, f)
    told: list = []
    real = H._Deviation.within
    monkeypatch.setattr(H._Deviation, "within", lambda self, *a: told.append(a[2]) or real(self, *a))
    count, agg, (dv, df, err) = H._bisect(v, f, 0.02, 7.0, measure)
    assert told and set(told) == {0.02}
    assert err == H.deviation(v, f, dv, df) <= 0.02 and len(df) < len(f)

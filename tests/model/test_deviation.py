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


def test_a_failed_measure_remembers_where_the_source_was_far_and_the_next_looks_there_first(monkeypatch):
    """A cap of a coarse sphere is within its own probes' bound but the source's far side is
    1.6 away: the first measure past ``within`` queries all the source's probes and keeps the
    farthest (at most FAR_PROBES); the next decimation failing there is told from those alone,
    a distance past ``within``. One within is still measured exactly, as :func:`deviation`."""
    import houghcore.closest as C

    v0, f0 = _sphere(1.0, 3)
    v1, f1 = _sphere(1.0, 1)
    cap = f1[v1[f1].mean(axis=1)[:, 2] > 0.5]
    measure = H._Deviation(v0, f0)
    full = H.deviation(v0, f0, v1, cap)
    sizes: list = []
    real = C.nearest_faces
    monkeypatch.setattr(C, "nearest_faces", lambda tree, q: sizes.append(len(q)) or real(tree, q))
    first = measure(v1, cap, within=0.5)
    assert first == full and sizes[-1] == len(measure.probes)  # the whole source looked at
    assert 0 < len(measure.far) <= H.FAR_PROBES
    sizes.clear()
    again = measure(v1, cap[:-1], within=0.5)  # another decimation failing at the far side
    assert again > 0.5 and sizes[-1] == len(measure.far)  # told by the remembered probes alone
    assert measure(v1, cap, within=2 * full) == full  # within: exact

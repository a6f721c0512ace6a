"""The greedy loop of several primitive kinds: it only takes primitives that pay, within max_error."""
import numpy as np
import pytest

from houghcore import synthetic as syn
from houghcore.export import simplified_obj_text
from houghcore.greedy import simplify_greedy, uses_greedy
from houghcore.mesh import from_arrays
from houghcore.pipeline import Parameters, simplify

ALL = ("sphere", "cylinder", "plane")


def _mesh(*parts):
    s = syn.combine(*parts)
    return from_arrays(s.vertices, s.faces, number_format="%.6f")


@pytest.fixture(scope="module")
def scene():
    return _mesh(syn.icosphere((0, 0, 0), 1.0, 3), syn.open_cylinder((4, 0, 0), 0.6, 2.5, sections=32, rings=6),
                 syn.plane_sheet((0, 4, -1), (3, 3), (8, 8)))


@pytest.fixture(scope="module")
def result(scene):
    return simplify_greedy(scene, Parameters(kinds=ALL, max_error=0.01, resolution=32))


def test_defaults_keep_the_papers_way():
    assert not uses_greedy(Parameters())
    assert uses_greedy(Parameters(kinds=ALL)) and uses_greedy(Parameters(max_error=0.01))


def test_every_step_saves_more_than_it_costs_and_the_file_shrinks_by_their_sum(scene, result):
    assert {s.kind for s in result.steps} == set(ALL)
    assert all(s.bytes_saved > s.own_bytes for s in result.steps)
    before = len(simplified_obj_text(scene, simplify(scene, [])).encode())
    after = len(simplified_obj_text(scene, simplify(scene, result.primitives)).encode())
    assert before - after == sum(s.net for s in result.steps)


def test_max_error_is_respected(scene, result):
    assert all(0 <= s.error <= 0.01 for s in result.steps)
    noisy = syn.add_noise(syn.combine(syn.icosphere((0, 0, 0), 1.0, 3)), 0.01, rng=1)
    m = from_arrays(noisy.vertices, noisy.faces, number_format="%.6f")
    assert simplify_greedy(m, Parameters(kinds=ALL, max_error=1e-6, resolution=24)).primitives == ()


def test_a_plane_of_two_big_triangles_does_not_pay():
    m = _mesh(syn.plane_sheet((0, 0, 0), (10, 10), (1, 1)))
    res = simplify_greedy(m, Parameters(kinds=("plane",)))
    assert res.primitives == ()


def test_a_primitive_that_does_not_pay_is_refused(monkeypatch):
    """A 20-face icosahedron replaced by a sphere line padded to cost more than its lines."""
    from houghcore import primitives

    m = _mesh(syn.icosphere((0, 0, 0), 1.0, 2))
    pad = len(simplified_obj_text(m, simplify(m, [])).encode())
    monkeypatch.setattr(primitives.Sphere, "obj_line",
                        lambda self, fmt="%.6f": "#sphere " + " ".join(fmt % x for x in (*self.center, self.radius))
                        + " " * pad)
    assert simplify_greedy(m, Parameters(max_error=0.5, resolution=24)).primitives == ()

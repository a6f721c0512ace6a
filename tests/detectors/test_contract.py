"""The detector contract: the engine asks the detectors it is given (a :class:`Detector`
subclass each), every kind's cap and options are parameters (and flags), and the parameters
are checked when they are made."""

import json

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.cli.commands import _params
from houghcore.cli.parser import build_parser
from houghcore.detectors.cone.detector import ConeOptions
from houghcore.detectors.engine import run
from houghcore.detectors.protocol import Detector
from houghcore.detectors.registry import BUILTIN
from houghcore.io.load import from_arrays
from houghcore.kinds import KINDS
from houghcore.parameters import Parameters

BUDGET = 0.001


@pytest.fixture(scope="module")
def countersunk():
    """A plate with four countersinks: four cones, four bores, the plate's planes."""
    holes = [(-0.4 + 0.8 * i, -0.3 + 0.6 * j, 0.06) for j in range(2) for i in range(2)]
    parts, cones = S.countersunk_plate(holes)
    assert len(cones) == 4
    return from_arrays(*(lambda s: (s.vertices, s.faces))(S.weld(S.combine(*parts))))


def _cones(result) -> int:
    return sum(p.kind == "cone" for p in result.primitives)


class Counting(Detector):
    """The built-in detector of a kind, counting the proposals the engine asks of it."""

    def __init__(self, kind):
        self.inner, self.kind, self.calls = BUILTIN[kind], kind, 0
        self.refresh_on_accept = self.inner.refresh_on_accept

    def propose(self, context, active):
        self.calls += 1
        return self.inner.propose(context, active)

    def rest(self, context, active):
        return self.inner.rest(context, active)


def test_the_engine_asks_the_detectors_it_is_given_and_finds_what_the_built_in_ones_find(countersunk):
    given = [Counting(k) for k in ("plane", "cylinder", "cone")]
    params = Parameters(kinds=("plane", "cylinder", "cone"), max_error=BUDGET)
    mine = run(countersunk, params, detectors=given)
    builtin = run(countersunk, params)
    assert all(d.calls >= 1 for d in given)
    assert [(p.kind, tuple(p.faces)) for p in mine.primitives] == [(p.kind, tuple(p.faces)) for p in builtin.primitives]
    with pytest.raises(ValueError, match="kinds must be some of plane, cylinder, cone"):
        run(countersunk, Parameters(kinds=("sphere",)), detectors=given)  # no sphere detector given


def test_a_detector_has_no_rest_unless_it_says_so():
    class Bare(Detector):
        kind = "plane"

        def propose(self, context, active):
            return []

    assert Bare().rest(None, np.ones(3, bool)) is None and not Bare.refresh_on_accept
    assert BUILTIN["sphere"].refresh_on_accept and BUILTIN["plane"].rest is not Detector.rest
    with pytest.raises(NotImplementedError):
        Detector().propose(None, np.ones(3, bool))


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_kind_has_a_cap_in_the_parameters_and_a_flag_that_implies_the_kind(kind):
    cap = KINDS[kind].cap
    assert cap in Parameters.__dataclass_fields__ and getattr(Parameters(), cap) == 0
    args = build_parser().parse_args(["detect", "m.obj", f"--{cap}", "2"])
    params = _params(args)
    assert getattr(params, cap) == 2
    assert kind in params.kinds


def test_the_cone_cap_takes_at_most_that_many_cones(countersunk):
    params = Parameters(kinds=("plane", "cylinder", "cone"), max_error=BUDGET, cones=2)
    assert _cones(run(countersunk, params)) == 2


def test_each_kinds_options_reach_its_detector(countersunk):
    kinds = ("plane", "cylinder", "cone")
    many = countersunk.n_faces + 1  # no cone can replace more faces than the mesh has
    blind = Parameters(kinds=kinds, max_error=BUDGET, cone=ConeOptions(min_faces=many))
    assert _cones(run(countersunk, blind)) == 0
    assert Parameters().cone == ConeOptions()  # the default is the detector's own


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("max_error", -0.01, "max_error must be a positive fraction"),
        ("max_error", float("nan"), "max_error must be a positive fraction"),
        ("objective", "speed", "objective must be one of bytes, coverage"),
        ("rest", "drop", "rest must be one of keep, decimate"),
    ],
)
def test_bad_parameters_fail_when_they_are_made(field, value, message):
    with pytest.raises(ValueError, match=message):
        Parameters(**{field: value})


@pytest.mark.parametrize("name", ["sphere", "cylinder", "plane", "cone", "torus"])
def test_each_kinds_options_come_back_from_their_json_form(name):
    from dataclasses import asdict, replace

    from houghcore.parameters import OPTIONS, options_record

    changed = replace(OPTIONS[name](), min_faces=11)
    saved = json.loads(json.dumps(asdict(changed) | {"from_a_newer_version": 1}))  # lists, an unknown key
    assert options_record(name, saved) == changed
    assert Parameters(**{name: changed}).as_dict()[name]["min_faces"] == 11

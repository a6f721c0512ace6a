"""A kind is one module: a toy kind registered from this test module alone (a *level*, the
face of an axis-aligned box: ``z = height``, facing ``+z`` or ``-z``) and its detector, run
through the engine, the OBJ writer, ``decode`` and the sidecar, with no change elsewhere."""

import json
from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.engine import run
from houghcore.detectors.protocol import Detector
from houghcore.io.decoded import decode
from houghcore.io.export import write_simplified
from houghcore.io.load import from_arrays
from houghcore.kinds import KINDS, Plane
from houghcore.kinds._base import Kind, region_points
from houghcore.kinds._record import _Record
from houghcore.kinds.plane import PLANE
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify

Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Level(_Record):
    """``z = height``, its faces facing ``sign * z``."""

    height: float
    sign: float = 1.0
    faces: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    info: dict = field(default_factory=dict)
    kind = "level"
    FIELDS = ("height", "sign")

    def __post_init__(self):
        if self.sign not in (-1.0, 1.0):
            raise ValueError("a level faces +z or -z")
        self._own_info()

    def numbers(self):
        return (self.height, self.sign)

    def fields(self):
        return {"height": float(self.height), "sign": float(self.sign)}

    def surface_distance(self, points):
        return np.abs(np.asarray(points, np.float64)[:, 2] - self.height)

    distance = surface_distance

    def tessellate(self, *args):
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)

    def as_plane(self) -> Plane:
        return Plane(self.sign * Z, self.sign * self.height)


class LevelKind(Kind):
    name = "level"
    flat = True
    anchored = True

    def outward(self, prim, points):
        return np.broadcast_to(prim.sign * Z, np.shape(points))

    def refit(self, prim, which, vertices, faces):
        z = region_points(vertices, faces, which)[:, 2]
        return replace(prim, height=float(z.mean()), faces=which)

    def similar(self, a, b, tol):
        return a.sign == b.sign and abs(a.height - b.height) <= 2 * tol

    def chart(self, prim, loops):
        return PLANE.chart(prim.as_plane(), loops)

    def project(self, prim, q, normals):
        p = np.array(q, np.float64)
        p[:, 2] = prim.height
        return p, np.abs(normals @ Z)

    def full(self, prim, n, rng):
        raise ValueError("a level has no finite surface")

    def parse(self, numbers):
        return Level(numbers[0], numbers[1]) if len(numbers) == 2 else None


LEVEL = LevelKind()


class LevelDetector(Detector):
    """A level for each height at which active faces face straight up or down."""

    kind = "level"

    def propose(self, context, active):
        f = context.frames
        up = np.abs(f.normals @ Z) > np.cos(np.radians(1.0))
        out = []
        for sign in (1.0, -1.0):
            sel = np.flatnonzero(active & up & (np.sign(f.normals @ Z) == sign))
            if not len(sel):
                continue
            heights = np.round(f.centroids[sel, 2] / context.tolerance).astype(np.int64)
            for h in np.unique(heights):
                faces = sel[heights == h]
                out.append(Level(float(f.centroids[faces, 2].mean()), sign, faces, {"detector": "toy"}))
        return out


@pytest.fixture
def level_kind(monkeypatch):
    monkeypatch.setitem(KINDS, "level", LEVEL)
    return LEVEL


@pytest.fixture(scope="module")
def block():
    box = S.weld(S.combine(S.box(extents=(2.0, 1.0, 0.5), subdivisions=3)))
    return from_arrays(box.vertices, box.faces, number_format="%.6f")


def test_a_toy_kind_goes_through_the_engine_the_file_decode_and_the_sidecar(level_kind, block, tmp_path):
    params = Parameters(kinds=("level",), max_error=0.001)
    result = run(block, params, detectors=[LevelDetector()])
    got = sorted((p.sign, round(p.height, 6)) for p in result.primitives)
    assert got == [(-1.0, -0.25), (1.0, 0.25)]  # the box's bottom and top, nothing else
    model = simplify(block, result.primitives, budget=result.budget)
    out = write_simplified(tmp_path / "box.obj", block, model, parameters={"kinds": ["level"]})
    text = (tmp_path / "box.obj").read_text()
    assert text.count("#level ") == 2 and "#end" in text
    side = json.loads((tmp_path / "box.primitives.json").read_text())
    levels = [p for p in side["primitives"] if p["kind"] == "level"]
    assert sorted(p["sign"] for p in levels) == [-1.0, 1.0]
    assert sorted(len(p["faces"]) for p in levels) == [
        len(p.faces) for p in sorted(result.primitives, key=lambda p: len(p.faces))
    ]
    decode(tmp_path / "box.obj", tmp_path / "box.ply")
    import trimesh

    back = trimesh.load(tmp_path / "box.ply", process=False)
    assert back.is_watertight  # the levels' patches weld to the box's walls
    assert abs(back.volume - 2.0 * 1.0 * 0.5) < 1e-6  # the same box
    assert out["obj"] and abs(back.bounds[:, 2] - [-0.25, 0.25]).max() < 1e-6


def test_a_toy_kind_answers_the_viewer_and_the_assessment_from_the_base_class(level_kind):
    """No vote peaks, no ball, no radius, no size to measure; its faces in the undo text."""
    from houghcore.assess.segmentation import relative_radius_error

    level = Level(0.5, faces=np.arange(3))
    assert not LEVEL.from_peaks and LEVEL.ball(level) is None and LEVEL.radius(level) is None
    assert LEVEL.size_fields == () and relative_radius_error("level", level, {"height": 0.5}) is None
    assert LEVEL.short_description(level) == "level (3 faces)"


def test_without_the_toy_kind_registered_its_file_is_refused(level_kind, block, tmp_path):
    params = Parameters(kinds=("level",), max_error=0.001)
    result = run(block, params, detectors=[LevelDetector()])
    write_simplified(
        tmp_path / "box.obj", block, simplify(block, result.primitives, budget=result.budget), parameters={}
    )
    del KINDS["level"]  # monkeypatch restores nothing that is gone: the fixture's teardown is a no-op
    from houghcore.io.errors import MeshError

    with pytest.raises(MeshError, match="level"):
        decode(tmp_path / "box.obj", tmp_path / "box.ply")
    assert not (tmp_path / "box.ply").exists()

"""The hybrid (rest="decimate") measured against plain quadric decimation as a reader measures
a file: where a decimation within the budget is no larger, or one at the same bytes no less
accurate, the file is that decimation (no primitive), so at its own bytes no decimation beats
it; where the primitives pay, the
hybrid is kept and beats the decimation at its bytes. The choice is printed and recorded."""

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.assessment import geometry_bytes
from houghcore.assess.baseline import best_decimation
from houghcore.assess.converged import hausdorff_bounds
from houghcore.cli.main import main
from houghcore.detectors.engine import run
from houghcore.io.decoded import decoded_model
from houghcore.io.export import simplified_obj_text, write_obj
from houghcore.io.load import from_arrays
from houghcore.model.decode import parse_simplified
from houghcore.model.hybrid import CHECK_SAMPLES, MODELS
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify

# primitives priced against decimation on terrains: 5-20 s a test
pytestmark = pytest.mark.slow

BUDGET = 0.005
KINDS = ("sphere", "cylinder", "plane")


def _mesh(part):
    return from_arrays(part.vertices, part.faces, number_format="%.6f")


def _small_planes(mesh, count: int = 10, rings: int = 1):
    """Planes chosen by hand on ``count`` small patches of a smooth terrain (a face and its
    ``rings`` rings of neighbours each, fitted by least squares): each saves a dozen triangles
    but pins a ring of vertices the decimation of the terrain would not keep."""
    from houghcore.kinds import Plane

    v, f = mesh.vertices, mesh.faces
    seeds = np.linspace(len(f) // 10, len(f) - len(f) // 10, count).astype(int)
    prims = []
    for s in seeds:
        patch = {int(s)}
        for _ in range(rings):
            verts = np.unique(f[sorted(patch)])
            patch |= set(np.flatnonzero(np.isin(f, verts).any(axis=1)).tolist())
        faces = np.array(sorted(patch))
        pts = v[np.unique(f[faces])]
        c = pts.mean(axis=0)
        normal = np.linalg.svd(pts - c)[2][2]
        normal = normal if normal[2] > 0 else -normal
        prims.append(Plane(normal=normal, offset=float(normal @ c), faces=faces))
    return prims


@pytest.fixture(scope="module")
def unpaid():
    """A smooth terrain with small planes chosen by hand (never priced against decimation):
    their loops cost more than decimating their faces. (The paper's engine's own primitives on
    a terrain now pay: their compact loops are cheaper than the decimation around them)."""
    mesh = _mesh(S.terrain(4000))
    prims = _small_planes(mesh)
    return mesh, prims, simplify(mesh, prims, rest="decimate", budget=BUDGET)


@pytest.fixture(scope="module")
def paid():
    """A noisy scan with a sphere in it, the sphere priced against decimation."""
    mesh = _mesh(S.scan(6000))
    prims = run(mesh, Parameters(kinds=("sphere",), max_error=BUDGET, rest="decimate")).primitives
    return mesh, prims, simplify(mesh, prims, rest="decimate", budget=BUDGET)


def _file_error(mesh, simp) -> float:
    """The file's error as the check measures it (the largest distance its search finds)."""
    lower = hausdorff_bounds(mesh, *decoded_model(mesh, simp), max_samples=CHECK_SAMPLES)[0]
    return lower / float(mesh.diagonal)


def _rounding(mesh) -> float:
    """How far the file's six decimals move a vertex, over the diagonal: the peer's error is
    measured before it is written."""
    return 0.5e-6 * 3**0.5 / float(mesh.diagonal)


def test_primitives_that_do_not_pay_leave_a_plain_decimation_within_the_budget(unpaid):
    mesh, prims, simp = unpaid
    choice = simp.choice
    assert choice.written in MODELS[1:] and choice.primitives == len(prims)
    assert simp.primitives == () and simp.rest == "decimate"
    text = simplified_obj_text(mesh, simp)
    assert not parse_simplified(text.encode("utf-8")).primitives  # no primitive line, no loop
    written = MODELS.index(choice.written)
    assert choice.bytes[written] == geometry_bytes(mesh, simp) < choice.bytes[0]  # smaller than the hybrid
    err = _file_error(mesh, simp)
    # measured before its coordinates were rounded as written, plus how far that moves them
    assert choice.errors[written] - 2 * _rounding(mesh) <= err <= choice.errors[written]
    assert err <= BUDGET  # within the budget, as the hybrid


@pytest.mark.parametrize("case", ["unpaid", "paid"])
def test_no_decimation_at_the_files_own_bytes_is_more_accurate(case, request):
    mesh, _, simp = request.getfixturevalue(case)
    size = geometry_bytes(mesh, simp)
    peer, report = best_decimation(mesh, size, number_format=mesh.number_format)
    assert peer.fits and peer.bytes <= size
    assert report.relative["hausdorff"] >= _file_error(mesh, simp) - _rounding(mesh)


def test_primitives_that_pay_are_kept_and_beat_decimation_at_their_bytes(paid):
    mesh, prims, simp = paid
    assert [p.kind for p in simp.primitives] == ["sphere"] and simp.choice.written == "hybrid"
    hybrid_bytes, _, peer_bytes = simp.choice.bytes
    hybrid_err, _, peer_err = simp.choice.errors
    assert peer_bytes <= hybrid_bytes and peer_err > hybrid_err  # the sphere buys accuracy
    assert hybrid_err == pytest.approx(_file_error(mesh, simp))


def test_the_command_line_says_what_the_file_holds_and_the_sidecar_records_it(paid, tmp_path):
    mesh = paid[0]
    src = tmp_path / "scan.obj"
    write_obj(src, mesh.vertices, mesh.faces)
    out = io.StringIO()
    argv = ["simplify", src, "-o", tmp_path / "s.obj", "--max-error", BUDGET, "--kinds", "sphere", "--rest", "decimate"]
    assert main([str(a) for a in argv], out=out) == 0
    assert "hybrid kept: no decimation is as small and as accurate (hybrid " in out.getvalue()
    side = json.loads((tmp_path / "s.primitives.json").read_text())
    assert side["hybrid"]["written"] == "hybrid" and side["hybrid"]["primitives"] == len(side["primitives"]) == 1
    hybrid = side["hybrid"]["models"][0]
    assert f"(hybrid {hybrid['bytes']:,} B, {100 * hybrid['hausdorff']:.3f} %;" in out.getvalue()  # one measurement


def test_the_sidecar_of_a_plain_decimation_names_the_hybrid_it_replaced(unpaid, tmp_path):
    from houghcore.io.export import write_simplified

    mesh, prims, simp = unpaid
    written = write_simplified(tmp_path / "t.obj", mesh, simp, parameters={"rest": "decimate"})
    side = json.loads(Path(written["sidecar"]).read_text())
    assert side["primitives"] == []
    h = side["hybrid"]
    assert h["written"] == simp.choice.written and h["primitives"] == len(prims)
    assert [m["model"] for m in h["models"]] == list(MODELS)
    assert [m["bytes"] for m in h["models"]] == list(simp.choice.bytes)
    assert f"the {len(prims)} primitives do not pay: the file is the {h['written']}" in simp.choice.summary()
    # a hybrid no smaller than the decimation within the budget loses unmeasured, and says so
    assert h["models"][0]["hausdorff"] is None and math.isnan(simp.choice.errors[0])
    assert f"(hybrid {simp.choice.bytes[0]:,} B, not measured;" in simp.choice.summary()

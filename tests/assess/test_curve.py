"""houghcore.assess.curve: bytes against converged Hausdorff error of primitives, decimation and the
hybrid (primitives plus the rest decimated with locked borders), and `houghcore curve`."""

import csv
import io

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.assess.converged import CONVERGED_RTOL
from houghcore.assess.curve import (
    COLUMNS,
    REST_FRACTIONS,
    bytes_at,
    curve,
    curve_csv,
    decimate_locked,
    error_at,
    mark_frontier,
)
from houghcore.cli.main import main
from houghcore.io.export import write_obj
from houghcore.io.load import from_arrays

BUDGET = 0.002


def _blob(center, subdivisions, rng=0):
    """An organic blob: a sphere with smooth bumps and vertex noise (no primitive fits it)."""
    part = S.icosphere((0, 0, 0), 1.0, subdivisions)
    r = np.asarray(part.vertices, float)
    bumps = 1 + 0.15 * np.sin(3 * r[:, :1]) * np.cos(2 * r[:, 1:2]) + 0.05 * np.sin(7 * r[:, 2:])
    v = r * bumps + np.random.default_rng(rng).normal(scale=0.003, size=r.shape)
    return S.Part(v + center, part.faces, "blob")


def _scene(subdivisions):
    """An exact sphere (vertices on it, radius 1) beside a noisy blob."""
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, subdivisions), _blob((3.0, 0, 0), subdivisions))
    return from_arrays(sc.vertices, sc.faces, number_format="%.6f"), sc


@pytest.fixture(scope="module")
def swept():
    mesh, scene = _scene(3)
    return mesh, scene, curve(mesh, (BUDGET,), kinds=("sphere",))


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_sphere_is_found_and_the_hybrid_has_it(swept):
    mesh, scene, points = swept
    prim = [p for p in points if p.model == "primitives"]
    assert len(prim) == 1 and prim[0].primitives >= 1
    assert prim[0].faces <= mesh.n_faces - len(scene.faces_of(0)) + 0.02 * len(scene.faces_of(0))
    hybrid = [p for p in points if p.model == "hybrid" and p.primitives]
    assert {p.fraction for p in hybrid} <= set(REST_FRACTIONS) and len(hybrid) >= 3
    # each primitive is within the budget by the greedy's own check; the converged figure may be a little higher
    assert prim[0].hausdorff <= BUDGET * (1 + 5 * CONVERGED_RTOL)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_hybrid_is_strictly_better_than_decimation_at_equal_bytes_where_a_sphere_exists(swept):
    _, _, points = swept
    margin = 1 + 2 * CONVERGED_RTOL  # beyond what the two measurements may be off by
    wins = [
        p
        for p in points
        if p.model == "hybrid" and p.primitives and error_at(points, "decimation", p.bytes) > margin * p.hausdorff
    ]
    assert wins, "no byte size where primitives plus decimated rest beat decimation"
    # at the same error, decimation needs clearly more bytes than the hybrid
    assert any(bytes_at(points, "decimation", p.hausdorff) > 1.2 * p.bytes for p in wins)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_hybrid_is_never_worse_than_decimation_at_any_error(swept):
    _, _, points = swept
    for e in sorted({p.hausdorff for p in points}):
        assert bytes_at(points, "hybrid", e) <= bytes_at(points, "decimation", e)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_frontier_is_the_pareto_set_per_model(swept):
    _, _, points = swept
    again = mark_frontier(points)
    assert [p.frontier for p in again] == [p.frontier for p in points]
    for model in ("decimation", "hybrid"):
        front = sorted((p for p in points if p.model == model and p.frontier), key=lambda p: p.bytes)
        assert front and all(a.hausdorff > b.hausdorff for a, b in zip(front, front[1:]))


def test_locked_decimation_keeps_every_border_vertex():
    part = S.sphere_cap((0, 0, 0), 1.0, 4, min_z=0.2)  # an open cap with one border loop
    v, f = np.asarray(part.vertices, float), np.asarray(part.faces, np.int64)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    border = v[np.unique(uniq[count == 1])]
    dv, df = decimate_locked(v, f, len(f) // 5)
    assert len(df) < len(f) // 2
    d = np.linalg.norm(border[:, None] - dv[None], axis=2).min(axis=1)
    assert d.max() == 0.0  # each one still there, exactly
    assert len(np.unique(df)) == len(dv)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_csv_has_the_columns_and_one_row_per_point(swept):
    _, _, points = swept
    rows = list(csv.DictReader(io.StringIO(curve_csv(points))))
    assert tuple(rows[0].keys()) == COLUMNS and len(rows) == len(points)
    assert {r["model"] for r in rows} == {"primitives", "decimation", "hybrid"}
    assert [int(r["bytes"]) for r in rows] == [p.bytes for p in points]


def test_bad_budget_raises():
    mesh, _ = _scene(1)
    with pytest.raises(ValueError, match="budget"):
        curve(mesh, (0.0,))


@pytest.fixture(scope="module")
def small_obj(tmp_path_factory):
    mesh, _ = _scene(2)
    path = tmp_path_factory.mktemp("curve") / "scene.obj"
    write_obj(path, mesh.vertices, mesh.faces)
    return path


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_cli_writes_csv_png_and_pdf_and_reads_back(small_obj, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["curve", str(small_obj), "-o", str(out), "--budgets", "0.005", "--kinds", "sphere"]) == 0
    rows = list(csv.DictReader((out / "scene.curve.csv").open()))
    assert {r["model"] for r in rows} == {"primitives", "decimation", "hybrid"}
    assert all(float(r["hausdorff_pct"]) >= 0 and int(r["bytes"]) > 0 for r in rows)
    assert {r["budget"] for r in rows if r["model"] == "primitives"} == {"0.005"}
    assert (out / "scene.curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "scene.curve.pdf").read_bytes()[:5] == b"%PDF-"
    assert "scene.curve.csv" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv",
    [
        ["curve", "{missing}", "-o", "{out}"],
        ["curve", "{obj}", "-o", "{out}", "--budgets", "0.01,2"],
        ["curve", "{obj}", "-o", "{out}", "--budgets", "x"],
        ["curve", "{obj}", "-o", "{out}", "--kinds", "donut"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, small_obj, tmp_path, capsys):
    subs = {"missing": str(tmp_path / "nope.obj"), "out": str(tmp_path / "o"), "obj": str(small_obj)}
    assert main([a.format(**subs) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.strip() and "Traceback" not in err


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_primitives_row_is_the_written_file_and_a_hybrid_file_decodes(swept):
    """The primitives row's bytes are those of the file ``simplify`` writes (geometry only,
    ``#loop`` records and ``#end`` counted); a hybrid's text keeps the loops on the locked
    border, and ``houghcore decode`` rebuilds it with the same primitives."""
    from houghcore.assess.assessment import geometry_bytes
    from houghcore.assess.baseline import merged_vertices
    from houghcore.assess.curve import hybrid_text
    from houghcore.detectors.engine import run
    from houghcore.model.decode import parse_simplified, rebuild
    from houghcore.parameters import Parameters
    from houghcore.pipeline import simplify

    mesh, scene, points = swept
    prims = run(mesh, Parameters(kinds=("sphere",), max_error=BUDGET)).primitives
    simp = simplify(mesh, prims)
    row = next(p for p in points if p.model == "primitives")
    assert row.bytes == geometry_bytes(mesh, simp)
    rv, rf = merged_vertices(simp.vertices, simp.faces)
    dv, df = decimate_locked(rv, rf, len(rf) // 4)
    text = hybrid_text(mesh, prims, dv, df)
    assert "#loop" in text and text.endswith("#end\n")
    enc = parse_simplified(text.encode("utf-8"))
    assert [p.kind for p in enc.primitives] == [p.kind for p in prims] and len(enc.faces) == len(df)
    v, f = rebuild(enc)
    assert len(f) > len(df)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_file_that_does_not_decode_is_a_row_of_infinite_error_not_a_failed_curve(monkeypatch):
    """`curve` runs on every mesh: a model whose loops cannot be rebuilt (today the cow's sphere
    at 0.5 %) is reported as not decoding (infinite error), and the other models still come."""
    import houghcore.io.decoded as D

    def refuse(mesh, simplified, **kw):
        raise ValueError("a sphere's loops cross each other")

    monkeypatch.setattr(D, "decoded_model", refuse)
    mesh, _ = _scene(3)
    points = curve(mesh, (BUDGET,), kinds=("sphere",), decimation=(0.2,), rest=(0.5,))
    prim = [p for p in points if p.model == "primitives"]
    assert len(prim) == 1 and prim[0].hausdorff == np.inf and prim[0].primitives >= 1
    dec = [p for p in points if p.model == "decimation"]
    assert len(dec) == 1 and np.isfinite(dec[0].hausdorff)  # decimation is measured as ever
    assert "inf" in curve_csv(points)

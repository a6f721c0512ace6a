"""`--rest keep|decimate` on simplify, table, report and curve, and `rest=` in the API: the
hybrid's file decodes (`houghcore decode`), is smaller than the paper's, and the default stays
the paper's."""

import csv
import io
import json

import pytest

from houghcore import synthetic as S
from houghcore.cli.main import main
from houghcore.io.export import write_obj

BUDGET = 0.005


def run(*argv):
    out = io.StringIO()
    code = main([str(a) for a in argv], out=out)
    return code, out.getvalue()


@pytest.fixture(scope="module")
def blob_obj(tmp_path_factory):
    mesh = S.half_bumpy_sphere(subdivisions=3)  # organic-like: the sphere below, bumps above
    path = tmp_path_factory.mktemp("rest") / "blob.obj"
    write_obj(path, mesh.vertices, mesh.faces)
    return path


def _simplify(blob_obj, tmp_path, rest):
    out = tmp_path / f"{rest}.obj"
    code, text = run("simplify", blob_obj, "-o", out, "--max-error", BUDGET, "--rest", rest, "--json")
    assert code == 0
    return out, json.loads(text)


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_simplify_rest_decimate_writes_a_smaller_file_that_decodes(blob_obj, tmp_path):
    keep, k = _simplify(blob_obj, tmp_path, "keep")
    hyb, h = _simplify(blob_obj, tmp_path, "decimate")
    assert h["table"]["after"]["bytes"] == len(hyb.read_bytes())  # Table I is the hybrid's file
    assert len(hyb.read_bytes()) < 0.6 * len(keep.read_bytes())
    assert h["table"]["after"]["faces"] < k["table"]["after"]["faces"]
    assert json.loads((tmp_path / "decimate.primitives.json").read_text())["parameters"]["rest"] == "decimate"
    code, text = run("decode", hyb, "-o", tmp_path / "r.ply", "--json")
    got = json.loads(text)
    assert code == 0 and got["watertight"] and got["primitives"] == len(h["spheres"]) >= 1


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_the_default_is_keep_and_the_same_file(blob_obj, tmp_path):
    out = tmp_path / "default.obj"
    assert run("simplify", blob_obj, "-o", out, "--max-error", BUDGET)[0] == 0
    keep, _ = _simplify(blob_obj, tmp_path, "keep")
    assert out.read_bytes() == keep.read_bytes()


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_table_rest_decimate_counts_the_hybrid(blob_obj):
    code, keep = run("table", blob_obj, "--max-error", BUDGET, "--format", "json")
    code2, hyb = run("table", blob_obj, "--max-error", BUDGET, "--format", "json", "--rest", "decimate")
    assert code == code2 == 0
    k, h = json.loads(keep)["rows"][0], json.loads(hyb)["rows"][0]
    assert h["after"]["bytes"] < 0.6 * k["after"]["bytes"] and h["before"] == k["before"]


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_curve_rest_decimate_has_the_hybrid_and_decimation_at_its_bytes(blob_obj, tmp_path):
    out = tmp_path / "curve"
    argv = ["curve", blob_obj, "-o", out, "--budgets", BUDGET, "--kinds", "sphere", "--rest", "decimate"]
    assert run(*argv)[0] == 0
    rows = list(csv.DictReader((out / "blob.curve.csv").open()))
    hyb = [r for r in rows if r["model"] == "hybrid"]
    peer = [r for r in rows if r["model"] == "decimation" and r["budget"]]
    assert len(hyb) == len(peer) == 1 and hyb[0]["budget"] == peer[0]["budget"] == f"{BUDGET:g}"
    assert int(hyb[0]["primitives"]) >= 1 and float(hyb[0]["hausdorff_pct"]) <= 110 * BUDGET  # decoded
    assert int(peer[0]["bytes"]) <= int(hyb[0]["bytes"])  # the peer fits the hybrid's bytes


@pytest.mark.parametrize("command", ["simplify", "table", "curve"])
def test_a_bad_rest_is_one_line_and_exit_2(command, blob_obj, tmp_path, capsys):
    argv = [command, blob_obj] + (["-o", tmp_path / "x.obj"] if command != "table" else []) + ["--rest", "drop"]
    assert run(*argv)[0] == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--rest" in err and "Traceback" not in err


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_the_api_takes_rest(blob_obj):
    import houghcore as hc

    mesh = hc.load_mesh(blob_obj)
    result = hc.detect(mesh, max_error=BUDGET, rest="decimate")
    assert result.state.context.params.rest == "decimate"
    hybrid, keep = hc.simplify(mesh, result), hc.simplify(mesh, result, rest="keep")
    assert hybrid.simplified.rest == "decimate" and hybrid.parameters.rest == "decimate"
    assert keep.simplified.rest == "keep" and len(keep.faces) > len(hybrid.faces)
    assert hc.table(hybrid).after.bytes < hc.table(keep).after.bytes
    with pytest.raises(ValueError, match="rest must be one of"):
        hc.detect(mesh, rest="drop")


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_report_rest_decimate_reports_the_hybrid(blob_obj, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "report"
    assert run("report", blob_obj, "-o", out, "--max-error", BUDGET, "--rest", "decimate")[0] == 0
    text = (out / "report.md").read_text()
    assert "the rest decimated within the budget (the hybrid)" in text
    keep = tmp_path / "keep"
    assert run("report", blob_obj, "-o", keep, "--max-error", BUDGET)[0] == 0
    assert "the hybrid" not in (keep / "report.md").read_text()

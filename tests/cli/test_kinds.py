"""CLI contract of --kinds/--cylinders/--planes/--max-error and the JSON fields."""

import io
import json

import pytest

from houghcore import synthetic as syn
from houghcore.cli.main import main
from houghcore.io.export import read_obj_primitives, write_obj
from houghcore.io.sidecar import sidecar_path


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    s = syn.combine(
        syn.icosphere((0, 0, 0), 1.0, 3),
        syn.open_cylinder((4, 0, 0), 0.6, 2.5, sections=32, rings=6),
        syn.plane_sheet((0, 4, -1), (3, 3), (8, 8)),
    )
    p = tmp_path_factory.mktemp("m") / "scene.obj"
    write_obj(p, s.vertices, s.faces)
    return p


def _run(*argv):
    out = io.StringIO()
    code = main([str(a) for a in argv], out=out)
    return code, out.getvalue()


def test_default_json_has_empty_cylinders_and_planes(scene):
    code, text = _run("detect", scene, "--json", "--resolution", 32, "--spheres", 1)
    d = json.loads(text)
    assert code == 0 and len(d["spheres"]) == 1 and d["cylinders"] == [] and d["planes"] == []
    assert "greedy" not in d and d["budget"] == pytest.approx(0.005)


def test_kinds_give_every_kind_with_its_fields(scene, tmp_path):
    out = tmp_path / "s.obj"
    code, text = _run(
        "simplify",
        scene,
        "-o",
        out,
        "--json",
        "--resolution",
        32,
        "--kinds",
        "sphere,cylinder,plane",
        "--max-error",
        0.01,
        "--preview",
        tmp_path / "p.ply",
    )
    d = json.loads(text)
    assert code == 0
    c, p = d["cylinders"][0], d["planes"][0]
    assert {"axis_point", "axis_direction", "radius", "height", "faces"} <= set(c)
    assert c["radius"] == pytest.approx(0.6, rel=0.05) and c["height"] == pytest.approx(2.5, rel=0.1)
    assert {"normal", "offset", "outline", "faces"} <= set(p)
    assert abs(p["normal"][2]) == pytest.approx(1, abs=1e-3)
    assert d["budget"] == 0.01
    assert all(s["relative_error"] <= 0.01 and s["bytes_saved"] > 0 for s in d["steps"])
    kinds = {q.kind for q in read_obj_primitives(out)}
    assert kinds == {"sphere", "cylinder", "plane"}
    side = json.loads(sidecar_path(out).read_text())
    assert {q["kind"] for q in side["primitives"]} == kinds
    assert d["table"]["after"]["bytes"] < d["table"]["before"]["bytes"]


def test_counts_cap_and_imply_their_kind(scene):
    code, text = _run("detect", scene, "--json", "--resolution", 32, "--cylinders", 1)
    d = json.loads(text)
    assert code == 0 and len(d["cylinders"]) == 1 and d["planes"] == []


def test_bad_kind_is_a_usage_error(scene, capsys):
    code, _ = _run("detect", scene, "--kinds", "sphere,cone-ish")
    assert code == 2 and "sphere,cylinder,plane,cone,torus" in capsys.readouterr().err


def test_all_kinds_list_cones_and_tori(scene):
    code, text = _run("detect", scene, "--json", "--resolution", 32, "--kinds", "all")
    d = json.loads(text)
    assert code == 0 and d["kinds"] == ["sphere", "cylinder", "plane", "cone", "torus"]
    assert d["cones"] == [] and d["tori"] == []


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_table_error_columns(scene):
    code, text = _run("table", scene, "--resolution", 32, "--error", "--format", "json")
    row = json.loads(text)["rows"][0]
    assert code == 0 and set(row["error_percent"]) == {
        "hausdorff_pct",
        "rms_pct",
        "baseline_hausdorff_pct",
        "baseline_rms_pct",
    }
    assert 0 <= row["error_percent"]["rms_pct"] <= row["error_percent"]["hausdorff_pct"]


def test_objective_is_a_flag_printed_and_recorded(scene, tmp_path, capsys):
    out = tmp_path / "c.obj"
    code, text = _run("simplify", scene, "-o", out, "--kinds", "all", "--objective", "coverage")
    assert code == 0 and "objective coverage" in text
    side = json.loads(sidecar_path(out).read_text())
    assert side["parameters"]["objective"] == "coverage"
    code, _ = _run("simplify", scene, "-o", tmp_path / "d.obj", "--objective", "area")
    assert code == 2 and "--objective" in capsys.readouterr().err

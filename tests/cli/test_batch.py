"""Batches over many meshes: a process pool or a dask cluster gives the numbers of a run in
this process, in input order; a bad file is one line on stderr and is skipped (exit 2)."""

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

from houghcore import synthetic as S
from houghcore.cli.batch import Result, parameters_from_dict, plan_outputs, run_batch
from houghcore.cli.main import main

REPO = Path(__file__).resolve().parents[2]

#: name -> (scene, faces left after the spheres are replaced: exactly the boxes' faces)
SCENES = {
    "a.obj": (lambda: S.combine(S.icosphere((0.5, 0.2, 0.1), 1.0, 3), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 2)), 192, 1),
    "b.ply": (lambda: S.combine(S.icosphere((0, 0, 0), 2.0, 3), S.box((0, 4, 0), (2, 1, 1), 2)), 192, 1),
    "c.obj": (lambda: S.combine(S.box((-3, 0, 0), (1, 1, 1), 1), S.icosphere((0, 0, 0), 0.7, 2)), 48, 1),
    "d.ply": (
        lambda: S.combine(
            S.icosphere((1, 1, 1), 1.5, 3), S.box((-2, -2, 1), (1, 2, 1), 2), S.icosphere((5, 0, 0), 0.5, 2)
        ),
        192,
        2,
    ),
    "e.obj": (lambda: S.combine(S.uv_sphere((0, 0, 0), 1.0), S.box((3, 0, 0), (1, 1, 1), 2)), 192, 1),
}
DETECT = ["--spheres", "2"]


def _export(path, scene):
    import trimesh

    trimesh.Trimesh(scene.vertices, scene.faces, process=False).export(path)
    return path


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    """The 5 good meshes with 2 bad files between them, in this order."""
    d = tmp_path_factory.mktemp("meshes")
    good = {name: _export(d / name, build()) for name, (build, _, _) in SCENES.items()}
    bad_obj = d / "bad.obj"
    bad_obj.write_text("v 0 0 0\nthis is not a mesh\n")
    cut_ply = d / "cut.ply"
    cut_ply.write_bytes((d / "b.ply").read_bytes()[:900])  # truncated binary PLY
    order = [good["a.obj"], good["b.ply"], bad_obj, good["c.obj"], good["d.ply"], cut_ply, good["e.obj"]]
    return order, [bad_obj, cut_ply]


def run(*argv):
    out = io.StringIO()
    code = main([str(a) for a in argv], out=out)
    return code, out.getvalue()


def _err_lines(capsys):
    return capsys.readouterr().err.strip().splitlines()


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_table_on_two_workers_equals_one_in_input_order_bad_files_skipped(meshes, capsys):
    files, bad = meshes
    code1, out1 = run("table", *files, *DETECT, "--format", "json", "--jobs", "1")
    err1 = _err_lines(capsys)
    code2, out2 = run("table", *files, *DETECT, "--format", "json", "--jobs", "2")
    err2 = _err_lines(capsys)
    assert code1 == code2 == 2
    assert json.loads(out1) == json.loads(out2)  # the same numbers, exactly
    rows = json.loads(out2)["rows"]
    assert [r["model"] for r in rows] == ["a", "b", "c", "d", "e"]  # input order
    for r, (build, left, spheres) in zip(rows, SCENES.values()):
        assert r["before"]["faces"] == len(build().faces)
        assert r["after"]["faces"] == left and r["primitives"] == spheres  # every sphere face replaced
    assert err1 == err2 and len(err2) == 2
    for line, path in zip(err2, bad):  # one line each, in input order
        assert line.startswith("houghcore: ") and str(path) in line and line.endswith("(skipped)")


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_all_good_files_exit_0(meshes, capsys):
    files, bad = meshes
    good = [f for f in files if f not in bad][:3]
    code, out = run("table", *good, *DETECT, "--format", "csv", "--jobs", "2")
    assert code == 0 and capsys.readouterr().err == ""
    assert [line.split(",")[0] for line in out.splitlines()] == ["Model", "a", "b", "c", "Average", "Std. Dev."]


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_simplify_several_writes_what_single_runs_write(meshes, tmp_path, capsys):
    files, bad = meshes
    picked = [files[0], bad[0], files[3], files[4]]  # a, bad.obj, c, d
    out_dir, single = tmp_path / "batch", tmp_path / "single"
    out_dir.mkdir(), single.mkdir()
    code, out = run("simplify", *picked, "-o", out_dir, *DETECT, "--preview", "glb", "--jobs", "2")
    err = _err_lines(capsys)
    assert code == 2 and len(err) == 1 and "bad.obj" in err[0]
    assert sorted(p.name for p in out_dir.iterdir()) == sorted(
        f"{s}.{kind}" for s in "acd" for kind in ("simplified.obj", "simplified.primitives.json", "preview.glb")
    )
    for mesh in (files[0], files[3], files[4]):
        stem = Path(mesh).stem
        assert run("simplify", mesh, "-o", single / f"{stem}.obj", *DETECT)[0] == 0
        assert (out_dir / f"{stem}.simplified.obj").read_bytes() == (single / f"{stem}.obj").read_bytes()
        assert (out_dir / f"{stem}.simplified.primitives.json").read_bytes() == (
            single / f"{stem}.primitives.json"
        ).read_bytes()
    lines = out.splitlines()
    assert lines[:3] == [
        f"wrote {out_dir / s}.simplified.obj and {out_dir / s}.simplified.primitives.json and {out_dir / s}.preview.glb"
        for s in "acd"
    ]
    assert [line.split(" | ")[0] for line in lines[5:]] == ["| a", "| c", "| d", "| Average", "| Std. Dev."]


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_simplify_several_json_is_one_object(meshes, tmp_path, capsys):
    import trimesh

    files, bad = meshes
    code, out = run("simplify", files[1], bad[1], files[6], "-o", tmp_path, *DETECT, "--json", "--jobs", "2")
    d = json.loads(out)
    assert code == 2 and set(d) == {"results", "failed"}
    assert [r["input"] for r in d["results"]] == [str(files[1]), str(files[6])]
    assert [f["file"] for f in d["failed"]] == [str(bad[1])] and str(bad[1]) in d["failed"][0]["error"]
    for r, name in zip(d["results"], ("b.ply", "e.obj")):
        assert r["table"]["after"]["faces"] == SCENES[name][1] == len(trimesh.load(r["output"], process=False).faces)
        assert r["table"]["after"]["bytes"] == Path(r["output"]).stat().st_size
        (sph,) = r["primitives"]
        assert "faces" not in sph and sph["radius"] == pytest.approx(2.0 if name == "b.ply" else 1.0, rel=0.01)
    assert len(_err_lines(capsys)) == 1


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_same_stem_inputs_get_distinct_outputs(tmp_path):
    a, b = tmp_path / "one", tmp_path / "two"
    a.mkdir(), b.mkdir()
    build = SCENES["a.obj"][0]
    inputs = [
        _export(a / "cow.obj", build()),
        _export(b / "cow.obj", S.transform(build(), scale=2.0)),
        _export(a / "cow.ply", build()),
    ]
    before = [p.read_bytes() for p in inputs]
    code, out = run("simplify", *inputs, "-o", a, "--jobs", "2")
    assert code == 0 and [p.read_bytes() for p in inputs] == before
    for stem, src in zip(("cow", "cow_2", "cow_3"), inputs):
        side = json.loads((a / f"{stem}.simplified.primitives.json").read_text())
        assert side["source"] == str(src.resolve())
    (p,) = json.loads((a / "cow_2.simplified.primitives.json").read_text())["primitives"]
    assert p["radius"] == pytest.approx(2.0, rel=0.01)  # the scaled copy's own result


def test_plan_outputs_never_names_an_input(tmp_path):
    (tmp_path / "a.obj").write_text("")
    (tmp_path / "a.simplified.obj").write_text("")  # an input that looks like an output
    plan = plan_outputs(
        [tmp_path / "a.obj", tmp_path / "a.simplified.obj", tmp_path / "x" / "a.stl"], tmp_path, preview_ext="glb"
    )
    assert [(o.name, p.name) for o, p in plan] == [
        ("a_2.simplified.obj", "a_2.preview.glb"),
        ("a.simplified.simplified.obj", "a.simplified.preview.glb"),
        ("a_3.simplified.obj", "a_3.preview.glb"),
    ]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_run_batch_errors_are_one_line_and_the_batch_goes_on():
    # eval stands in for a task: a value, a user error, a bug, a worker that dies, a value
    items = [("1 + 1",), ("int('x')",), ("1 / 0",), ("__import__('os')._exit(3)",), ("6 * 7",)]
    results = run_batch(eval, items, jobs=2)
    assert [r.file for r in results] == [a for (a,) in items]
    assert [r.value for r in results] == [2, None, None, None, 42]
    assert [r.ok for r in results] == [True, False, False, False, True]
    assert results[1].error.startswith("int('x'): invalid literal for int()")
    assert results[2].error == "1 / 0: internal error: ZeroDivisionError: division by zero"
    assert "internal error: the worker process died" in results[3].error
    assert all("\n" not in r.error for r in results if not r.ok)


def test_run_batch_in_process_reports_progress_per_file():
    seen = []
    results = run_batch(eval, [("2 ** 10",), ("[]",)], jobs=1, progress=lambda d, n, w: seen.append((d, n, w)))
    assert results == [Result("2 ** 10", value=1024), Result("[]", value=[])]
    assert seen == [(1, 2, "2 ** 10"), (2, 2, "[]")]


def test_parameters_survive_a_json_round_trip():
    from houghcore.detectors.sphere import SphereOptions
    from houghcore.parameters import Parameters

    p = Parameters(
        cell_size=0.1,
        origin=(0.0, -1.0, 2.0),
        shape=(4, 5, 6),
        spheres=3,
        area_weighted=True,
        sphere=SphereOptions(min_faces=12),
    )
    assert parameters_from_dict(json.loads(json.dumps(p.as_dict()))) == p
    assert parameters_from_dict({}) == Parameters()


def test_files_progress_bar():
    from houghcore.cli.progress import BAR_WIDTH, Progress

    buf = io.StringIO()
    with Progress("table", stream=buf, delay=0, enabled=True, unit="files") as prog:
        prog(3, 8, "cow.obj")
    bar = "#" * round(BAR_WIDTH * 3 / 8) + "-" * (BAR_WIDTH - round(BAR_WIDTH * 3 / 8))
    assert buf.getvalue() == f"\rtable [{bar}] 3/8 files (38 %) cow.obj\033[K\r\033[K"
    quiet = io.StringIO()  # not a terminal: nothing
    Progress("table", stream=quiet, delay=0, unit="files")(1, 2)
    assert quiet.getvalue() == ""


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simplify", "{a}", "{c}", "-o", "{d}/out.obj"], "existing directory"),
        (["simplify", "{a}", "{c}", "-o", "{d}", "--preview", "p.glb"], "--preview is a format"),
        (["table", "{a}", "--jobs", "0"], "--jobs"),
        (["table", "{a}", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"], "not allowed with"),
    ],
)
def test_batch_usage_errors_exit_2_with_one_line(meshes, tmp_path, capsys, argv, needle):
    files, _ = meshes
    code, out = run(*[a.format(a=files[0], c=files[3], d=tmp_path) for a in argv])
    err = _err_lines(capsys)
    assert code == 2 and out == "" and len(err) == 1 and needle in err[0]


def test_scheduler_without_dask_is_one_line(meshes, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    code, out = run("table", meshes[0][0], "--scheduler", "tcp://127.0.0.1:8786")
    err = _err_lines(capsys)
    assert code == 2 and out == "" and len(err) == 1 and "hough-simplify[dask]" in err[0]


@pytest.mark.slow  # a dask cluster of worker processes
def test_table_on_a_dask_cluster_equals_in_process(meshes, capsys):
    distributed = pytest.importorskip("distributed")
    files, bad = meshes
    _, reference = run("table", *files, *DETECT, "--format", "csv", "--jobs", "1")
    capsys.readouterr()
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        code, out = run("table", *files, *DETECT, "--format", "csv", "--scheduler", cluster.scheduler_address)
    err = _err_lines(capsys)
    assert code == 2 and out == reference
    assert len(err) == 2 and all(str(p) in line for p, line in zip(bad, err))


@pytest.mark.slow  # the CLI in a subprocess
def test_module_entry_point_with_two_jobs(meshes):
    files, bad = meshes
    _, reference = run("table", *files, *DETECT, "--format", "csv", "--jobs", "1")
    proc = subprocess.run(
        [sys.executable, "-m", "houghcore", "table", *map(str, files), *DETECT, "--format", "csv", "--jobs", "2"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
    )
    assert proc.returncode == 2 and proc.stdout == reference
    assert proc.stderr.count("\n") == 2 and "Traceback" not in proc.stderr


def test_run_batch_reports_arguments_that_cannot_reach_a_worker():
    import threading

    results = run_batch(len, [("ab",), (threading.Lock(),), ("abc",)], jobs=2)
    assert [r.value for r in results] == [2, None, 3]
    assert "internal error: TypeError: cannot pickle" in results[1].error


def test_auto_jobs_runs_small_batches_in_process_and_big_ones_on_every_core(tmp_path):
    from houghcore.cli.batch import POOL_MIN_BYTES, auto_jobs, default_jobs

    small = tmp_path / "small.obj"
    small.write_bytes(b"v 0 0 0\n" * 10)
    big = tmp_path / "big.obj"
    with open(big, "wb") as f:  # sparse: no disk used
        f.truncate(POOL_MIN_BYTES)
    assert auto_jobs([small, small]) == 1
    assert auto_jobs([small, big]) == default_jobs()
    assert auto_jobs([tmp_path / "missing.obj"]) == 1

"""The CLI contract: JSON fields, files written, exit codes, one-line errors."""

import io
import json
import subprocess
import sys

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.cli.main import main


def _write_scene(path, scene):
    import trimesh

    trimesh.Trimesh(scene.vertices, scene.faces, process=False).export(path)
    return path


@pytest.fixture(scope="module")
def scene():
    return S.combine(S.icosphere((0.5, 0.2, 0.1), 1.0, 3), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 2))


@pytest.fixture
def mesh_file(tmp_path, scene):
    return _write_scene(tmp_path / "scene.obj", scene)


def run(*argv):
    out = io.StringIO()
    code = main([str(a) for a in argv], out=out)
    return code, out.getvalue()


def test_stats_json(mesh_file, scene):
    code, out = run("stats", mesh_file, "--json")
    st = json.loads(out)
    assert code == 0
    assert st == {
        "vertices": len(scene.vertices),
        "edges": st["edges"],
        "faces": len(scene.faces),
        "bytes": mesh_file.stat().st_size,
    }
    assert st["edges"] == 1920 + 192 * 3 // 2  # icosphere(3): 1920 edges; closed box: 3F/2


def test_detect_json_contract(mesh_file, scene):
    code, out = run("detect", mesh_file, "--json", "--resolution", "40")
    d = json.loads(out)
    assert code == 0
    assert set(d) >= {"mesh", "grid", "spheres"}
    assert d["mesh"]["faces"] == len(scene.faces)
    assert set(d["grid"]) == {"origin", "cell_size", "shape"} and max(d["grid"]["shape"]) == 40
    assert np.allclose(d["grid"]["origin"], scene.vertices.min(axis=0))
    (sph,) = d["spheres"]
    assert set(sph) >= {"center", "radius", "votes", "cell", "faces"}
    assert np.allclose(sph["center"], [0.5, 0.2, 0.1], atol=0.01) and sph["radius"] == pytest.approx(1, abs=0.01)
    assert sorted(sph["faces"]) == list(range(1280))  # exactly the icosphere's faces
    assert sph["votes"] >= 1000 and len(sph["cell"]) == 3


def test_detect_cell_size_and_text_output(mesh_file):
    code, out = run("detect", mesh_file, "--cell-size", "0.1", "--spheres", "2")
    assert code == 0
    assert "cube 0.1," in out and "sphere 1: centre (0.5, 0.2, 0.1) radius 1 faces 1280" in out


def test_simplify_writes_obj_sidecar_preview(tmp_path, mesh_file, scene):
    import trimesh

    out_obj, prev = tmp_path / "out" / "simple.obj", tmp_path / "out" / "preview.glb"
    out_obj.parent.mkdir()
    before = mesh_file.read_bytes()
    code, out = run("simplify", mesh_file, "-o", out_obj, "--preview", prev, "--json")
    assert code == 0 and mesh_file.read_bytes() == before
    d = json.loads(out)
    text = out_obj.read_text()
    assert text.count("#sphere ") == 1 and text.count("\nf ") + text.startswith("f ") == 192
    side = json.loads((tmp_path / "out" / "simple.primitives.json").read_text())
    assert side["source"].endswith("scene.obj") and "parameters" in side
    (p,) = side["primitives"]
    assert p["kind"] == "sphere" and len(p["faces"]) == 1280 and p["radius"] == pytest.approx(1, abs=0.01)
    assert d["table"]["after"]["faces"] == 192 and d["table"]["after"]["bytes"] == out_obj.stat().st_size
    loaded = trimesh.load(prev, force="mesh", process=False)
    assert len(loaded.faces) == 192 + 1280  # the box plus an icosphere(3) preview


def test_simplify_refuses_to_overwrite_input(mesh_file, capsys):
    before = mesh_file.read_bytes()
    code, _ = run("simplify", mesh_file, "-o", mesh_file)
    err = capsys.readouterr().err
    assert code == 2 and mesh_file.read_bytes() == before
    assert len(err.strip().splitlines()) == 1 and "scene.obj" in err


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_table_formats_and_bad_file_skipped(tmp_path, mesh_file, capsys):
    other = _write_scene(tmp_path / "two.ply", S.combine(S.icosphere((0, 0, 0), 2.0, 3)))
    code, out = run("table", mesh_file, other, "--format", "csv")
    rows = out.strip().splitlines()
    assert code == 0 and len(rows) == 1 + 2 + 2
    assert rows[1].startswith("scene,") and rows[2].startswith("two,")
    bad = tmp_path / "bad.obj"
    bad.write_text("this is not a mesh\n")
    code, out = run("table", mesh_file, bad, "--format", "json")
    err = capsys.readouterr().err
    assert code == 2 and len(json.loads(out)["rows"]) == 1
    assert "bad.obj" in err and len(err.strip().splitlines()) == 1


def test_accumulate_saves_the_vote_grid(tmp_path, mesh_file, scene):
    from houghcore.vote.dense import vote
    from houghcore.vote.grid import VoxelGrid
    from houghcore.vote.normals import face_frames

    npy = tmp_path / "votes.npy"
    code, _ = run(
        "accumulate",
        mesh_file,
        "--cell-size",
        "0.25",
        "--origin",
        "-1",
        "-1",
        "-1",
        "--shape",
        "9",
        "8",
        "7",
        "-o",
        npy,
    )
    votes = np.load(npy)
    assert code == 0 and votes.shape == (9, 8, 7) and np.issubdtype(votes.dtype, np.integer)
    fr = face_frames(scene.vertices, scene.faces)
    ref = vote(fr.centroids, fr.normals, VoxelGrid((-1, -1, -1), 0.25, (9, 8, 7)), mask=fr.valid)
    assert np.array_equal(votes, ref)
    c = VoxelGrid((-1, -1, -1), 0.25, (9, 8, 7)).world_to_index([0.5, 0.2, 0.1])
    assert votes[tuple(c)] == votes.max() >= 1000


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["stats", "{d}/missing.obj"], "missing.obj"),
        (["detect", "{m}", "--resolution", "0"], "--resolution"),
        (["detect", "{m}", "--cell-size", "abc"], "--cell-size"),
        (["detect", "{m}", "--cell-size", "1", "--resolution", "3"], "not allowed with"),
        (["detect", "{m}", "--cell-size", "1e-5"], "scene.obj"),  # grid too big
        (["accumulate", "{m}", "-o", "{d}/v.npy"], "required"),
        (["simplify", "{m}", "-o", "{d}/nodir/out.obj"], "nodir"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_user_errors_exit_2_with_one_line(tmp_path, mesh_file, capsys, argv, needle):
    argv = [a.format(d=tmp_path, m=mesh_file) for a in argv]
    code, _ = run(*argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err


@pytest.mark.slow  # the CLI in a subprocess
def test_module_entry_point_runs_in_a_fresh_process(tmp_path, mesh_file):
    ok = subprocess.run(
        [sys.executable, "-m", "houghcore", "stats", str(mesh_file), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0 and json.loads(ok.stdout)["faces"] == 1472
    bad = subprocess.run(
        [sys.executable, "-m", "houghcore", "detect", str(tmp_path / "nope.stl")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "nope.stl" in bad.stderr


@pytest.mark.slow  # the CLI in a fresh process
def test_simplify_of_a_binary_stl_and_its_spheres_never_import_trimesh(tmp_path):
    """trimesh's import is a tenth of a second or more of every run's start: the binary STL
    reader and the sphere's tessellation do without it (issue 19's start-up)."""
    import trimesh

    part = S.icosphere((0.0, 0.0, 0.0), 1.0, 3)
    stl = tmp_path / "ball.stl"
    trimesh.Trimesh(part.vertices, part.faces, process=False).export(stl)  # binary
    code = (
        "import sys\nfrom houghcore.cli.main import main\n"
        f"code = main(['simplify', {str(stl)!r}, '-o', {str(tmp_path / 'out.obj')!r}])\n"
        "print(code, 'trimesh' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-2:] == ["0", "False"]
    assert "#sphere" in (tmp_path / "out.obj").read_text()

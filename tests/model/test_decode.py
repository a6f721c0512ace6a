"""The self-contained simplified OBJ and ``houghcore decode``: simplify, write, decode, and
the rebuilt mesh stands for the original (area within 1 %, Hausdorff within 0.2 % of the
diagonal), watertight wherever the input was; the engine's byte count of the file with its
loops is exact; damaged files are one line, exit 2, no output."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from houghcore import synthetic as S
from houghcore.assess.error import compare_meshes
from houghcore.cli.main import main
from houghcore.detectors.engine import run
from houghcore.io.export import simplified_obj_text, write_simplified
from houghcore.io.load import from_arrays, load_mesh
from houghcore.io.objsize import ObjSizer
from houghcore.model.decode import read_simplified, rebuild
from houghcore.model.loops import boundary_loops
from houghcore.parameters import DEFAULT_MAX_ERROR, Parameters, all_kinds
from houghcore.pipeline import simplify

AREA = 0.01
#: The file's claim: its decoded model lies within the budget of the input (the default 0.5 %;
#: a region grown into a neighbouring fillet carries its loop vertices' offsets inside).
HAUSDORFF = DEFAULT_MAX_ERROR


def _sheet_with_holes():
    """A plate of 12 x 8 quads with three square holes (one quad each, two of 2 x 2)."""
    p = S.plane_sheet((0, 0, 0), (3.0, 2.0), (12, 8))
    cols = 12
    quad = np.arange(len(p.faces)) % (len(p.faces) // 2)  # first triangles, then second ones
    qx, qy = quad % cols, quad // cols
    hole = (
        ((qx == 2) & (qy == 2))
        | ((qx >= 5) & (qx <= 6) & (qy >= 3) & (qy <= 4))
        | ((qx >= 9) & (qx <= 10) & (qy >= 1) & (qy <= 2))
    )
    return S.Part(p.vertices, p.faces[~hole], "plane")


def _sphere_band():
    """The zone |z| < 0.4 of a UV sphere: a sphere's region bounded by two loops whose mean
    is the centre (the wall of a hole through a plate, within a budget, is one)."""
    p = S.uv_sphere((0, 0, 0), 1.0, (24, 48))
    z = p.vertices[p.faces].mean(axis=1)[:, 2]
    return S.Part(p.vertices, p.faces[np.abs(z) < 0.4], "sphere")


CASES = {
    "icosphere": (lambda: S.combine(S.icosphere((0, 0, 0), 1.0, 3)), ("sphere",)),
    "closed_cylinder": (lambda: S.weld(S.combine(*S.closed_cylinder())), ("cylinder", "plane")),
    "box": (lambda: S.combine(S.box((0, 0, 0), (1, 1, 1), 2)), ("plane",)),
    "cone": (lambda: S.combine(S.cone()), ("cone",)),
    "torus": (lambda: S.combine(S.torus()), ("torus",)),
    "plane_sheet_holes": (lambda: S.combine(_sheet_with_holes()), ("plane",)),
    "sphere_and_kept_box": (
        lambda: S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 2)),
        ("sphere",),
    ),
    "sphere_cap": (lambda: S.combine(S.sphere_cap((0, 0, 0), 1.0, 4, 0.3)), ("sphere",)),
    "open_cylinder": (lambda: S.combine(S.open_cylinder()), ("cylinder",)),
    "filleted_cylinder": (lambda: S.weld(S.combine(*S.filleted_cylinder())), all_kinds()),  # a torus band
    "chamfered_cylinder": (lambda: S.weld(S.combine(*S.chamfered_cylinder())), all_kinds()),  # a cone frustum
    "tube": (lambda: S.weld(S.combine(*S.tube())), all_kinds()),  # an inward-facing wall
    "capsule": (lambda: S.weld(S.combine(*S.capsule())), all_kinds()),  # two hemispheres
    "sphere_band": (lambda: S.combine(_sphere_band()), ("sphere",)),  # two loops about the centre
}


def _round_trip(mesh, kinds, tmp_path, **params):
    res = run(mesh, Parameters(kinds=kinds, **params))
    simp = simplify(mesh, res.primitives, budget=res.budget, rule=res.rule)
    out = tmp_path / "out.obj"
    written = write_simplified(out, mesh, simp, parameters={})
    v, f = rebuild(read_simplified(out))
    return res, simp, written, v, f


def _figures(mesh, v, f):
    a0 = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).area
    a1 = trimesh.Trimesh(v, f, process=False).area
    rep = compare_meshes(mesh, v, f)
    return abs(a1 / a0 - 1), rep.hausdorff / mesh.diagonal


def _watertight(v, f) -> bool:
    return bool(trimesh.Trimesh(v, f, process=False).is_watertight)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("name", list(CASES))
def test_round_trip_of_every_kind(name, tmp_path):
    scene, kinds = CASES[name]
    sc = scene()
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    res, simp, written, v, f = _round_trip(mesh, kinds, tmp_path)
    assert res.primitives and {p.kind for p in res.primitives} <= set(kinds)
    area, hd = _figures(mesh, v, f)
    assert area < AREA and hd < HAUSDORFF, (name, area, hd)
    assert _watertight(v, f) == _watertight(mesh.vertices, mesh.faces)
    if _watertight(v, f):
        assert trimesh.Trimesh(v, f, process=False).is_winding_consistent
    removed = np.zeros(mesh.n_faces, bool)
    for p in res.primitives:
        removed[p.faces] = True
    size = written["bytes"]  # the engine's count is the file's
    assert ObjSizer(mesh, budget=res.budget).size(removed, res.primitives) == size == res.state.size


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_part_replaced_whole_decodes_watertight(tmp_path):
    from houghcore.pipeline import table_row

    sc = S.weld(S.combine(*S.closed_cylinder()))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    res, simp, _, v, f = _round_trip(mesh, ("cylinder", "plane"), tmp_path)
    assert len(simp.faces) == 0 and sorted(p.kind for p in res.primitives) == ["cylinder", "plane", "plane"]
    lines = (tmp_path / "out.obj").read_text().splitlines()
    row = table_row(mesh, simp)  # Table I's #V is the v records written:
    assert row.after.vertices == sum(ln.startswith("v ") for ln in lines) > 0  # the loops' own
    assert row.after.faces == 0 and row.after.bytes == (tmp_path / "out.obj").stat().st_size
    tm = trimesh.Trimesh(v, f, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0


def test_a_plate_with_holes_is_one_plane_with_its_loops(tmp_path):
    sc = S.combine(_sheet_with_holes())
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    res, _, written, v, f = _round_trip(mesh, ("plane",), tmp_path)
    assert [p.kind for p in res.primitives] == ["plane"]
    enc = read_simplified(written["obj"])
    assert len(enc.loops[0]) == 4  # the outline and three holes
    assert len(enc.primitives[0].outline) == 2 * (12 + 8)  # Plane.outline: the outer loop
    text = Path(written["obj"]).read_text()
    plane = [s for s in text.splitlines() if s.startswith("#plane")]
    assert text.endswith("#end\n") and len(plane) == 1 and len(plane[0].split()) == 5  # no hull


def test_loops_are_closed_and_consistently_oriented():
    sc = S.combine(_sheet_with_holes())
    loops = boundary_loops(sc.faces, np.arange(len(sc.faces)))
    e = np.concatenate([sc.faces[:, [0, 1]], sc.faces[:, [1, 2]], sc.faces[:, [2, 0]]])
    directed = {tuple(x) for x in e.tolist()}
    assert len(loops) == 4
    for lp in loops:  # each loop edge runs as its face's
        assert all((int(a), int(b)) in directed for a, b in zip(lp, np.roll(lp, -1)))


def test_a_reader_that_ignores_comments_sees_a_valid_obj(tmp_path):
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 2))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    res, simp, written, _, _ = _round_trip(mesh, ("sphere",), tmp_path)
    back = load_mesh(written["obj"])
    assert back.n_faces == len(simp.faces)
    assert all(line.startswith(("v ", "f ", "#")) for line in Path(written["obj"]).read_text().splitlines())


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("ext", ["ply", "obj", "stl", "glb"])
def test_cli_decode_writes_every_format(ext, tmp_path, capsys):
    sc = S.weld(S.combine(*S.closed_cylinder()))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    _round_trip(mesh, ("cylinder", "plane"), tmp_path)
    out = tmp_path / f"rebuilt.{ext}"
    assert main(["decode", str(tmp_path / "out.obj"), "-o", str(out), "--segments", "24"]) == 0
    said = capsys.readouterr().out
    assert "watertight" in said and "loops within the file's budget (0.5 % of the diagonal)" in said
    tm = trimesh.load(out, force="mesh", process=True)
    assert tm.is_watertight


def test_density_follows_segments(tmp_path):
    sc = S.weld(S.combine(*S.closed_cylinder()))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    _round_trip(mesh, ("cylinder", "plane"), tmp_path)
    enc = read_simplified(tmp_path / "out.obj")
    coarse, fine = (len(rebuild(enc, segments=n)[1]) for n in (16, 64))
    assert fine > 2 * coarse


# -- damaged files -------------------------------------------------------------------------
def _good_text(tmp_path) -> str:
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 1))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.6f")
    res = run(mesh, Parameters(kinds=("sphere", "plane")))
    return simplified_obj_text(mesh, simplify(mesh, res.primitives, budget=res.budget))


def _damaged(text: str) -> dict:
    lines = text.splitlines(keepends=True)
    prim = next(i for i, s in enumerate(lines) if s.startswith(("#sphere", "#plane")))
    loop = next(i for i, s in enumerate(lines) if s.startswith("#loop"))

    def at(i, new):
        return "".join(lines[:i] + [new] + lines[i + 1 :]).encode()

    return {
        "nan_parameter": at(prim, "#sphere 0 0 0 nan\n"),
        "negative_radius": at(prim, "#sphere 0 0 0 -1\n"),
        "negative_cylinder": at(prim, "#cylinder 0 0 0 0 0 1 -0.5 0 1\n"),
        "truncated_record": at(prim, "#cylinder 0 0 0 0 0\n"),
        "unknown_record": at(prim, "#blob 1 2 3\n"),
        "loop_past_vertices": at(loop, "#loop 3 1 2 999999\n"),
        "loop_count_mismatch": at(loop, "#loop 5 1 2 3\n"),
        "loop_first": ("#loop 3 1 2 3\n" + text).encode(),
        "nan_vertex": text.replace("v ", "v nan ", 1).encode(),
        "cut_in_half": text.encode()[: len(text) // 2],
        "cut_before_end": text.replace("#end\n", "").encode(),
        "huge_loop": at(loop, "#loop 3 1e308,1e308,1e308 -1e308,0,0 0,1e308,0\n"),
        "degenerate_loop": at(loop, "#loop 3 1 1 1\n"),
        "binary_garbage": np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes(),
        "empty": b"",
    }


@pytest.mark.filterwarnings("error")
def test_damaged_files_are_one_line_exit_2_no_output(tmp_path, capsys):
    cases = _damaged(_good_text(tmp_path))
    for name, data in cases.items():
        src = tmp_path / f"{name}.obj"
        src.write_bytes(data)
        out = tmp_path / f"{name}.ply"
        rc = main(["decode", str(src), "-o", str(out)])
        err = capsys.readouterr().err
        assert rc == 2, name
        assert len(err.strip().splitlines()) == 1 and str(src) in err and "Traceback" not in err, (name, err)
        assert not out.exists(), name
        assert not list(tmp_path.glob(f".{name}.ply.*")), name


@pytest.mark.slow  # the CLI in a subprocess
def test_decode_exit_path_in_a_real_process(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    src = tmp_path / "huge.obj"
    text = _good_text(tmp_path)
    loop = text.index("#loop")
    src.write_text(text[:loop] + "#loop 3 1e308,1e308,1e308 -1e308,0,0 0,1e308,0\n" + text[loop:])
    repo = Path(__file__).resolve().parents[2]
    got = subprocess.run(
        [sys.executable, "-m", "houghcore", "decode", str(src), "-o", str(tmp_path / "x.ply")],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=repo,
        env={**__import__("os").environ, "PYTHONPATH": str(repo)},
    )
    assert got.returncode == 2 and len(got.stderr.strip().splitlines()) == 1 and str(src) in got.stderr
    assert not (tmp_path / "x.ply").exists()


def test_decode_refuses_a_bad_format_and_its_own_input(tmp_path, capsys):
    (tmp_path / "in.obj").write_text(_good_text(tmp_path))
    assert main(["decode", str(tmp_path / "in.obj"), "-o", str(tmp_path / "x.xyz")]) == 2
    assert main(["decode", str(tmp_path / "in.obj"), "-o", str(tmp_path / "in.obj")]) == 2
    assert main(["decode", str(tmp_path / "missing.obj"), "-o", str(tmp_path / "x.ply")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 3
    assert not (tmp_path / "x.xyz").exists() and not (tmp_path / "x.ply").exists()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_milled_plate_under_coverage_is_replaced_whole_and_rebuilds(tmp_path):
    """Every wall, fillet and floor of a grid of pockets a primitive (objective coverage):
    the decoded file stands for the plate as closely as the kept triangles would."""
    parts, _ = S.pocket_grid((2, 2))
    sc = S.weld(S.combine(*parts))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.9g")
    res, simp, written, v, f = _round_trip(mesh, all_kinds(), tmp_path, max_error=0.001, objective="coverage")
    assert len(simp.faces) == 0
    area, hd = _figures(mesh, v, f)
    assert area < AREA and hd < HAUSDORFF, (area, hd)
    removed = np.ones(mesh.n_faces, bool)
    sized = ObjSizer(mesh, budget=res.budget, rule=res.rule).size(removed, res.primitives)  # the file records its rule
    assert sized == written["bytes"] == res.state.size


# -- real CAD parts --------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["cylinder.stl", pytest.param("plate_holes.STL", marks=pytest.mark.slow)])
def test_round_trip_of_shared_cad_parts(name, shared_models, tmp_path):
    path = shared_models / "cad" / name
    if not path.is_file():
        pytest.skip(f"{path} not available")
    mesh = load_mesh(path)
    res, simp, written, v, f = _round_trip(mesh, all_kinds(), tmp_path, max_error=0.001)
    assert res.primitives
    area, hd = _figures(mesh, v, f)
    assert area < AREA and hd < HAUSDORFF, (name, area, hd)
    from houghcore.io.objsize import working_parts

    wv, wf = working_parts(mesh)
    assert _watertight(v, f) == _watertight(wv, wf)
    removed = np.zeros(mesh.n_faces, bool)
    for p in res.primitives:
        removed[p.faces] = True
    assert ObjSizer(mesh, budget=res.budget).size(removed, res.primitives) == written["bytes"]


# -- the charts ------------------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("radius, height", [(0.5, 2.0), (0.05, 4.0)])
def test_a_cylinder_patch_keeps_its_loops_and_lies_on_it(radius, height):
    from houghcore.kinds import Cylinder
    from houghcore.model.trimmed import patch

    cyl = Cylinder((0, 0, 0), (0, 0, 1), radius, -height / 2, height / 2)
    phi = 2 * np.pi * np.arange(32) / 32
    ring = np.stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(32)], 1)
    bottom, top = ring + (0, 0, -height / 2), (ring + (0, 0, height / 2))[::-1]
    v, f = patch(cyl, [bottom, top], 32)
    assert np.array_equal(v[:32], bottom) and np.array_equal(v[32:64], top)  # the loops, exactly
    assert cyl.distance(v).max() < 1e-9 * height
    tm = trimesh.Trimesh(v, f, process=False)
    assert abs(tm.area / (2 * np.pi * radius * height) - 1) < 0.01
    target = 2 * np.pi * radius / 32
    assert len(f) < 4 * tm.area / (0.433 * target**2)  # about the density asked
    edges = {tuple(sorted(e)) for e in tm.edges_unique.tolist()}
    assert all((i, (i + 1) % 32) in edges or ((i + 1) % 32, i) in edges for i in range(32))


# -- the budget the file records, and the check of it ----------------------------------------
def _capsule_file(tmp_path):
    """A capsule simplified at the default budget and written: a cylinder and two hemispheres,
    each with its loop (a whole sphere has none to check)."""
    sc = S.weld(S.combine(*S.capsule()))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.6f")
    res, simp, written, _, _ = _round_trip(mesh, all_kinds(), tmp_path)
    assert sorted(p.kind for p in res.primitives) == ["cylinder", "sphere", "sphere"]
    return mesh, res, Path(written["obj"])


def _decode_fails(src, capsys) -> str:
    out = src.with_suffix(".ply")
    rc = main(["decode", str(src), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and str(src) in err and "Traceback" not in err, err
    assert not out.exists() and not list(src.parent.glob(f".{out.name}.*"))
    return err


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_file_records_its_budget(tmp_path):
    mesh, res, path = _capsule_file(tmp_path)
    lines = path.read_text().splitlines()
    (record,) = [s for s in lines if s.startswith("#budget")]
    assert lines.index(record) < min(i for i, s in enumerate(lines) if s.startswith("v "))
    enc = read_simplified(path)
    assert enc.budget.rule == "hausdorff" and enc.budget.fraction == res.budget
    assert enc.budget.tolerance == pytest.approx(res.budget * mesh.diagonal, rel=1e-8)
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 2))
    first = from_arrays(sc.vertices, sc.faces, number_format="%.6f")
    _round_trip(first, ("sphere",), tmp_path)
    again = load_mesh(tmp_path / "out.obj")  # a simplified OBJ simplified again records its own budget only
    assert any(h.startswith("#budget") for h in again.header_lines)
    res2 = run(again, Parameters(kinds=("plane",), max_error=0.002))
    text = simplified_obj_text(again, simplify(again, res2.primitives, budget=res2.budget))
    assert [s for s in text.splitlines() if s.startswith("#budget")] == [
        f"#budget rule=hausdorff fraction=0.002 tolerance={0.002 * again.diagonal:.9g}"
    ]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_primitive_far_off_its_loops_is_refused(tmp_path, capsys):
    """The issue's damaged file: a sphere's numbers replaced by 999999999999 put its loop
    1e12 off its surface; decode said nothing and wrote a mesh (exit 0)."""
    _, _, path = _capsule_file(tmp_path)
    text = path.read_text()
    line = next(s for s in text.splitlines() if s.startswith("#sphere"))
    bad = tmp_path / "damaged.obj"
    bad.write_text(text.replace(line, "#sphere 999999999999 999999999999 999999999999 999999999999"))
    err = _decode_fails(bad, capsys)
    assert "sphere" in err and "budget" in err and f"line {text.splitlines().index(line) + 1}:" in err


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("factor, refused", [(1.5, True), (0.5, False)])
def test_a_radius_nudged_past_the_budget_is_refused(factor, refused, tmp_path, capsys):
    """The cylinder's radius moved by ``factor`` times the tolerance, plus how far its loop
    vertices already were: past the budget it is refused, within it the file decodes."""
    from houghcore.model.text import parse_primitive_line

    _, _, path = _capsule_file(tmp_path)
    text = path.read_text()
    enc = read_simplified(path)
    i = next(k for k, p in enumerate(enc.primitives) if p.kind == "cylinder")
    cyl, tol = enc.primitives[i], enc.budget.tolerance
    pts = np.concatenate(enc.loops[i])
    gap = cyl.surface_distance(pts)  # signed: the loop outside the radius or inside
    rho = cyl.radius + gap * np.sign(np.linalg.norm(np.cross(pts - cyl.axis_point, cyl.axis), axis=1) - cyl.radius)
    radius = float(rho.min()) - factor * tol  # every loop vertex at least factor * tol outside
    line = next(s for s in text.splitlines() if s.startswith("#cylinder"))
    nums = line.split()[1:]
    nums[6] = "%.6f" % radius
    nudged = parse_primitive_line("#cylinder " + " ".join(nums))
    assert nudged.surface_distance(pts).max() == pytest.approx(factor * tol + rho.max() - rho.min(), abs=1e-6)
    src = tmp_path / "nudged.obj"
    src.write_text(text.replace(line, "#cylinder " + " ".join(nums)))
    if refused:
        assert "cylinder" in _decode_fails(src, capsys)
    else:
        assert main(["decode", str(src), "-o", str(tmp_path / "ok.ply")]) == 0


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_file_without_the_record_is_not_checked(tmp_path, capsys):
    """A file written before the record (no budget named) decodes unchecked: any budget was
    allowed, so no default would be sound."""
    _, _, path = _capsule_file(tmp_path)
    text = path.read_text()
    line = next(s for s in text.splitlines() if s.startswith("#cylinder"))
    nums = line.split()[1:]
    nums[6] = "%.6f" % (1.2 * float(nums[6]))  # 0.1 off: 6 times the tolerance
    old = "".join(s for s in text.splitlines(keepends=True) if not s.startswith("#budget"))
    src = tmp_path / "older.obj"
    src.write_text(old.replace(line, "#cylinder " + " ".join(nums)))
    assert read_simplified(src).budget is None
    assert main(["decode", str(src), "-o", str(tmp_path / "older.ply")]) == 0
    src = tmp_path / "newer.obj"
    src.write_text(text.replace(line, "#cylinder " + " ".join(nums)))  # with it: refused
    _decode_fails(src, capsys)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize(
    "record",
    [
        "#budget rule=hausdorff fraction=0.005",
        "#budget rule=area fraction=0.005 tolerance=0.01",
        "#budget rule=hausdorff fraction=-0.005 tolerance=0.01",
        "#budget rule=hausdorff fraction=0.005 tolerance=nan",
        "#budget rule=hausdorff fraction=0.005 tolerance=0.01 tolerance=0.02",
        "#budget rule=hausdorff fraction=0.005 tolerance=0.01 colour=red",
    ],
)
def test_a_bad_budget_record_is_refused(record, tmp_path, capsys):
    _, _, path = _capsule_file(tmp_path)
    text = path.read_text()
    line = next(s for s in text.splitlines() if s.startswith("#budget"))
    src = tmp_path / "bad_budget.obj"
    src.write_text(text.replace(line, record))
    assert "#budget" in _decode_fails(src, capsys)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_second_or_late_budget_record_is_refused(tmp_path, capsys):
    _, _, path = _capsule_file(tmp_path)
    text = path.read_text()
    line = next(s for s in text.splitlines() if s.startswith("#budget"))
    for name, damaged in {
        "twice": text.replace(line, line + "\n" + line),
        "late": text.replace(line + "\n", "").replace("#end\n", line + "\n#end\n"),
    }.items():
        src = tmp_path / f"{name}.obj"
        src.write_text(damaged)
        assert "#budget" in _decode_fails(src, capsys), name


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("name", ["angle_block.STL", pytest.param("plate_holes.STL", marks=pytest.mark.slow)])
def test_a_damaged_cad_file_is_refused(name, shared_models, tmp_path, capsys):
    """A real part at --kinds all --max-error 0.001: its file decodes, and with one plane's or
    cylinder's numbers replaced by 999999999999 it is refused in one line, nothing written
    (the plane's decoded, exit 0, before the check)."""
    path = shared_models / "cad" / name
    if not path.is_file():
        pytest.skip(f"{path} not available")
    out = tmp_path / "part.obj"
    assert main(["simplify", str(path), "-o", str(out), "--kinds", "all", "--max-error", "0.001"]) == 0
    assert main(["decode", str(out), "-o", str(tmp_path / "part.ply")]) == 0
    text = out.read_text()
    capsys.readouterr()
    for kind, count in (("plane", 4), ("cylinder", 9)):
        line = next(s for s in text.splitlines() if s.startswith(f"#{kind} "))
        bad = tmp_path / f"damaged_{kind}.obj"
        bad.write_text(text.replace(line, f"#{kind} " + " ".join(["999999999999"] * count)))
        assert kind in _decode_fails(bad, capsys)


def test_the_writer_refuses_a_file_decode_would_refuse(tmp_path):
    """A primitive off its loops by more than the budget it is written with (one taken within
    a larger budget, or made by hand) is refused before anything is written."""
    from dataclasses import replace

    sc = S.combine(S.sphere_cap((0, 0, 0), 1.0, 4, 0.3), S.box((3, 0, 0), (1, 1, 1), 2))
    mesh = from_arrays(sc.vertices, sc.faces, number_format="%.6f")
    res = run(mesh, Parameters(kinds=("sphere",)))
    (cap,) = res.primitives
    out = tmp_path / "out.obj"
    write_simplified(out, mesh, simplify(mesh, [cap], budget=res.budget), parameters={})
    assert read_simplified(out).budget is not None
    moved = replace(cap, radius=cap.radius * 1.1)  # its loop 0.1 off: 20 times the budget
    with pytest.raises(ValueError, match="decode would refuse it"):
        write_simplified(tmp_path / "bad.obj", mesh, simplify(mesh, [moved], budget=res.budget), parameters={})
    assert not (tmp_path / "bad.obj").exists() and not (tmp_path / "bad.primitives.json").exists()
    write_simplified(tmp_path / "hand.obj", mesh, simplify(mesh, [moved]), parameters={})  # no budget: no check


def test_a_plane_skirt_follows_its_fade_and_leaves_the_plane_inside_exact():
    """A plane whose loop lies ``o`` off it fades the offset out over its skirt as
    ``o (1 - d / reach) ** 2``. Two lattice rows across the skirt interpolate that within
    ``M rho**2 / 2`` along a straight run (curvature ``M = 2 o / reach**2``, an equilateral
    lattice's circumradius ``rho = reach / (2 sqrt 3)``): ``o / 12``. At a corner of the loop
    the fade is the larger of two edges' (a ridge), and a triangle across the ridge cuts it by
    up to a quarter of ``o``. Past the skirt a row of points at no offset holds the
    rest of the region on the plane exactly."""
    from houghcore.kinds import Plane
    from houghcore.model.skirt import SKIRT, skirt
    from houghcore.model.trimmed import patch

    o = 0.01
    reach = SKIRT * o
    t = np.linspace(0, 1, 9)[:-1]
    ring = np.concatenate([np.c_[t, 0 * t], np.c_[1 + 0 * t, t], np.c_[1 - t, 1 + 0 * t], np.c_[0 * t, 1 - t]])
    loop = np.c_[ring, np.full(len(ring), o)]  # a unit square, 8 vertices a side, o above the plane
    P, F = patch(Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0), [loop], 48)
    edges = [(i, (i + 1) % len(loop)) for i in range(len(loop))]
    w = np.random.default_rng(0).dirichlet((1, 1, 1), size=(len(F), 4))  # points inside each face
    q = np.einsum("fkc,fcd->fkd", w, P[F]).reshape(-1, 3)
    want = skirt(q * [1, 1, 0], loop, np.tile([0.0, 0.0, o], (len(loop), 1)), edges)[:, 2]
    gap = np.abs(q[:, 2] - want)
    corner = np.linalg.norm(q[:, :2] - np.round(q[:, :2]), axis=1) < 2 * reach
    assert (want > 0).any() and (want == 0).any()  # the skirt fades out inside: both were sampled
    assert gap[~corner].max() <= o / 12 and gap.max() <= o / 4
    inside = np.min(np.c_[q[:, :2], 1 - q[:, :2]], axis=1) > 1.5 * reach
    assert inside.any() and np.abs(q[inside, 2]).max() <= 1e-15


def test_a_skirt_narrow_beside_long_loops_is_laid_coarser_not_finer_than_it_is_wide():
    """A 10 x 10 square whose 400 loop vertices lie 1e-4 off the plane (above the rounding
    share, 1e-6 of the span): the skirt is 4e-4 wide along 40 of loop, and two rows across
    it would be 1.4 M points (a plane of a subdivided CAD part took 12 s so). The lattice is
    laid at most :data:`MAX_SKIRT_POINTS` points strong; the loop is met exactly, the inside
    is the plane exactly and nothing strays past the offset."""
    from houghcore.kinds import Plane
    from houghcore.model.skirt import SKIRT
    from houghcore.model.trimmed import MAX_SKIRT_POINTS, patch

    o = 1e-4
    t = np.linspace(0, 1, 101)[:-1]
    ring = 10 * np.concatenate([np.c_[t, 0 * t], np.c_[1 + 0 * t, t], np.c_[1 - t, 1 + 0 * t], np.c_[0 * t, 1 - t]])
    loop = np.c_[ring, o * (-1.0) ** np.arange(len(ring))]  # up and down by o, vertex by vertex
    P, F = patch(Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0), [loop], 48)
    assert len(loop) < len(P) <= len(loop) + 1.2 * MAX_SKIRT_POINTS
    assert np.array_equal(P[: len(loop)], loop)
    assert np.abs(P[:, 2]).max() <= o
    past = np.min(np.c_[P[:, :2], 10 - P[:, :2]], axis=1) > SKIRT * o * (1 + 1e-9)  # past the skirt
    assert past.any() and np.abs(P[past, 2]).max() == 0.0  # the row that holds the inside on the plane
    a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert 100.0 <= area <= 100.0 * (1 + 1e-5)  # the square, and the zigzag's slopes in a band 40 long


@pytest.mark.parametrize("side", [1.001, 0.999, 0.0])
def test_a_skirt_whose_points_lie_past_its_reach_is_the_lookups_zeros_bit_for_bit(monkeypatch, side):
    """An exact part's skirt is a hair's breadth wide and its inner points all past it: the
    skirt then skips its lookup (:func:`houghcore.model.skirt._beyond`) and must give what the
    lookup gives, to the sign of each zero (the decoder welds by exact position). Points
    ``side`` reaches off a loop's edges, offsets of both signs: past the reach the shortcut
    is taken and agrees; within it, it is not."""
    import houghcore.model.skirt as sk

    rng = np.random.default_rng(1)
    t = np.linspace(0, 2 * np.pi, 13)[:-1]
    rim = np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]  # a regular 12-gon
    offsets = rng.uniform(-1e-4, 1e-4, (len(rim), 3))
    edges = [(i, (i + 1) % len(rim)) for i in range(len(rim))]
    reach = sk.SKIRT * float(np.linalg.norm(offsets, axis=1).max())
    ground = rim - offsets
    a, b = ground[[e[0] for e in edges]], ground[[e[1] for e in edges]]
    k = rng.integers(0, len(a), 200)
    d = b[k] - a[k]
    foot = a[k] + rng.uniform(0.2, 0.8, (200, 1)) * d  # away from the corners
    inward = np.c_[-d[:, 1], d[:, 0], np.zeros(200)]  # the edge's normal in its plane, into the 12-gon
    inward /= np.linalg.norm(inward, axis=1, keepdims=True)
    inward *= np.sign(np.einsum("ij,ij->i", inward, -foot))[:, None]
    points = foot + side * reach * inward  # side reaches off its edge (the feet's plane tilts a hair)
    points = np.concatenate([points, rng.uniform(-0.25, 0.25, (50, 3)) * [1, 1, 0]])  # the middle: far
    got = sk.skirt(points, rim, offsets, edges)
    assert sk._beyond(points, a, b, reach) == (side > 1)
    monkeypatch.setattr(sk, "_beyond", lambda *_: False)
    want = sk.skirt(points, rim, offsets, edges)
    assert got.tobytes() == want.tobytes()
    assert (side > 1) == (not want.any())  # past the reach every weight is 0, within it not


@pytest.mark.parametrize("radius, tolerance", [(1.0, 2e-2), (0.05, 1e-3), (0.02, 1e-3)])
def test_a_files_budget_sets_how_finely_its_curved_patches_are_tessellated(radius, tolerance):
    """``decode`` tessellates a primitive within a tenth of the file's budget: its triangles
    (those off the loop, whose chords are the file's) stand within ``tolerance`` of a sphere,
    at the fewest segments per turn that do, fewer than the default where the radius is small
    against the budget; never more than the default."""
    from houghcore.kinds import Sphere
    from houghcore.model.decode import DEFAULT_SEGMENTS, MAX_SEGMENTS, MIN_SEGMENTS, budget_segments
    from houghcore.model.trimmed import patch

    sphere = Sphere(center=np.zeros(3), radius=radius, faces=np.zeros(0, np.int64))
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    cap = radius * np.c_[np.sin(1.0) * np.cos(t), np.sin(1.0) * np.sin(t), np.full(40, np.cos(1.0))]
    segments = budget_segments(sphere, [cap], tolerance)
    pts, tris = patch(sphere, [cap], segments)
    w = np.random.default_rng(0).dirichlet((1, 1, 1), size=(len(tris), 8))
    q = np.einsum("fkc,fcd->fkd", w, pts[tris])[(tris >= len(cap)).all(axis=1)].reshape(-1, 3)
    assert len(q) and np.abs(np.linalg.norm(q, axis=1) - radius).max() <= tolerance
    # the fewest that hold it: one segment fewer would tilt an edge's angle past it
    held = 1 - 0.75 * tolerance / radius
    assert np.cos(2 * np.pi / segments) >= held > np.cos(2 * np.pi / (segments - 1)) and segments > MIN_SEGMENTS
    assert segments < DEFAULT_SEGMENTS == MAX_SEGMENTS == budget_segments(sphere, [cap], 1e-4 * radius)


def test_a_long_thin_cylinder_is_tessellated_across_its_axis_and_no_finer_than_the_engine_checked_it():
    """An edge round along a plate's side is a cylinder a hundred radii long. Its loops lie on
    it (an exact part), and chords along its axis lie on it too: the patch's points are
    ``RULED_ASPECT`` times sparser along the axis than round it, and its edges are measured
    across it. At the default 48 segments per turn it is then some thousand triangles (its
    isotropic patch was hundreds of thousands: plate_holes' four rounds made 1.26 M, 11 s of
    the file's check), every point of them within the loop chords' sagitta; and ``decode``
    tessellates it as the engine measured it (``check_segments``: about ``CHECK_TRIANGLES``)."""
    from houghcore.kinds import Cylinder
    from houghcore.model.decode import CHECK_TRIANGLES, DEFAULT_SEGMENTS, _default_patch
    from houghcore.model.trimmed import RULED_ASPECT, patch

    r, length = 0.01, 1.0
    cyl = Cylinder(axis_point=np.zeros(3), axis=np.array([0.0, 0.0, 1.0]), radius=r, h0=0.0, h1=length)
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.c_[r * np.cos(t), r * np.sin(t), np.zeros(24)]
    loops = [ring, (ring + [0, 0, length])[::-1]]
    pv, pf = patch(cyl, loops, DEFAULT_SEGMENTS)
    rows = np.ceil(length / (RULED_ASPECT * 2 * np.pi * r / DEFAULT_SEGMENTS))  # an isotropic patch: 16 times more
    assert len(pf) <= 2 * DEFAULT_SEGMENTS * (rows + 1)
    bary = np.array([(i / 8, j / 8, 1 - (i + j) / 8) for i in range(9) for j in range(9 - i)])
    inside = np.einsum("bk,fkd->fbd", bary, pv[pf]).reshape(-1, 3)
    sagitta = r * (1 - np.cos(np.pi / 24))  # of the loops' chords; the patch's own are at most as deep
    assert np.linalg.norm(inside[:, :2], axis=1).min() >= r - sagitta * (1 + 1e-9)
    pv, pf = _default_patch(cyl, loops, 1e-9)  # a budget that asks for the finest
    assert len(pf) <= 2 * CHECK_TRIANGLES
    radial = np.linalg.norm(pv[:, :2], axis=1)
    assert np.allclose(radial, r) and np.ptp(pv[:, 2]) == pytest.approx(length)  # still the whole cylinder


def test_a_solid_all_primitives_decodes_facing_out_whatever_each_primitives_outward_side():
    """A tube whose walls are two cylinders and whose caps are one sphere (through both caps'
    rims, within the budget of the thin annuli): no kept face or plane says which side is
    out, and the inner wall's outward side faces away from the solid. The decoded patches
    agree with one another across their seams and enclose the tube's volume (the inner wall
    was inside out: trimesh's winding inconsistent, a volume of 12.3 for 0.216)."""
    from houghcore.io.decoded import decoded_model
    from houghcore.kinds import Sphere

    inner = 1.0 - 0.005 * np.sqrt(12.0)
    scene = S.combine(*S.tube(inner_radius=inner, outer_radius=1.0, height=2.0, sections=96, rings=8))
    mesh = from_arrays(scene.vertices, scene.faces)
    walls = run(mesh, Parameters(kinds=("cylinder",), max_error=0.005)).primitives
    assert len(walls) == 2
    t = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    caps = np.flatnonzero(np.abs(np.abs(t.mean(axis=1)[:, 2]) - 1.0) < 1e-9)
    radius = float(np.sqrt(np.mean(np.sum(t[caps].reshape(-1, 3) ** 2, axis=1))))  # the rims' sphere
    model = simplify(mesh, [*walls, Sphere(np.zeros(3), radius, faces=caps)], budget=0.005)
    assert len(model.faces) == 0  # nothing kept: no side is given
    v, f = decoded_model(mesh, model)
    decoded = trimesh.Trimesh(v, f, process=False)
    decoded.merge_vertices()
    source = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))
    assert decoded.is_winding_consistent
    assert abs(decoded.volume / source.volume - 1.0) < 0.01  # the walls' chords: 0.3 % less


@pytest.mark.parametrize(
    "turned,said,volume",
    [
        (0, "watertight;", 1.0),
        (1, "watertight, but its faces' winding is inconsistent", None),
        (12, "watertight, but inside out (negative volume)", -1.0),
    ],
)
def test_decode_calls_a_mesh_watertight_only_when_it_is_a_solid_facing_out(turned, said, volume, tmp_path, capsys):
    """``decode`` says "watertight" of a closed mesh only when its faces are wound one way and
    face out: a closed unit cube with one face turned, or all 12, is named for what it is (a
    tube whose inner wall decoded inside out was called watertight)."""
    cube = trimesh.creation.box()
    faces = np.array(cube.faces)
    faces[:turned] = faces[:turned, ::-1]
    src = tmp_path / "cube.obj"
    src.write_text(
        "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in cube.vertices)
        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    )
    assert main(["decode", str(src), "-o", str(tmp_path / "rebuilt.ply")]) == 0
    assert said in capsys.readouterr().out
    assert main(["decode", str(src), "-o", str(tmp_path / "again.ply"), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["watertight"] and got["winding_consistent"] == (volume is not None)
    assert got["volume"] == (None if volume is None else pytest.approx(volume))


def test_one_primitive_through_a_bore_and_a_rod_decodes_each_piece_facing_out():
    """One cylinder may take disconnected faces of its surface that face opposite ways: a
    tube's inner wall faces its axis, and a rod of the same radius on the same axis faces
    away from it (a loose budget takes a bore and a boss so). Its patch is one orientation:
    each connected piece agrees with its own neighbours, and the decoded pair is two solids
    wound one way, of their volumes (the rod or the tube was inside out)."""
    from houghcore.io.decoded import decoded_model
    from houghcore.kinds import Cylinder

    r = 0.3
    tube = S.weld(S.combine(*S.tube(inner_radius=r, outer_radius=0.5, height=2.0, sections=48, rings=4)))
    rod = S.weld(S.combine(*S.closed_cylinder(center=(0, 0, 3), radius=r, height=2.0, sections=48, rings=4)))
    v = np.concatenate([tube.vertices, rod.vertices])
    f = np.concatenate([tube.faces, rod.faces + len(tube.vertices)])
    mesh = from_arrays(v, f)
    t = v[f]
    normal = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    radial = np.linalg.norm(t.mean(axis=1)[:, :2], axis=1)
    wall = np.flatnonzero((np.abs(radial - r) < 0.02) & (np.abs(normal[:, 2]) < 1e-9 * np.linalg.norm(normal, axis=1)))
    assert 0 < np.count_nonzero(wall < len(tube.faces)) < len(wall)  # faces of both pieces
    cyl = Cylinder(axis_point=np.zeros(3), axis=np.array([0.0, 0.0, 1.0]), radius=r, h0=-1.0, h1=4.0, faces=wall)
    model = simplify(mesh, [cyl], budget=0.005)
    dv, df = decoded_model(mesh, model)
    decoded = trimesh.Trimesh(dv, df, process=False)
    source = trimesh.Trimesh(v, f, process=False)
    assert source.is_winding_consistent and decoded.is_watertight and decoded.is_winding_consistent
    assert decoded.volume == pytest.approx(source.volume, rel=0.01)  # the walls' chords: well under 1 %


def test_open_edges_are_seams_only_where_each_lies_beside_its_twin():
    """``_orient`` reads a group of patches as a solid when its open edges are seams: two
    patches meeting at loop vertices written twice, a rounding apart. A closed box cut in two
    unwelded halves is so closed (whatever its triangle count); an open band's border, or a
    box with one face missing, is not."""
    from houghcore.model.decode import SEAM_GAP, _seams

    def open_edges(v, f):
        e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        uniq, uses = np.unique(e, axis=0, return_counts=True)
        return uniq[uses == 1]

    for subdivisions in (1, 3):
        box = S.weld(S.combine(S.box(extents=(2.0, 2.0, 2.0), subdivisions=subdivisions)))
        v, f = np.asarray(box.vertices, float), np.asarray(box.faces)
        top = v[f].mean(axis=1)[:, 2] > 0
        moved = v + 0.1 * SEAM_GAP * np.array([1.0, -1.0, 1.0])  # the top half's copy of the seam
        v2 = np.concatenate([v, moved])
        f2 = np.where(top[:, None], f + len(v), f)
        assert len(open_edges(v2, f2)) > 0 and _seams(v2, open_edges(v2, f2))
        assert not _seams(v, open_edges(v, f[1:]))  # a face missing: a hole's border
        assert not _seams(v, open_edges(v, f[~top]))  # the bottom half alone: an open box

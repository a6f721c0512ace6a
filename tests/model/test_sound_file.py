"""The written file is the model it claims to be: every simplified OBJ decodes, its decoded
model lies within the budget of the input and keeps its area, and the solid stays a solid.

Each case writes the real file, decodes it with the real ``decode`` and measures the decoded
mesh against the input (converged two-sided Hausdorff, :mod:`houghcore.assess.converged`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

import houghcore as hc
from houghcore import synthetic as S
from houghcore.assess.converged import converged_compare
from houghcore.detectors.regions import thin_faces
from houghcore.io.decoded import decode
from houghcore.model.loops import outward
from houghcore.model.soundness import AREA_TOLERANCE, check
from houghcore.vote.normals import face_frames

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared" / "models"
#: The tessellation's share of the budget the decoded model may use beyond it (the issue's 10 %).
TESSELLATION = 1.10


def _welded(v, f) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(v, float), np.asarray(f), process=True)


def _round_trip(mesh, tmp_path, **detect):
    """Detect, write, decode the file as a reader does; the decoded mesh and the result."""
    result = hc.detect(mesh, **detect)
    out = tmp_path / "model.simplified.obj"
    hc.write_simplified(hc.simplify(mesh, result), out)
    rebuilt = tmp_path / "model.rebuilt.ply"
    decode(out, rebuilt)
    got = trimesh.load(rebuilt, process=False)
    return got, result


def _figures(mesh, got) -> dict:
    """What the soundness asks of a decoded mesh ``got`` of ``mesh``, measured."""
    rep = converged_compare(mesh, np.asarray(got.vertices), np.asarray(got.faces))
    source = _welded(mesh.vertices, mesh.faces)
    decoded = _welded(got.vertices, got.faces)
    closed = bool(source.is_watertight)
    return {
        "hausdorff": rep.hausdorff / mesh.diagonal,
        "area": decoded.area / source.area - 1,
        "closed": closed,
        "decoded_closed": bool(decoded.is_watertight and decoded.is_winding_consistent),
        "volume": float(decoded.volume) if closed else 0.0,
        "source_volume": float(source.volume) if closed else 0.0,
        "area_times_diagonal": float(source.area * mesh.diagonal),
    }


def _assert_figures(fig: dict, budget: float, *, volume: float | None = None) -> None:
    """Within the budget (plus the tessellation's share), the input's area within 1 %, closed
    where the input was closed, and then its volume: within ``volume`` of the input's, or by
    default within what a surface within the budget of the input's can change it by (the
    budget times the input's area)."""
    assert fig["hausdorff"] <= TESSELLATION * budget, fig
    assert abs(fig["area"]) <= 0.01 + 1e-4, fig  # the area budget, and the file's rounded digits
    if fig["closed"]:
        assert fig["decoded_closed"], fig
        bound = volume * fig["source_volume"] if volume is not None else budget * fig["area_times_diagonal"]
        assert abs(fig["volume"] - fig["source_volume"]) <= bound, fig


def _assert_sound(mesh, got, budget: float, *, volume: float | None = None) -> None:
    _assert_figures(_figures(mesh, got), budget, volume=volume)


def _one_sided(result, mesh, tolerance: float) -> None:
    """Every primitive's faces face one side of its surface (slivers thinner than the budget aside)."""
    frames = face_frames(mesh.vertices, mesh.faces)
    for p in result.primitives:
        f = np.asarray(p.faces)
        o = outward(p, frames.centroids[f])
        o = o / np.linalg.norm(o, axis=1, keepdims=True)
        facing = np.einsum("ij,ij->i", frames.normals[f], o)
        side = np.sign(np.dot(facing, frames.areas[f]))
        wrong = (side * facing <= 0) & ~thin_faces(mesh.vertices, mesh.faces, frames, f, tolerance)
        assert not wrong.any(), (p.kind, int(wrong.sum()), len(f))


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_tube_walls_stay_two_surfaces(tmp_path) -> None:
    """A tube whose wall is the budget thick: one cylinder of the mean radius lies within the
    budget of both walls, whose normals face opposite ways; each wall must be its own
    primitive, and the decoded tube a closed solid of the tube's volume (one sheet before)."""
    outer = 1.0
    diag = np.sqrt(2**2 + 2**2 + 2**2)
    inner = outer - 0.005 * diag
    scene = S.combine(*S.tube(inner_radius=inner, outer_radius=outer, height=2.0, sections=96, rings=8))
    mesh = hc.from_arrays(scene.vertices, scene.faces)
    got, result = _round_trip(mesh, tmp_path, kinds="all")
    cylinders = [p for p in result.primitives if p.kind == "cylinder"]
    assert len(cylinders) == 2
    assert sorted(round(p.radius / inner, 3) for p in cylinders) == [1.0, round(outer / inner, 3)]
    _one_sided(result, mesh, 0.005 * mesh.diagonal)
    _assert_sound(mesh, got, 0.005, volume=0.01)


def test_a_pipe_bend_round_its_tube_is_one_torus_and_decodes(tmp_path) -> None:
    """A quarter bend of a pipe: a torus sector between two meridian circles, wrapping round
    the tube. No cut of the tube angle leaves its loops on one side, so its chart is the
    tube's (an annulus, as a cylinder's band): it is one torus, and its file decodes within
    the budget and the area (before, no chart held it and it was no candidate)."""
    bend = S.weld(S.combine(S.torus((0, 0, 0), 2.0, 0.5, sections=24, tube=24, arc=(0.0, 90.0))))
    mesh = hc.from_arrays(bend.vertices, bend.faces)
    got, result = _round_trip(mesh, tmp_path, kinds="torus", max_error=0.005)
    (torus,) = result.primitives
    assert len(torus.faces) == mesh.n_faces
    assert torus.major_radius == pytest.approx(2.0, rel=0.01) and torus.minor_radius == pytest.approx(0.5, rel=0.02)
    _assert_sound(mesh, got, 0.005)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_thin_plate_keeps_both_faces(tmp_path) -> None:
    """A plate as thick as the budget: its top and bottom lie within the budget of one mid
    plane; they stay two planes and the decoded plate keeps its volume."""
    thick = 0.005 * np.sqrt(4 + 4 + 0.005**2)
    plate = S.box(extents=(2.0, 2.0, thick), subdivisions=3)
    mesh = hc.from_arrays(plate.vertices, plate.faces)
    got, result = _round_trip(mesh, tmp_path, kinds="plane")
    tops = [p for p in result.primitives if abs(p.normal[2]) > 0.99]
    assert len(tops) == 2 and tops[0].normal[2] * tops[1].normal[2] < 0
    _one_sided(result, mesh, 0.005 * mesh.diagonal)
    _assert_sound(mesh, got, 0.005, volume=0.01)


def test_check_refuses_a_region_folded_over_its_surface() -> None:
    """Both walls of a tube in one cylinder of the mean radius: the inner wall's faces turn the
    other way in the chart, and the check says so face by face."""
    parts = S.tube(inner_radius=0.98, outer_radius=1.0, height=2.0, sections=48, rings=4)
    scene = S.combine(parts[0], parts[1])
    mesh = hc.from_arrays(scene.vertices, scene.faces)
    from houghcore.io.objsize import working_parts
    from houghcore.kinds import Cylinder
    from houghcore.model.loops import primitive_loops

    v, f = working_parts(mesh)
    both = Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.99, -1.0, 1.0, faces=np.arange(len(f)))
    verdict = check(both, primitive_loops(both, v, f), v, f, tolerance=0.02)
    assert not verdict.ok
    assert verdict.aligned is not None
    inner_faces = scene.labels == 1
    assert (verdict.aligned == ~inner_faces).all()
    outer = Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.0, -1.0, 1.0, faces=np.flatnonzero(~inner_faces))
    ok = check(outer, primitive_loops(outer, v, f), v, f, tolerance=0.02)
    assert ok.ok and abs(ok.area_ratio - 1) <= AREA_TOLERANCE


def test_a_sphere_that_inflates_its_bump_is_no_candidate() -> None:
    """A cap lying up to a tenth inside a larger sphere is within a loose budget of it at
    every point, yet that sphere's patch over it has about 4 % more area than the cap (the
    cone through the cap's rim cuts 2 pi 1.1^2 (1 - cos 55.3 deg) from it, against the cap's
    2 pi (1 - 0.5)): the check measures the change, and the engine, whose area budget is 1 %
    of the mesh's area, refuses the candidate while the cap's own sphere passes."""
    from houghcore.detectors.engine import Context
    from houghcore.io.objsize import Written, working_parts
    from houghcore.kinds import Sphere
    from houghcore.model.loops import primitive_loops
    from houghcore.parameters import Parameters

    cap = S.sphere_cap(radius=1.0, subdivisions=4, min_z=0.5)
    mesh = hc.from_arrays(cap.vertices, cap.faces)
    v, f = working_parts(mesh)
    everything = np.arange(len(f))
    own = Sphere(np.zeros(3), 1.0, faces=everything)
    big = Sphere(np.array([0.0, 0.0, -0.1]), 1.1, faces=everything)
    budget = 0.11 / float(mesh.diagonal)  # the cap lies within it of the big sphere
    verdict = check(big, primitive_loops(big, v, f), v, f, tolerance=budget * mesh.diagonal)
    assert verdict.ok and verdict.area_ratio > 1 + AREA_TOLERANCE
    ctx = Context(mesh, Parameters(max_error=budget))
    active = np.ones(len(f), bool)
    size = ctx.sizer.size(~active)
    assert ctx.decide(big, active, ~active, Written(), size) is None
    took = ctx.decide(own, active, ~active, Written(), size)
    assert took is not None and abs(took.area_change) <= ctx.area_allowance


def test_a_scans_noise_is_forgiven_and_a_coarse_exports_chords_only_under_coverage() -> None:
    """The area budget counts what a primitive changes, not the input's approximation of it.
    A sphere under 2 % vertex noise decodes about 17 % smaller than its rough faces, nearly all
    of it their tilt; a level-2 icosphere, corners on the sphere, is 1.8 % smaller than it (its
    chords). Under ``bytes`` (the file judged against the mesh as given) the chords count and
    the lone icosphere's sphere spends more than the 1 % budget; under ``coverage`` (the
    vertices are the true surface's) it is taken."""
    from houghcore.detectors.engine import Context
    from houghcore.io.objsize import Written, working_parts
    from houghcore.kinds import Sphere
    from houghcore.model.soundness import forgiven
    from houghcore.parameters import Parameters

    area = 4 * np.pi
    noisy = S.add_noise(S.combine(S.icosphere((0, 0, 0), 1.0, 4)), 0.02, rng=1)
    every = np.arange(len(noisy.faces))
    rough = check(Sphere(np.zeros(3), 1.0, faces=every), [], noisy.vertices, noisy.faces, tolerance=0.1)
    assert rough.area_change < -0.1 * area and rough.roughness > 0.1 * area
    assert abs(rough.area_change + forgiven(rough.roughness, "bytes")) <= AREA_TOLERANCE * area

    coarse = S.combine(S.icosphere((0, 0, 0), 1.0, 2))
    mesh = hc.from_arrays(coarse.vertices, coarse.faces)
    v, f = working_parts(mesh)
    every = np.arange(len(f))
    chords = check(Sphere(np.zeros(3), 1.0, faces=every), [], v, f, tolerance=0.1)
    assert chords.area_change > AREA_TOLERANCE * area and chords.roughness < 0
    assert forgiven(chords.roughness, "bytes") == 0.0
    assert abs(chords.area_change + forgiven(chords.roughness, "coverage")) <= 1e-3 * area
    for objective, taken in (("bytes", False), ("coverage", True)):
        ctx = Context(mesh, Parameters(max_error=0.02, objective=objective))
        active = np.ones(len(f), bool)
        got = ctx.decide(Sphere(np.zeros(3), 1.0, faces=every), active, ~active, Written(), ctx.sizer.size(~active))
        assert (got is not None) == taken, objective


def test_a_hole_of_tilted_faces_within_the_budget_is_filled_and_one_beyond_it_is_not() -> None:
    """A flat sheet with one vertex raised: its six faces tilt past the normal test (27 deg on
    a 0.1 edge raised 0.05). Within the budget (0.06) they are taken with the plane, which
    then has one loop, its outline; raised past the budget (0.2) they stay a hole."""
    from houghcore.detectors.engine import Context
    from houghcore.io.objsize import Written, working_parts
    from houghcore.kinds import Plane
    from houghcore.model.loops import primitive_loops
    from houghcore.parameters import Parameters

    sheet = S.plane_sheet((0, 0, 0), (2.0, 2.0), (20, 20))
    v = np.array(sheet.vertices, float)
    middle = int(np.argmin(np.linalg.norm(v[:, :2], axis=1)))
    for raised, filled in ((0.05, True), (0.2, False)):
        bumped = v.copy()
        bumped[middle, 2] = raised
        mesh = hc.from_arrays(bumped, sheet.faces)
        vv, ff = working_parts(mesh)
        ring = np.flatnonzero((ff == middle).any(axis=1))
        ctx = Context(mesh, Parameters(max_error=0.06 / float(mesh.diagonal)))
        active = np.ones(len(ff), bool)
        flat = np.setdiff1d(np.arange(len(ff)), ring)
        plane = Plane(np.array([0.0, 0.0, 1.0]), 0.0, faces=flat)
        got = ctx.decide(plane, active, ~active, Written(), ctx.sizer.size(~active))
        assert got is not None
        assert np.isin(ring, got.faces).all() == filled, raised
        assert (len(primitive_loops(got.primitive, vv, ff)) == 1) == filled, raised


# --------------------------------------------------------------------------- the whole grid
SETTINGS = (
    pytest.param({}, 0.005, id="defaults"),
    pytest.param({"kinds": "all", "max_error": 0.001}, 0.001, id="all-0.1%"),
    pytest.param({"kinds": "all", "max_error": 0.02}, 0.02, id="all-2%"),
)


def _shared(name: str) -> Path:
    path = SHARED / name
    if not path.is_file():
        pytest.skip(f"real meshes not available at {SHARED}")
    return path


SHARED_MESHES = (
    "cow.obj",
    "spot.obj",
    "penguin.obj",
    "human_man.obj",
    "sphere.obj",
    "cad/plate_holes.STL",
    "cad/angle_block.STL",
    "cad/octagonal_pocket.stl",
    "cad/1002_tray_bottom.STL",
    "cad/cylinder.stl",
    "cad/torus.STL",
)


def _measure_shared(name: str, detect: dict) -> dict:
    """One case of the grid, in a worker process: write, decode and measure."""
    import tempfile

    mesh = hc.load_mesh(SHARED / name)
    with tempfile.TemporaryDirectory() as folder:
        got, _ = _round_trip(mesh, Path(folder), **detect)
        return _figures(mesh, got)


@pytest.fixture(scope="module")
def shared_grid() -> dict:
    """Every shared mesh at every setting, measured on both cores (spawned workers: the
    engine's kernels load from numba's cache)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if not all((SHARED / n).is_file() for n in SHARED_MESHES):
        pytest.skip(f"real meshes not available at {SHARED}")
    cases = [(n, p.id, p.values[0]) for n in SHARED_MESHES for p in SETTINGS]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {(n, k): pool.submit(_measure_shared, n, d) for n, k, d in cases}
        return {key: f.result() for key, f in futures.items()}


@pytest.mark.slow
@pytest.mark.parametrize("setting", [p.id for p in SETTINGS])
@pytest.mark.parametrize("name", SHARED_MESHES)
def test_every_written_file_decodes_within_its_budget(name, setting, shared_grid) -> None:
    budget = {p.id: p.values[1] for p in SETTINGS}[setting]
    _assert_figures(shared_grid[name, setting], budget)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("detect,budget", SETTINGS)
def test_synthetic_scene_decodes_within_its_budget(detect, budget, tmp_path) -> None:
    scene = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3),
        *S.closed_cylinder((3, 0, 0), 0.5, 2.0),
        S.box((6, 0, 0), (1, 1, 1), 2),
        S.torus((3, 3, 0), 1.0, 0.3),
        S.cone((0, 3, 0), 30.0, 0.5, 2.0),
    )
    rng = np.random.default_rng(7)
    v = scene.vertices + rng.normal(scale=2e-4 * 9.0, size=scene.vertices.shape)  # noise under every budget
    mesh = hc.from_arrays(v, scene.faces)
    got, _ = _round_trip(mesh, tmp_path, **detect)
    _assert_sound(mesh, got, budget)


@pytest.mark.slow  # heavy: the hybrid's decimations and its measure against decimation
@pytest.mark.parametrize("detect,budget", SETTINGS)
def test_the_hybrid_of_a_synthetic_scene_decodes_within_its_budget(detect, budget, tmp_path) -> None:
    """``--rest decimate`` writes compact loops and a rest that follows them: the file (the
    hybrid, or the decimation it lost to) decodes within the budget, keeps the area and is
    closed where the scene is."""
    scene = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3),
        *S.closed_cylinder((3, 0, 0), 0.5, 2.0, sections=96),
        S.box((6, 0, 0), (1, 1, 1), 2),
        S.torus((3, 3, 0), 1.0, 0.3),
        S.cone((0, 3, 0), 30.0, 0.5, 2.0),
    )
    mesh = hc.from_arrays(scene.vertices, scene.faces)
    got, result = _round_trip(mesh, tmp_path, rest="decimate", **detect)
    assert result.primitives  # the scene's surfaces are primitives: the hybrid has something to compact
    _assert_sound(mesh, got, budget)


@pytest.mark.slow
def test_the_hybrid_of_a_machined_part_decodes_within_its_budget(tmp_path) -> None:
    mesh = hc.load_mesh(_shared("cad/plate_holes.STL"))
    got, result = _round_trip(mesh, tmp_path, kinds="all", max_error=0.001, rest="decimate")
    text = (tmp_path / "model.simplified.obj").read_text()
    assert text.count("#loop") > 20  # the hybrid, not the decimation: its bores' loops compact
    _assert_sound(mesh, got, 0.001)

"""The one engine: exact bytes, the error budget, the loop, scales and duplicates."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.engine import run, start
from houghcore.io.export import simplified_obj_text, write_obj
from houghcore.io.load import from_arrays, load_mesh
from houghcore.io.objsize import ObjSizer
from houghcore.kinds import Sphere
from houghcore.parameters import Parameters, all_kinds, budget_of, check_kinds
from houghcore.pipeline import simplify


def _mesh(scene, **kw):
    return from_arrays(scene.vertices, scene.faces, **kw)


def _surface_distance(p, x):
    from houghcore.kinds import KINDS

    return KINDS[p.kind].distance(p, x)


# -- exact bytes ---------------------------------------------------------------------------------
@pytest.mark.parametrize("corners", ["plain", "vt", "vn", "vt+vn"])
def test_sizer_equals_the_written_file(corners):
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((3, 0, 0), (1, 1, 1), 2))
    v, f = sc.vertices, sc.faces
    rng = np.random.default_rng(0)
    kw = {}
    if "vt" in corners:
        kw.update(texcoords=rng.random((len(v), 2)), face_texcoords=np.where(rng.random(f.shape) < 0.1, -1, f))
    if "vn" in corners:
        kw.update(file_normals=rng.normal(size=(len(v), 3)), face_file_normals=f)
    mesh = from_arrays(v, f, number_format="%.6f", **kw)
    # the #budget record when the file holds primitives; budgets the hand-made sphere's loops
    # (on any faces of the scene, up to 2.6 from it) lie within, or the writer refuses the file
    for budget in (None, 2 / 3, 0.9):
        sizer = ObjSizer(mesh, budget=budget)
        for k in (0, 1, 17, 300, len(f)):
            faces = np.sort(rng.choice(len(f), k, replace=False))
            prims = [Sphere((0, 0, 0), 1.0, faces)] if k else []
            removed = np.zeros(len(f), bool)
            removed[faces] = True
            text = simplified_obj_text(mesh, simplify(mesh, prims, budget=budget))
            assert sizer.size(removed, prims) == len(text.encode())
            assert text.count("#budget ") == (budget is not None and k > 0)


def test_sizer_of_a_soup_counts_the_welded_file(tmp_path):
    sc = S.combine(S.box((0, 0, 0), (1, 1, 1), 3), S.icosphere((2, 0, 0), 0.5, 2))
    soup_v = sc.vertices[sc.faces.reshape(-1)]
    path = tmp_path / "soup.stl"
    import trimesh

    trimesh.Trimesh(soup_v, np.arange(len(soup_v)).reshape(-1, 3), process=False).export(path)
    mesh = load_mesh(path)
    assert mesh.is_soup
    faces = np.arange(0, mesh.n_faces, 3)
    removed = np.zeros(mesh.n_faces, bool)
    removed[faces] = True
    prims = [Sphere((2, 0, 0), 0.5, faces)]
    for budget in (None, 1.0):  # the box's loops lie up to 2.1 from the sphere: within 1.0 of the diagonal
        text = simplified_obj_text(mesh, simplify(mesh, prims, budget=budget))
        assert ObjSizer(mesh, budget=budget).size(removed, prims) == len(text.encode())


# -- the budget ----------------------------------------------------------------------------------
def _noisy_sphere_scene(sigma):
    return S.add_noise(S.combine(S.icosphere((0, 0, 0), 1.0, 4), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 3)), sigma, rng=7)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("budget", [0.003, 0.01, 0.03])
def test_no_primitive_exceeds_the_budget_and_every_replaced_face_lies_within_it(budget):
    mesh = _mesh(_noisy_sphere_scene(0.01))
    res = run(mesh, Parameters(kinds=("sphere", "cylinder", "plane"), max_error=budget))
    tol = budget * mesh.diagonal
    assert res.budget == budget
    for c in res.steps:
        assert c.error <= budget
        corners = mesh.vertices[mesh.faces[c.faces]].reshape(-1, 3)
        assert _surface_distance(c.primitive, corners).max() <= tol * (1 + 1e-9)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_budget_drives_the_assignment():
    """A noisy sphere (sigma = 0.5 % of r, about 0.1 % of the diagonal): a wider budget takes
    more of its faces, all of them at five sigma. At sigma = 2 % of r its faces' roughness is
    more than the area budget allows: the smooth sphere would change the model's area by more
    than 1 %, so it is not taken (see the area budget in the README)."""
    sc = _noisy_sphere_scene(0.005)
    mesh = _mesh(sc)
    truth = sc.faces_of(0)
    taken = []
    for budget in (0.002, 0.005):
        res = run(mesh, Parameters(spheres=1, max_error=budget))
        (s,) = res.primitives
        taken.append(np.isin(truth, s.faces).mean())
        assert np.isin(s.faces, truth).all()  # never the box
    assert taken[0] < taken[1]
    assert taken[1] >= 0.99


def test_default_budget_is_used_and_reported():
    assert budget_of(Parameters()) == pytest.approx(0.005)
    assert Parameters().as_dict()["budget"] == pytest.approx(0.005)
    with pytest.raises(ValueError, match="max_error"):
        budget_of(Parameters(max_error=-1.0))


# -- the loop ------------------------------------------------------------------------------------
def _mixed():
    return _mesh(
        S.combine(
            S.icosphere((0, 0, 0), 1.0, 3),
            S.icosphere((0, 0, 1.8), 0.7, 3),
            *S.closed_cylinder((3, 0, 0), 0.5, 2.0),
            S.box((0, 3, 0), (2, 1, 1), 2),
        )
    )


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_run_is_accepting_the_first_candidate_again_and_again():
    mesh = _mixed()
    params = Parameters(kinds=all_kinds())
    res = run(mesh, params)
    state = start(mesh, params)
    taken = []
    while state.ranking():
        before = state.active.copy()
        ranking = state.ranking()
        assert [c.bytes_saved for c in ranking] == sorted((c.bytes_saved for c in ranking), reverse=True)
        nxt = state.accept(ranking[0])
        np.testing.assert_array_equal(state.active, before)  # states are immutable
        state = nxt
        taken = state.primitives
    assert [p.obj_line() for p in taken] == [p.obj_line() for p in res.primitives]
    assert len(res.primitives) >= 4
    kinds = [p.kind for p in res.primitives]
    assert kinds.count("sphere") == 2 and "cylinder" in kinds and "plane" in kinds


def _pockets():
    parts, fillets = S.pocket_grid((2, 2), fillet=0.08, sections=6)
    return _mesh(S.weld(S.combine(*parts))), fillets


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_objective_bytes_takes_only_what_pays_and_coverage_takes_every_surface():
    """A milled plate's short walls (two triangles) and fillets (twelve) cost about what
    their triangles cost: with the objective ``bytes`` each primitive taken saves bytes;
    with ``coverage`` every face is replaced, every fillet is a cylinder, every primitive
    within the budget, the most faces first, and the file still rebuilds (decode)."""
    mesh, fillets = _pockets()
    budget = 0.001
    by_bytes = run(mesh, Parameters(kinds=all_kinds(), max_error=budget))
    assert all(c.bytes_saved > 0 for c in by_bytes.steps)
    cover = run(mesh, Parameters(kinds=all_kinds(), max_error=budget, objective="coverage"))
    replaced = np.zeros(mesh.n_faces, bool)
    for p in cover.primitives:
        assert not replaced[p.faces].any()
        replaced[p.faces] = True
    assert replaced.all()
    assert all(c.error <= budget for c in cover.steps)
    assert sum(p.kind == "cylinder" for p in cover.primitives) == len(fillets)
    assert sum(len(p.faces) for p in by_bytes.primitives) < mesh.n_faces


def test_coverage_ranks_the_most_faces_first():
    mesh, _ = _pockets()
    state = start(mesh, Parameters(kinds=all_kinds(), max_error=0.001, objective="coverage"))
    sizes = [len(c.faces) for c in state.ranking()]
    assert sizes and sizes == sorted(sizes, reverse=True)
    with pytest.raises(ValueError, match="objective"):
        start(mesh, Parameters(objective="area"))


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_kind_that_found_nothing_looks_again_once_the_others_are_done(monkeypatch):
    """A kind whose votes are drowned at the start (here: a cone detector that sees nothing
    while the whole plate is there, as the plate's planes drown a real part's chamfers)
    proposes again when no kind has a candidate left, on the faces left: every countersink
    comes out. Without that rule the cones, never accepted, would never be looked for again."""
    from houghcore.detectors.registry import ConeDetector

    real = ConeDetector.propose
    calls = []

    def drowned(self, ctx, active):
        calls.append(int(np.count_nonzero(active)))
        return [] if np.all(active) else real(self, ctx, active)

    monkeypatch.setattr(ConeDetector, "propose", drowned)
    holes = [(-0.6 + 0.4 * i, -0.3 + 0.6 * j, 0.06) for j in range(2) for i in range(4)]
    parts, cones = S.countersunk_plate(holes)
    mesh = _mesh(S.weld(S.combine(*parts)))
    result = run(mesh, Parameters(kinds=("plane", "cylinder", "cone"), max_error=0.001))
    assert sum(p.kind == "cone" for p in result.primitives) == len(cones)
    assert calls[0] == mesh.n_faces and len(calls) >= 2 and calls[1] < mesh.n_faces


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_spheres_are_uncapped_by_default_and_capped_on_request():
    snowman = _mesh(
        S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((0, 0, 1.6), 0.7, 3), S.icosphere((0, 0, 2.7), 0.45, 3))
    )
    assert len(run(snowman, Parameters()).primitives) == 3
    assert len(run(snowman, Parameters(spheres=1)).primitives) == 1


def test_kinds_all_is_every_registered_kind():
    assert check_kinds("all") == all_kinds()
    assert {"sphere", "cylinder", "plane"} <= set(all_kinds())
    with pytest.raises(ValueError, match="kinds must be some of"):
        check_kinds("sphere,cone-ish")


# -- every scale, and one primitive seen twice is one ------------------------------------------
def test_a_big_and_a_small_sphere_come_out_of_one_run():
    """A head of 30 % of the scene's extent and a sphere of 2 % (radius) beside it."""
    extent = 10.0
    sc = S.combine(
        S.icosphere((0, 0, 0), 0.3 * extent / 2, 4),
        S.icosphere((4.8, 0, 0), 0.02 * extent, 3),
        S.box((-2.0, -4.5, 0), (6.0, 1.0, 1.0), 3),
        S.box((0, 0, -4.5), (1.0, 1.0, 1.0), 2),
    )
    mesh = _mesh(sc)
    assert max(np.ptp(mesh.vertices, axis=0)) == pytest.approx(extent, rel=0.05)
    spheres = [p for p in run(mesh, Parameters()).primitives if p.kind == "sphere"]
    radii = sorted(s.radius for s in spheres)
    assert len(spheres) == 2
    assert radii[0] == pytest.approx(0.02 * extent, rel=0.02) and radii[1] == pytest.approx(1.5, rel=0.02)


def test_a_sphere_seen_at_every_scale_is_one_primitive():
    mesh = _mesh(S.combine(S.icosphere((0, 0, 0), 1.0, 4), S.box((2.5, 0, 0), (1.5, 1.5, 1.5), 3)))
    res = run(mesh, Parameters())
    spheres = [p for p in res.primitives if p.kind == "sphere"]
    assert len(spheres) == 1
    assert len(spheres[0].faces) == 20 * 4**4  # all its faces


def test_a_cylinder_split_at_a_seam_is_one_cylinder():
    """Two half-tubes of one cylinder, their seam vertices not shared: one primitive."""
    whole = S.open_cylinder((0, 0, 0), 0.5, 2.0, sections=48, rings=8)
    v, f = whole.vertices, whole.faces
    x = v[f].mean(axis=1)[:, 0]
    halves = [S.Part(*S.compact(v, f[x >= 0]), "cylinder"), S.Part(*S.compact(v, f[x < 0]), "cylinder")]
    mesh = _mesh(S.combine(*halves, S.box((3, 0, 0), (1, 1, 1), 2)))
    cyl = [p for p in run(mesh, Parameters(kinds=("cylinder",))).primitives]
    assert len(cyl) == 1
    assert cyl[0].radius == pytest.approx(0.5, rel=1e-3)
    assert len(cyl[0].faces) == len(f)


def test_the_paper_path_at_a_fixed_cube_size_votes_once():
    mesh = _mixed()
    res = run(mesh, Parameters(cell_size=0.1, spheres=1))
    grids = res.state.memory["sphere"]["grids"]
    assert len(grids) == 1 and grids[0].cell_size == pytest.approx(0.1)
    assert res.steps[0].provenance["cell_size"] == pytest.approx(0.1)


def test_shared_soup_cylinder_is_replaced_whole(shared_models):
    mesh = load_mesh(shared_models / "cad" / "cylinder.stl")
    res = run(mesh, Parameters(kinds=all_kinds(), max_error=0.001))
    replaced = np.zeros(mesh.n_faces, bool)
    for p in res.primitives:
        replaced[p.faces] = True
    assert replaced.all()
    assert sorted(p.kind for p in res.primitives) == ["cylinder", "plane", "plane"]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_write_obj_round_trip_of_an_engine_result(tmp_path):
    mesh = _mixed()
    res = run(mesh, Parameters(kinds=all_kinds()))
    simp = simplify(mesh, res.primitives)
    n = write_obj(tmp_path / "out.obj", simp.vertices, simp.faces, primitives=simp.primitives)
    from houghcore.io.export import read_obj_primitives

    back = read_obj_primitives(tmp_path / "out.obj")
    assert n > 0 and [p.kind for p in back] == [p.kind for p in res.primitives]


# -- the paper's Table I, reproduced at a stated budget -------------------------------------
def _ellipsoid(center, axes, subdivisions=4):
    p = S.icosphere((0, 0, 0), 1.0, subdivisions)
    return S.Part(p.vertices * np.asarray(axes) + np.asarray(center), p.faces, "ellipsoid")


def _cheburashka():
    """A large round head (30 % of the model's height in radius) with two flat ears and a
    smaller body, all noisy: the model on which the head was missed or split in two."""
    return S.add_noise(
        S.combine(
            S.icosphere((0, 0, 0), 1.0, 4),
            _ellipsoid((1.15, 0, 0.75), (0.55, 0.2, 0.55)),
            _ellipsoid((-1.15, 0, 0.75), (0.55, 0.2, 0.55)),
            _ellipsoid((0, 0, -1.75), (0.75, 0.65, 0.9)),
        ),
        0.004,
        rng=11,
    )


def _homer():
    """A round head on a pear-shaped body with arms: the head is the one sphere."""
    return S.add_noise(
        S.combine(
            S.icosphere((0, 0, 1.9), 0.55, 4),
            _ellipsoid((0, 0, 0), (0.9, 0.75, 1.35)),
            _ellipsoid((1.05, 0, 0.3), (0.18, 0.18, 0.8), 3),
            _ellipsoid((-1.05, 0, 0.3), (0.18, 0.18, 0.8), 3),
        ),
        0.003,
        rng=12,
    )


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("make, radius", [(_cheburashka, 1.0), (_homer, 0.55)])
def test_one_sphere_at_two_percent_is_the_head_whole(make, radius):
    """``--spheres 1 --max-error 0.02``: the head comes out as one sphere, not missed and not
    split into concentric shells, and every replaced face lies within the budget."""
    sc = make()
    mesh = _mesh(sc)
    res = run(mesh, Parameters(spheres=1, max_error=0.02))
    (s,) = res.primitives
    head = sc.parts[0]
    assert np.linalg.norm(s.center - np.asarray(head.center)) <= 0.02 * radius
    assert s.radius == pytest.approx(radius, rel=0.02)
    corners = mesh.vertices[mesh.faces[s.faces]].reshape(-1, 3)
    assert np.abs(np.linalg.norm(corners - s.center, axis=1) - s.radius).max() <= 0.02 * mesh.diagonal
    # nearly all the head (faces inside the ears and body are on the sphere too)
    truth = sc.faces_of(0)
    assert np.isin(truth, s.faces).mean() >= 0.8


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("kind", ["cylinder", "plane", "cone", "torus"])
def test_a_detector_on_the_sub_mesh_of_the_active_faces_finds_what_it_finds_on_the_mesh(kind):
    """on_active runs the finders on the active faces alone when they are few: the same
    primitives, the same numbers, their faces numbered in the whole mesh."""
    from houghcore.detectors._common import active as D
    from houghcore.detectors.cone.detector import find_cones
    from houghcore.detectors.cylinder.detector import find_cylinders
    from houghcore.detectors.engine import Context
    from houghcore.detectors.plane import find_planes
    from houghcore.detectors.torus.detector import find_tori

    sc = S.combine(
        S.box((-3, 0, 0), (1, 1, 1), 3),
        *S.closed_cylinder((0, 0, 0), 0.5, 2.0, 48, 8),
        S.cone((3, 0, 0), 30.0, 0.5, 2.0, 48, 8),
        S.torus((0, 4, 0), 1.0, 0.3, 48, 16),
        S.box((4, 4, 0), (1, 1, 1), 3),
    )
    mesh = _mesh(sc)
    ctx = Context(mesh, Parameters(kinds=(kind,), max_error=0.002))
    active = np.ones(mesh.n_faces, bool)
    active[sc.labels == 0] = False  # the first box's faces are taken
    active[::7] = False  # and a few of every part's
    find = {"cylinder": find_cylinders, "plane": find_planes, "cone": find_cones, "torus": find_tori}[kind]
    attr = {"cylinder": "cylinder", "plane": "plane", "cone": "cone", "torus": "torus"}[kind]

    def run_(*a, **k):
        return [getattr(f, attr) for f in find(*a, **k)]

    whole = run_(ctx.vertices, ctx.faces, ctx.frames, active=active)
    sub = D.on_active(run_, ctx, active)
    assert active.sum() < D.COMPACT * len(active) and len(whole) > 0
    assert len(sub) == len(whole)
    for a, b in zip(whole, sub):
        assert a.obj_line("%.17g") == b.obj_line("%.17g")
        assert np.array_equal(a.faces, b.faces) and active[b.faces].all()


def test_the_engine_runs_openblas_on_one_thread_and_restores_it():
    """one_blas_thread: OpenBLAS's thread-local count is 1 inside (start and accept run in
    it) and what it was after."""
    from houghcore import _blas as threads

    with threads.one_blas_thread():
        pass
    setters = threads._blas_setters()

    def read():
        now = [fn(1) for fn in setters]  # set returns the count it replaces
        for fn, n in zip(setters, now):
            fn(n)
        return now

    before = read()
    with threads.one_blas_thread():
        inside = read()
    assert all(n == 1 for n in inside)
    assert read() == before
    assert start.__wrapped__ is not None  # start (and EngineState.accept) run inside it


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_runs_on_one_mesh_share_its_adjacency_and_find_the_same():
    """The viewer starts the engine at every cube size of one mesh: the working faces and their
    adjacency are computed once (read-only, shared), and a run finds what a first one found."""
    from houghcore.detectors.engine import run, start

    sc = S.combine(S.icosphere(radius=1.0, subdivisions=3), S.box((3, 0, 0), (1, 1, 1), 2))
    mesh = _mesh(sc)
    a = start(mesh, Parameters(kinds=("sphere", "plane"), resolution=40))
    b = start(mesh, Parameters(kinds=("sphere", "plane"), resolution=64))
    assert a.context.adjacency is b.context.adjacency and a.context.faces is b.context.faces
    assert not a.context.faces.flags.writeable and not a.context.adjacency.indices.flags.writeable
    other = start(_mesh(sc), Parameters(kinds=("sphere",)))
    assert other.context.adjacency is not a.context.adjacency
    first, again = (run(mesh, Parameters(kinds=("sphere", "plane"))) for _ in range(2))
    assert [p.obj_line("%.17g") for p in first.primitives] == [p.obj_line("%.17g") for p in again.primitives]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_shared_plate_is_replaced_whole_with_its_rounded_corners_as_tori(shared_models):
    """The plate with holes (inches exported in mm): under coverage every face is a primitive,
    and the bottom fillet (1/4 in) round each rounded corner (1 in) is a torus of R = 3/4 in,
    r = 1/4 in, not spheres or facets of cylinders."""
    path = shared_models / "cad" / "plate_holes.STL"
    if not path.is_file():
        pytest.skip(f"{path} not available")
    mesh = load_mesh(path)
    result = run(mesh, Parameters(kinds=all_kinds(), max_error=1e-3, objective="coverage"))
    assert not result.state.active.any()
    tori = [p for p in result.primitives if p.kind == "torus"]
    assert len(tori) == 4
    for t in tori:
        assert abs(t.major_radius - 19.05) < 1e-3 * 19.05 and abs(t.minor_radius - 6.35) < 1e-3 * 6.35
        assert abs(abs(t.axis[2]) - 1) < 1e-6


@pytest.mark.slow  # a branch of eight accepts, then three more runs
def test_an_undo_and_a_different_accept_see_no_memory_of_a_later_state():
    """Each state keeps its detectors' memory: after a branch is taken and undone, accepting
    from the earlier state gives what a fresh run gives (before, the failed peaks and fits of
    the undone branch leaked in: 12 candidates where a fresh run has 8)."""
    scene = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3),
        *S.closed_cylinder((3, 0, 0), 0.5, 2.0, sections=96),
        S.box((6, 0, 0), (1, 1, 1), 2),
        S.torus((3, 3, 0), 1.0, 0.3),
        S.cone((0, 3, 0), 30.0, 0.5, 2.0),
    )
    mesh = from_arrays(scene.vertices, scene.faces)
    params = Parameters(kinds=("sphere",), max_error=0.005)

    def seen(state):
        return [(c.kind, tuple(c.faces), c.bytes_saved, c.error) for c in state.ranking()]

    s0 = start(mesh, params)
    first = s0.ranking()
    assert len(first) >= 3
    s = s0
    while s.ranking() and len(s.taken) < 8:  # a branch whose failed peaks and fits pile up
        s = s.accept(s.ranking()[0])
    assert len(s.taken) >= 4
    for i in range(3):
        assert seen(s0.accept(first[i])) == seen(start(mesh, params).accept(first[i]))
    assert seen(s0) == [(c.kind, tuple(c.faces), c.bytes_saved, c.error) for c in first]


def test_a_proposal_made_again_beside_untouched_faces_is_not_decided_again(monkeypatch):
    """After an accept the sphere detector proposes again, many of the same spheres as
    before: one whose candidate lost no face and touches none taken is counted again
    (bytes), not decided again (region, soundness, error). The run is the one that decides
    every proposal afresh, step for step, with fewer decisions."""
    import houghcore.detectors.engine as E

    centres = [(0, 0, 0), (7, 1, 0), (2, 6, 3), (8, 8, -4)]  # apart: few of one's normal lines cross another's cell
    sc = S.combine(*[S.icosphere(c, 1.0, 3) for c in centres], S.box((0, 3.0, 0), (2.0, 1.0, 1.0), 2))
    mesh = _mesh(sc)
    params = Parameters(cell_size=0.25)  # one scale: the same peaks are proposed again
    calls = {"decide": 0}
    real = E.Context.decide

    def counted(self, *a, **k):
        calls["decide"] += 1
        return real(self, *a, **k)

    monkeypatch.setattr(E.Context, "decide", counted)

    def steps(result):
        return [(c.kind, c.primitive.obj_line("%.17g"), tuple(c.faces), c.bytes_saved, c.error) for c in result.steps]

    reused = run(mesh, params)
    n_reused = calls["decide"]
    fresh_seed = iter(range(10**9))
    monkeypatch.setattr(E, "seed_of", lambda prim: next(fresh_seed).to_bytes(8, "little"))  # no proposal seen twice
    calls["decide"] = 0
    fresh = run(mesh, params)
    assert sum(p.kind == "sphere" for p in reused.primitives) == 4
    assert steps(reused) == steps(fresh)
    assert n_reused < calls["decide"]


def test_a_proposals_seed_tells_apart_what_a_printout_would_not():
    """Two proposals are the same only when everything the engine decides from is: numbers,
    faces and provenance to the last digit, a long array in it whole (numpy prints 8 digits
    and elides the middle of a long array)."""
    from houghcore.detectors.engine import seed_of

    def sphere(x, y, r=1.0):
        return Sphere(np.zeros(3), r, np.arange(5), info={"x": x, "y": np.array([y])})

    long = np.arange(5000) * 1.0
    other = long.copy()
    other[2500] = -1.0
    same = seed_of(sphere(long, 0.1234567891234))
    assert same == seed_of(sphere(long.copy(), 0.1234567891234))
    assert same != seed_of(sphere(long, 0.1234567891235))
    assert same != seed_of(sphere(other, 0.1234567891234))
    assert same != seed_of(sphere(long, 0.1234567891234, r=1.0 + 1e-15))


def test_the_hybrids_early_refusal_is_a_bound_and_decides_as_the_full_path(monkeypatch):
    """Under the hybrid pricing a region whose decimated bytes less its line's cannot reach a
    byte is refused before its repair (:meth:`houghcore.detectors.engine.Context.cannot_pay`):
    every saving a decision counts after the repair is at most that bound
    (:meth:`houghcore.detectors.pricing.RestPrice.most` of the region before it), and a run
    refusing early takes what one refusing only after the repair and the pricing takes, the
    decimated bytes of half the part cut to a tenth (16 of its 40 regions are refused early)."""
    import houghcore.detectors.engine as E
    import houghcore.detectors.pricing as P
    import houghcore.detectors.regions as R
    from houghcore.kinds import KINDS

    part = S.polygon_pockets().part
    mesh = from_arrays(part.vertices, part.faces, number_format="%.6f")
    params = Parameters(kinds=("plane", "sphere"), max_error=0.001, rest="decimate")
    made = P.RestPrice.__init__

    def priced(self, *args):
        made(self, *args)
        x = self.vertices[mesh.faces].mean(axis=1)[:, 0]
        self.face_bytes = self.face_bytes * np.where(x < np.median(x), 0.1, 1.0)  # one half cheap

    monkeypatch.setattr(P.RestPrice, "__init__", priced)
    region, decide, saving, cannot_pay = R.region, E.Context.decide, E.Context.saving, E.Context.cannot_pay
    now: dict = {}
    counted, early = [], []

    def spy_region(*args, **kw):
        got = now["region"] = region(*args, **kw)
        return got

    def spy_decide(self, *args, **kw):
        now["deciding"] = True
        try:
            return decide(self, *args, **kw)
        finally:
            now.clear()

    def spy_saving(self, prim, *args):
        net = saving(self, prim, *args)
        if now.get("deciding"):  # not a rebyte: the region before its repair is known
            got = now["region"]
            assert np.isin(prim.faces, got.faces).all()  # the repair only drops faces
            own = KINDS[got.kind].line_floor(got, self.sizer.number_format) + 1
            counted.append((net, self.rest_price().most(got.faces, own)))
        return net

    def spy_cannot_pay(self, got):
        out = cannot_pay(self, got)
        early.append(out)
        return out

    monkeypatch.setattr(R, "region", spy_region)
    monkeypatch.setattr(E.Context, "decide", spy_decide)
    monkeypatch.setattr(E.Context, "saving", spy_saving)
    monkeypatch.setattr(E.Context, "cannot_pay", spy_cannot_pay)
    taken = [p.as_dict() for p in run(mesh, params).primitives]
    assert counted and all(net <= np.floor(bound) for net, bound in counted)
    assert any(early) and any(net > 0 for net, _ in counted)  # refused early, and taken
    monkeypatch.setattr(E.Context, "cannot_pay", lambda self, got: False)
    assert [p.as_dict() for p in run(mesh, params).primitives] == taken


def test_the_hybrids_pricing_is_made_on_another_thread_while_every_kind_proposes(monkeypatch):
    """Under ``rest="decimate"`` the pricing (:class:`houghcore.detectors.pricing.RestPrice`:
    a decimation of the whole mesh) is started with the run on a thread of its own, every kind
    proposes before the first decision waits for it, and the run takes what a run making the
    pricing on its own thread at the first decision takes."""
    import threading

    import houghcore._threads as T
    import houghcore.detectors.engine as E
    import houghcore.detectors.pricing as P
    from houghcore.detectors.registry import BUILTIN

    part = S.polygon_pockets().part
    mesh = from_arrays(part.vertices, part.faces, number_format="%.6f")
    params = Parameters(kinds=("plane", "sphere", "cylinder"), max_error=0.001, rest="decimate")
    events = []
    made = P.RestPrice.__init__

    def priced(self, *args):
        events.append(("priced", threading.current_thread() is threading.main_thread()))
        made(self, *args)

    class Spy:
        def __init__(self, inner):
            self.inner = inner

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def propose(self, ctx, active):
            events.append(("propose", self.inner.kind))
            return self.inner.propose(ctx, active)

    saving = E.Context.saving

    def spy_saving(self, *args):
        events.append(("decide", None))
        return saving(self, *args)

    monkeypatch.setattr(P.RestPrice, "__init__", priced)
    monkeypatch.setattr(E.Context, "saving", spy_saving)
    detectors = [Spy(BUILTIN[k]) for k in params.kinds]
    taken = [p.as_dict() for p in run(mesh, params, detectors=detectors).primitives]
    first = events.index(("decide", None))
    assert {e[1] for e in events[:first] if e[0] == "propose"} == set(params.kinds)
    assert ("priced", False) in events and taken  # on another thread; it pays
    events.clear()
    monkeypatch.setattr(T, "in_background", lambda fn, *a: _Done(fn(*a)))
    again = [p.as_dict() for p in run(mesh, params, detectors=detectors).primitives]
    assert ("priced", True) in events and again == taken


class _Done:
    """A finished job (:func:`houghcore._threads.in_background` made inline)."""

    def __init__(self, value):
        self.value = value

    def result(self, timeout=None):
        return self.value


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_region_checked_once_decides_as_a_fresh_check_and_keeps_each_proposals_record(monkeypatch):
    """A region's soundness check is made once (:meth:`houghcore.detectors.engine.Context.settled`):
    a run takes to the last bit what a run checking every region afresh takes, with fewer
    checks; and two proposals of one region each keep their own record and arrays (another
    peak's fit, a plane's outline)."""
    import dataclasses

    import houghcore.detectors.engine as E
    import houghcore.detectors.regions as R
    from houghcore.detectors.registry import BUILTIN
    from houghcore.io.objsize import Written

    mesh = _mixed()  # two spheres, each proposed at several scales
    params = Parameters()
    sound, settled, calls = R.sound, E.Context.settled, []

    def counted(*a, **kw):
        calls.append(1)
        return sound(*a, **kw)

    monkeypatch.setattr(R, "sound", counted)
    once = [p.as_dict() for p in run(mesh, params).primitives]
    checks = len(calls)
    calls.clear()

    def afresh(self, got):
        self._sound.clear()
        return settled(self, got)

    monkeypatch.setattr(E.Context, "settled", afresh)
    assert [p.as_dict() for p in run(mesh, params).primitives] == once
    assert checks < len(calls)
    monkeypatch.setattr(E.Context, "settled", settled)

    mesh, _ = _pockets()
    ctx = E.Context(mesh, Parameters(kinds=all_kinds(), max_error=0.001))
    active = np.ones(mesh.n_faces, bool)
    plane = BUILTIN["plane"].propose(ctx, active)[0]
    twins = [dataclasses.replace(plane, info={**plane.info, "peak": k}) for k in (1, 2)]
    calls.clear()
    a, b = (ctx.decide(p, active, ~active, Written(), ctx.sizer.size(~active)) for p in twins)
    assert len(calls) == 1  # the second proposal's region was not checked again
    assert a.provenance["peak"] == 1 and b.provenance["peak"] == 2 and b.primitive.info["peak"] == 2
    # a region the check kept whole is the proposal's own primitive, not a record made again
    # (a plane's record re-projects its outline: on a tilted plane it moved in the last bit)
    got = R.region(twins[1], ctx.vertices, ctx.faces, ctx.frames, ctx.adjacency, active, ctx.tolerance)
    assert ctx.settled(got)[0] is got and len(calls) == 1

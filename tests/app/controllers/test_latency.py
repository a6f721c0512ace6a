"""The mechanisms that keep the viewer fast (no timings here; benchmarks/bench_viewer.py times them):
a peak step does no engine work and renders once; an s step at a cached cube size is a cache
lookup; layers update their datasets in place rather than re-adding actors; a large mesh is
drawn as its level-of-detail copy while the user interacts and in full once idle."""

from __future__ import annotations

from unittest.mock import MagicMock

import numpy as np
import pytest
import pyvista as pv

from app.controllers import jobs
from app.controllers.controller import Controller
from app.model.state import AppState
from app.views.scene.view import SceneView
from houghcore import synthetic as S
from houghcore.io.load import from_arrays


def _mesh():
    sc = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2), S.box((1.2, 0, -1.4), (4.5, 2.0, 0.4), 2)
    )
    return from_arrays(sc.vertices, sc.faces)


@pytest.fixture
def sync(qapp, monkeypatch):
    """A synchronous controller over a mock view; ``calls`` counts the engine runs."""
    calls = []
    real = jobs.engine_states

    def counted(*a, **k):
        calls.append(a[3])  # the base state (None: a fresh engine start)
        return real(*a, **k)

    monkeypatch.setattr(jobs, "engine_states", counted)
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=True)
    ctl.open_mesh(_mesh())
    yield state, scene, ctl, calls
    ctl.shutdown()


def test_peak_step_does_no_engine_work_and_one_render(sync):
    state, scene, ctl, calls = sync
    state.cell_size = 0.15  # one grid for every candidate
    assert len(state.peaks) >= 2
    submitted = []
    ctl.runner.submit = lambda *a, **k: submitted.append(a[0])
    scene.reset_mock()
    n = len(calls)
    state.peak_index = 1
    assert submitted == [] and len(calls) == n
    assert [c[0] for c in scene.method_calls].count("render") == 1
    assert not any(c[0] in ("set_mesh", "set_volume") for c in scene.method_calls)  # same grid: no volume rebuild


def test_s_step_at_a_cached_cube_size_reuses_the_cache(sync):
    state, scene, ctl, calls = sync
    lo, hi = state.cell_size_range
    a, b = lo * 3, lo * 4
    state.cell_size = a
    state.cell_size = b
    n = len(calls)
    scene.reset_mock()
    state.cell_size = a  # back: a lookup
    assert len(calls) == n
    grids = [c.args[1] for c in scene.method_calls if c[0] == "set_volume"]
    assert [g.cell_size for g in grids] == [pytest.approx(ctl.analysis.grid_for(a).cell_size)]
    assert [c[0] for c in scene.method_calls].count("render") == 1


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_lod_copy_is_made_for_large_meshes_shown_while_interacting_and_dropped_when_idle(qtbot, monkeypatch):
    import app.controllers.display as C

    monkeypatch.setattr(C, "IDLE_MS", 50)
    state, scene = AppState(), MagicMock(spec=SceneView)
    shown = []
    scene.show_lod.side_effect = lambda on: (shown.append(bool(on)), True)[1]
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    ctl.lod.faces, ctl.lod.target = 100, 500  # the test mesh counts as large
    mesh = _mesh()
    ctl.open_mesh(mesh)
    assert ctl.runner.wait(30000) and state.peaks
    lod = [c for c in scene.method_calls if c[0] == "set_lod_mesh"]
    assert len(lod) == 1 and 0 < len(lod[0].args[1]) < mesh.n_faces
    state.dragging = True  # slider pressed: the LOD copy at once
    assert shown == [True]
    state.cell_size = state.cell_size_range[0] * 5
    state.dragging = False  # released: the vote starts without the debounce
    assert not ctl.analysis.timer.isActive() and ctl.runner.running("analysis")
    qtbot.waitUntil(lambda: shown[-1] is False, timeout=30000)  # idle: the full mesh again
    vols = [c for c in scene.method_calls if c[0] == "set_volume"]
    assert vols[-1].args[1].cell_size == pytest.approx(ctl.analysis.grid_for(state.cell_size).cell_size)
    # the votes come from the full mesh, never from the copy
    assert ctl.analysis.engine_state().context.mesh is mesh
    ctl.shutdown()


def test_small_meshes_get_no_lod_copy(sync):
    state, scene, ctl, calls = sync
    assert not any(c[0] == "set_lod_mesh" and c.args[0] is not None for c in scene.method_calls)


def test_lod_mesh_is_a_decimated_copy():
    sc = S.icosphere((0, 0, 0), 1.0, 5)
    v, f = jobs.lod_mesh(sc.vertices, sc.faces, 2000)
    assert 0 < len(f) <= 2200 and f.max() < len(v)


# -- the real view -------------------------------------------------------------------------
@pytest.fixture
def view(qtbot):
    v = SceneView(window_size=(320, 240))
    v.widget.show()
    qtbot.waitExposed(v.widget)
    ico = pv.Icosphere(radius=1.0, nsub=3)
    v.set_mesh(np.asarray(ico.points), np.asarray(ico.regular_faces))
    yield v
    v.close()


def test_layers_update_in_place_without_re_adding_actors(view):
    class Grid:
        origin, cell_size, shape = (0.0, 0.0, 0.0), 0.1, (10, 10, 10)

    view.set_peak_cell(Grid, (1, 1, 1))
    view.set_candidate_sphere((0, 0, 0), 0.5)
    view.set_voting_lines(np.zeros((3, 3)), np.eye(3), length=1.0)
    view.set_peaks(np.eye(3), None)
    votes = np.zeros(Grid.shape, np.float32)
    votes[2:4, 2:4, 2:4] = 3.0
    view.set_volume(votes, Grid, threshold=1.0)
    actors = view.plotter.renderer.actors
    before = {k: actors[k] for k in ("peak_cell", "candidate", "lines", "peaks", "volume")}
    view.render()
    view.set_peak_cell(Grid, (2, 3, 4))
    view.set_candidate_sphere((1, 0, 0), 0.25)
    view.set_voting_lines(np.ones((5, 3)), np.eye(3)[[0, 1, 2, 0, 1]], length=1.0)
    view.set_peaks(np.eye(3)[:2] * 2, None)
    votes[5:8, 5:8, 5:8] = 7.0
    view.set_volume(votes, Grid, threshold=1.0)
    view.render()
    actors = view.plotter.renderer.actors
    for k, a in before.items():
        assert actors[k] is a, k
    assert view.layer_dataset("peak_cell").bounds[0] == pytest.approx(0.2)
    assert view.layer_dataset("candidate").bounds[1] == pytest.approx(1.25, abs=1e-3)
    assert view.layer_dataset("lines").n_cells == 5
    assert view.layer_dataset("peaks").n_points == 2
    assert view.layer_dataset("volume").n_cells == 6 * (8 + 27)
    assert actors["volume"].mapper.scalar_range[1] == pytest.approx(7.0)
    assert view.bar_ticks("votes")[-1] == pytest.approx(7.0)


def test_the_candidate_sphere_is_one_unit_sphere_moved_not_a_new_source_each_time(view, monkeypatch):
    """pyvista.Sphere built and transformed a new source for every candidate drawn (35 ms of a
    peak step); the sphere drawn is still pyvista's, to float32 rounding."""
    made = []
    real = pv.Sphere
    monkeypatch.setattr(pv, "Sphere", lambda *a, **k: (made.append(k), real(*a, **k))[1])
    for c, r in (((0.0, 0.0, 0.0), 0.5), ((1.0, 2.0, 3.0), 0.25), ((-1.0, 0.0, 2.0), 2.0)):
        view.set_candidate_sphere(c, r)
        ref = real(radius=r, center=c, theta_resolution=48, phi_resolution=24)
        got = view.layer_dataset("candidate")
        scale = r + float(np.abs(c).max())  # float32 rounding of coordinates this large
        np.testing.assert_allclose(np.asarray(got.points), np.asarray(ref.points), rtol=0, atol=1e-6 * scale)
        np.testing.assert_array_equal(got.regular_faces, ref.regular_faces)
        np.testing.assert_allclose(got.point_data["Normals"], ref.point_data["Normals"], rtol=0, atol=1e-6)
    assert len(made) <= 1  # the unit sphere, once per process


def test_layers_cleared_or_drawn_otherwise_get_their_actor_back_when_drawn_alike(view, monkeypatch):
    """A kind switch and back (spheres -> cylinders -> spheres) cleared the votes, peak cube and
    peaks and swapped the candidate's sphere for a surface: four actors made anew (add_mesh,
    10-30 ms each) on the way back. A parked actor comes back with the new data and its style."""

    class Grid:
        origin, cell_size, shape = (0.0, 0.0, 0.0), 0.1, (10, 10, 10)

    votes = np.zeros(Grid.shape, np.float32)
    votes[2:4, 2:4, 2:4] = 3.0
    votes[5:7, 5:7, 5:7] = 1.0

    def spheres(k):
        view.set_peak_cell(Grid, (k, 1, 1))
        view.set_candidate_sphere((0, 0, 0), 0.5 * k)
        view.set_peaks(np.eye(3) * k, None)
        view.set_volume(votes * k, Grid, threshold=1.0)

    spheres(1)
    actors = view.plotter.renderer.actors
    before = {k: actors[k] for k in ("peak_cell", "candidate", "peaks", "volume")}
    view.render()
    # cylinders: no votes, no peaks; the candidate a surface
    view.set_peak_cell(None, None)
    view.set_peaks(None, None)
    view.set_volume(None, None, threshold=0.0)
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    view.set_candidate_surface(square, np.array([[0, 1, 2], [0, 2, 3]]), kind="plane")
    assert not any(k in view.plotter.renderer.actors for k in ("peak_cell", "peaks", "volume"))
    view.set_layer_style("peaks", visible=False)  # changed while it was out
    view.render()
    added = []
    real = view.plotter.add_mesh
    monkeypatch.setattr(view.plotter, "add_mesh", lambda *a, **k: (added.append(k.get("name")), real(*a, **k))[1])
    spheres(2)  # back to spheres
    view.render()
    actors = view.plotter.renderer.actors
    assert added == []
    for k, a in before.items():
        assert actors[k] is a, k
    assert view.layer_dataset("peak_cell").bounds[0] == pytest.approx(0.2)
    ref = pv.Sphere(radius=1.0, center=(0, 0, 0), theta_resolution=48, phi_resolution=24)
    assert view.layer_dataset("candidate").bounds == pytest.approx(ref.bounds, abs=1e-6)
    assert view.layer_dataset("peaks").bounds[1] == pytest.approx(2.0)
    assert actors["volume"].mapper.scalar_range == pytest.approx((2.0, 6.0))
    assert view.bar_ticks("votes")[-1] == pytest.approx(6.0) and view.layer_dataset("volume").n_cells == 6 * 16
    assert not actors["peaks"].GetVisibility() and actors["volume"].GetVisibility()
    view.set_candidate_surface(square, np.array([[0, 1, 2], [0, 2, 3]]), kind="plane")  # and the surface's back
    assert added == [] and view.layer_dataset("candidate").n_cells == 2


def test_highlight_change_keeps_the_mesh_faces(view):
    mesh = view.layer_dataset("mesh")
    polys = mesh.GetPolys()
    view.set_face_state(highlighted=np.array([0, 5]))
    assert mesh.GetPolys() is polys  # the triangles were not rebuilt
    assert np.flatnonzero(mesh.cell_data["state"]).tolist() == [0, 5]
    view.set_face_state(hidden=np.array([1]), highlighted=np.array([0]))
    assert mesh.n_cells == len(view.shown_faces()) == 1279
    assert mesh.cell_data["state"].sum() == 1


def test_lod_is_drawn_instead_of_the_mesh_and_back(view):
    assert not view.show_lod(True)  # no copy: always the full mesh
    ico = pv.Icosphere(radius=1.0, nsub=1)
    view.set_lod_mesh(np.asarray(ico.points), np.asarray(ico.regular_faces))
    assert view.show_lod(True) and view.lod_shown()
    actors = view.plotter.renderer.actors
    assert actors["mesh_lod"].GetVisibility() and not actors["mesh"].GetVisibility()
    view.render()
    assert not view.show_lod(True)  # no change: nothing to render
    assert view.show_lod(False) and not view.lod_shown()
    actors = view.plotter.renderer.actors
    assert actors["mesh"].GetVisibility() and not actors["mesh_lod"].GetVisibility()


# -- the first frame and large meshes --------------------------------------------------------
def test_the_first_frame_is_drawn_before_the_engine_grid_is_made(qapp):
    """Opening renders the mesh first; the default cube size (houghcore.pipeline, numba) comes after."""
    state, scene = AppState(), MagicMock(spec=SceneView)
    at_render = []
    scene.render.side_effect = lambda: at_render.append(state.cell_size)
    ctl = Controller(state, scene, synchronous=True)
    assert ctl.analysis._base_params is None  # no Parameters() (nor its imports) yet
    ctl.open_mesh(_mesh())
    assert at_render[0] == 0.0  # the mesh alone: no grid chosen yet
    assert state.cell_size > 0 and state.peaks
    assert ctl.analysis.base_params is ctl.analysis.params  # made once, when first needed
    ctl.shutdown()


def test_table_i_and_the_error_map_of_a_mesh_opened_wait_for_its_first_candidates(qtbot):
    """Queued behind the first analysis, they started as its candidates arrived and took the
    CPU from drawing them; they are asked for once the candidates are shown."""
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    order = []
    submit, show = ctl.runner.submit, ctl.analysis.show_engine
    ctl.runner.submit = lambda kind, *a, **k: (order.append(str(kind)), submit(kind, *a, **k))[1]
    ctl.analysis.show_engine = lambda key: (order.append("candidates"), show(key))[1]
    ctl.open_mesh(_mesh())
    qtbot.waitUntil(lambda: state.table is not None and ctl.error_map.distances is not None, timeout=30000)
    assert order.index("analysis") < order.index("candidates") < order.index("table") < order.index("error")
    ctl.shutdown()


def test_an_edit_whose_ranking_is_at_hand_renders_once(qtbot):
    """The edit's own frame waits EDIT_FRAME_MS for the ranking's: an undo (its state cached)
    is one render, not the substitution's frame and then the ranking's (two software-Mesa
    frames in a row: the ranking waited for both). The error map, measured again after the
    edit pauses, draws its own frame when its measure lands (then or later: not counted)."""
    from app.controllers.edits import EDIT_FRAME_MS

    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    measured, edit_frames = ctl.error_map._on_done, []
    in_map = [False]

    def map_done(result):
        in_map[0] = True
        try:
            measured(result)
        finally:
            in_map[0] = False

    ctl.error_map._on_done = map_done
    scene.render.side_effect = lambda *a, **k: None if in_map[0] else edit_frames.append(1)
    ctl.open_mesh(_mesh())
    qtbot.waitUntil(lambda: bool(state.peaks) and not state.busy, timeout=30000)
    assert ctl.edits.accept()
    qtbot.waitUntil(lambda: len(state.accepted) == 1 and ctl.analysis.is_current() and not state.busy, timeout=30000)
    qtbot.wait(2 * EDIT_FRAME_MS)
    edit_frames.clear()
    assert ctl.edits.undo() and ctl.analysis.is_current()  # from the cache, at once
    qtbot.wait(3 * EDIT_FRAME_MS)
    assert len(edit_frames) == 1
    ctl.shutdown()


def test_a_synchronous_window_counts_table_i_as_it_opens(qapp):
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=True)
    ctl.open_mesh(_mesh())
    assert state.peaks and state.table is not None and ctl.error_map.distances is not None
    ctl.shutdown()


def test_large_meshes_show_the_exact_votes_of_a_new_cube_size_before_the_candidates(sync):
    state, scene, ctl, calls = sync
    ctl.analysis.preview_faces = 100  # the test mesh counts as large
    order = []
    real_show = ctl.analysis.show_engine
    ctl.analysis.show_engine = lambda key: (order.append("candidates"), real_show(key))[1]
    scene.reset_mock()
    scene.set_volume.side_effect = lambda votes, grid, **kw: order.append(("votes", np.array(votes), grid))
    state.cell_size = state.cell_size_range[0] * 8
    first = order[0]
    assert first[0] == "votes" and order.index("candidates") > 0
    # the votes drawn early are the engine's accumulator at that cube size, exactly
    grid, votes = ctl.analysis.shown_grid()
    assert first[2].cell_size == pytest.approx(grid.cell_size) and first[2].shape == grid.shape
    np.testing.assert_array_equal(first[1], votes)
    assert first[2].cell_size == pytest.approx(ctl.analysis.grid_for(state.cell_size).cell_size)


def test_small_meshes_vote_once_per_cube_size(sync, monkeypatch):
    state, scene, ctl, calls = sync
    used = []
    monkeypatch.setattr(jobs, "votes_then_states", lambda *a: used.append(a))
    state.cell_size = state.cell_size_range[0] * 8
    assert used == [] and state.peaks


def test_large_meshes_compute_the_other_kinds_only_when_asked(qtbot):
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    ctl.analysis.prefetch_faces = 100  # the test mesh counts as large
    ctl.open_mesh(_mesh())
    assert ctl.runner.wait(30000) and state.peaks
    ctl.analysis.prefetch()  # idle: nothing is started
    assert not ctl.runner.running("prefetch")
    ctl.analysis.prefetch_faces = 10**9
    ctl.analysis.prefetch()
    assert ctl.runner.running("prefetch")
    ctl.shutdown()


def test_an_accept_whose_ranking_takes_a_software_frame_renders_once(qtbot, monkeypatch):
    """An accept's ranking takes 50-250 ms on a CAD part: the edit's own frame, drawn 50 ms
    after the accept, ran beside it (two software-Mesa frames, the second one late), where
    one frame can show both."""
    import time

    real = jobs.engine_states

    def a_frame_long(*a, **k):  # the ranking of a CAD part's accept: 120 ms of the worker
        t = time.perf_counter()
        out = real(*a, **k)
        time.sleep(max(0.0, 0.12 - (time.perf_counter() - t)))
        return out

    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    ctl.open_mesh(_mesh())
    qtbot.waitUntil(lambda: bool(state.peaks) and not state.busy, timeout=30000)
    monkeypatch.setattr(jobs, "engine_states", a_frame_long)
    ctl.analysis.prefetch_timer.stop()
    qtbot.waitUntil(lambda: not state.busy, timeout=30000)
    scene.render.reset_mock()
    assert ctl.edits.accept()
    qtbot.waitUntil(lambda: len(state.accepted) == 1 and ctl.analysis.is_current(), timeout=30000)
    renders = scene.render.call_count
    ctl.shutdown()
    assert renders == 1


# -- no waiting on what the action does not need ----------------------------------------------
@pytest.fixture
def idle_async(qtbot):
    """An asynchronous controller over a mock view, idle on the test mesh (prefetches done)."""
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=30)
    ctl.open_mesh(_mesh())
    qtbot.waitUntil(lambda: bool(state.peaks) and not state.busy, timeout=30000)
    ctl.analysis.prefetch_timer.stop()
    qtbot.waitUntil(lambda: not state.busy and not ctl.runner.running("prefetch"), timeout=30000)
    order: list = []
    submit = ctl.runner.submit
    ctl.runner.submit = lambda kind, *a, **k: (order.append(str(kind)), submit(kind, *a, **k))[1]
    yield state, scene, ctl, order
    ctl.shutdown()


def test_a_single_cube_size_step_after_a_pause_is_voted_at_once_and_a_burst_coalesces(qtbot):
    """One key press is asked for at once (the 60 ms debounce was a wait before every s step);
    the presses of a held key that follow it within the debounce wait for the burst's end."""
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=5000)  # a debounce no test outwaits
    ctl.open_mesh(_mesh())
    qtbot.waitUntil(lambda: bool(state.peaks) and not state.busy, timeout=30000)
    submitted = []
    submit = ctl.runner.submit
    ctl.runner.submit = lambda kind, *a, **k: (submitted.append(str(kind)), submit(kind, *a, **k))[1]
    lo = state.cell_size_range[0]
    state.cell_size = lo * 5  # one key press
    assert submitted.count("analysis") == 1 and not ctl.analysis.timer.isActive()
    state.cell_size = lo * 6  # the key held: these come within the debounce
    state.cell_size = lo * 7
    assert submitted.count("analysis") == 1 and ctl.analysis.timer.isActive()
    ctl.shutdown()


def test_an_accept_asks_for_its_ranking_before_drawing_the_substitution(idle_async):
    """The worker steps the engine while the GUI thread draws the accepted surface (25-50 ms
    on a CAD part): drawn first, the ranking's job started only after it."""
    state, scene, ctl, order = idle_async
    scene.set_accepted_spheres.side_effect = lambda *a, **k: order.append("substitution drawn")
    assert ctl.edits.accept()
    assert order.index("analysis") < order.index("substitution drawn")


def test_an_undo_at_hand_draws_the_substitutions_into_its_ranking_frame(idle_async, qtbot):
    """A ranking at hand is shown at once: the substitutions drawn after it would miss its frame."""
    state, scene, ctl, order = idle_async
    assert ctl.edits.accept()
    qtbot.waitUntil(lambda: ctl.analysis.is_current() and not state.busy, timeout=30000)
    calls = []
    scene.set_accepted_spheres.side_effect = lambda *a, **k: calls.append("substitutions")
    scene.render.side_effect = lambda *a, **k: calls.append("render")
    assert ctl.edits.undo() and ctl.analysis.is_current()
    assert calls[:2] == ["substitutions", "render"]


def test_table_i_waits_for_the_ranking_of_an_accept(idle_async, qtbot):
    """Table I and the error map are counted once the accept's ranking is shown: asked for with
    the accept, they ran beside the ranking's drawing."""
    state, scene, ctl, order = idle_async
    real = ctl.analysis.show_engine
    ctl.analysis.show_engine = lambda key: (order.append("ranking shown"), real(key))[1]
    assert ctl.edits.accept()
    assert "table" not in order
    qtbot.waitUntil(lambda: "table" in order, timeout=30000)
    assert order.index("analysis") < order.index("ranking shown") < order.index("table")


def test_the_other_kinds_are_prefetched_only_once_the_user_is_idle(idle_async, qtbot):
    """After the user's own analysis, the other kinds' states (a job each, which no key press
    can stop midway) wait for the prefetch timer: started at once, the next s step waited."""
    state, scene, ctl, order = idle_async
    ctl.analysis.prefetch_timer.setInterval(60_000)  # the user is never idle long enough here
    state.cell_size = state.cell_size_range[0] * 5
    qtbot.waitUntil(lambda: ctl.analysis.is_current() and not ctl.runner.running("analysis"), timeout=30000)
    qtbot.wait(200)
    assert "analysis" in order and "prefetch" not in order
    assert ctl.analysis.prefetch_timer.isActive()

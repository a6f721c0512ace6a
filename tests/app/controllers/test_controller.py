"""The controller against ``MagicMock(spec=SceneView)`` with synchronous workers.

Each test asserts which view methods were called with which data, and that the state
holds exactly what the houghcore pipeline computes for the same input.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from unittest.mock import MagicMock

import numpy as np
import pytest

from app.controllers import jobs
from app.controllers.controller import Controller
from app.controllers.workers import Runner
from app.model.state import AppState
from app.views.scene.view import SceneView
from houghcore import synthetic as S
from houghcore.io.load import from_arrays, load_mesh
from houghcore.parameters import Parameters, make_grid
from houghcore.vote.dense import lines_through_cell
from houghcore.vote.normals import face_frames


def _scene():
    """Two spheres beside a box: two clear peaks, ~2.9k faces (fast)."""
    sc = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2), S.box((1.2, 0, -1.4), (4.5, 2.0, 0.4), 2)
    )
    return sc, from_arrays(sc.vertices, sc.faces)


@pytest.fixture
def setup(qapp):
    sc, mesh = _scene()
    state, scene = AppState(), MagicMock(spec=SceneView)
    scene.camera_state.return_value = {"position": [1.0, 2.0, 3.0]}
    ctl = Controller(state, scene, synchronous=True)
    ctl.open_mesh(mesh)
    yield sc, mesh, state, scene, ctl
    ctl.shutdown()


def _last(scene, name):
    calls = [c for c in scene.method_calls if c[0] == name]
    assert calls, f"SceneView.{name} was never called"
    return calls[-1]


def _engine(mesh, **kw):
    from houghcore.detectors.engine import start

    return start(mesh, Parameters(kinds=("sphere",), **kw))


def _facet_votes(mesh, grid, active=None):
    """The votes the sphere detector casts: each facet's line once (the boxes' sides are
    facets of many triangles), of the facets with faces in the mesh."""
    from houghcore.detectors.engine import sphere_lines
    from houghcore.vote.votes import cast_votes

    lines = sphere_lines(mesh, face_frames(mesh.vertices, mesh.faces))
    alive = np.ones(mesh.n_faces, bool) if active is None else active
    return cast_votes(lines.frames, grid, active=lines.voters(alive)).data


def test_open_draws_mesh_votes_and_peaks_from_the_engine(setup):
    """The list is the engine's ranking (multi-scale by default, as the CLI), the heat volume
    the votes of the current candidate's scale."""
    sc, mesh, state, scene, ctl = setup
    args = _last(scene, "set_mesh").args
    np.testing.assert_array_equal(args[0], mesh.vertices)
    np.testing.assert_array_equal(args[1], mesh.faces)
    eng = _engine(mesh)
    ranking = eng.ranking()
    assert [r.faces for r in state.peaks] == [len(c.faces) for c in ranking]
    assert [r.bytes_saved for r in state.peaks] == [c.bytes_saved for c in ranking]
    first = ranking[0]
    grid = next(g for g in eng.memory["sphere"]["grids"] if g.cell_size == first.provenance["cell_size"])
    votes = _facet_votes(mesh, grid)
    call = _last(scene, "set_volume")
    np.testing.assert_array_equal(call.args[0], votes)
    assert call.args[1] == grid
    assert call.kwargs["threshold"] == pytest.approx(state.volume_threshold * votes.max())
    assert state.grid_shape == grid.shape and state.cell_size == grid.cell_size
    # the top candidate is the big sphere, drawn as the candidate, its faces highlighted
    cand = state.candidate
    assert cand is not None and abs(cand.primitive.radius - 1.0) < 0.01
    c = _last(scene, "set_candidate_sphere").args
    np.testing.assert_allclose(c[0], cand.primitive.center)
    assert c[1] == cand.primitive.radius
    np.testing.assert_array_equal(_last(scene, "set_face_state").kwargs["highlighted"], cand.faces)
    assert state.peaks[0].status == "sphere" and state.peaks[0].faces == len(cand.faces)
    assert state.peaks[0].votes == first.provenance["votes"]
    assert scene.method_calls[-1][0] == "render"


def test_choosing_a_peak_updates_cell_candidate_and_plot_data(setup):
    sc, mesh, state, scene, ctl = setup
    i = next(k for k, r in enumerate(state.peaks) if r.status == "sphere" and abs(r.radius - 0.6) < 0.01)
    scene.reset_mock()
    state.peak_index = i
    assert _last(scene, "set_peak_cell").args[1] == state.peaks[i].cell
    assert state.candidate is ctl.analysis.view.candidates[i]
    assert _last(scene, "set_candidate_sphere").args[1] == pytest.approx(0.6, rel=0.01)
    names = [c[0] for c in scene.method_calls]
    assert names.count("render") == 1 and names[-1] == "render"


def test_accept_stops_the_faces_voting_and_updates_table(setup):
    sc, mesh, state, scene, ctl = setup
    cand = state.candidate
    assert ctl.edits.accept()
    assert len(state.accepted) == 1 and state.accepted[0].faces == tuple(int(f) for f in cand.faces)
    active = np.ones(mesh.n_faces, bool)
    active[cand.faces] = False
    grid, _ = ctl.analysis.shown_grid()
    expected = _facet_votes(mesh, grid, active)
    np.testing.assert_array_equal(_last(scene, "set_volume").args[0], expected)
    np.testing.assert_array_equal(_last(scene, "set_face_state").kwargs["hidden"], np.sort(cand.faces))
    ((center, radius),) = _last(scene, "set_accepted_spheres").args[0]
    np.testing.assert_allclose(center, cand.primitive.center)
    assert state.table.after.faces == mesh.n_faces - len(cand.faces)
    assert state.table.primitives == 1
    assert abs(state.candidate.primitive.radius - 0.6) < 0.01  # next: the small sphere
    assert state.peak_index == 0 and state.can_undo and not state.can_redo
    eng = _engine(mesh)
    assert ctl.analysis.engine_state().primitives[0].as_dict() == eng.accept(eng.ranking()[0]).primitives[0].as_dict()


def test_table_one_is_saved_as_the_cli_formats_it(setup, tmp_path):
    from houghcore.assess.metrics import format_table

    sc, mesh, state, scene, ctl = setup
    ctl.edits.accept()
    for ext in ("md", "csv", "json"):
        ctl.files.save_table(tmp_path / f"t.{ext}")
        assert (tmp_path / f"t.{ext}").read_text() == format_table([state.table], ext)
    with pytest.raises(ValueError, match="md, .csv or .json"):
        ctl.files.save_table(tmp_path / "t.txt")


def test_reject_undo_redo(setup):
    sc, mesh, state, scene, ctl = setup
    first = state.peaks[0].cell
    assert ctl.edits.reject()
    assert state.rejected[0].cell == first
    assert first not in [r.cell for r in state.peaks]  # excluded from the search
    assert ctl.edits.undo()
    assert state.rejected == () and state.peaks[0].cell == first
    assert state.can_redo
    assert ctl.edits.redo()
    assert len(state.rejected) == 1 and state.peaks[0].cell != first
    assert not ctl.edits.redo()


def test_remove_an_accepted_substitution_is_undoable(setup):
    sc, mesh, state, scene, ctl = setup
    ctl.edits.accept()
    ctl.edits.accept()
    assert len(state.accepted) == 2
    second = state.accepted[1]
    assert ctl.edits.remove("accepted", 0)
    assert state.accepted == (second,)
    assert state.table.after.faces == mesh.n_faces - len(second.faces)
    ctl.edits.undo()
    assert len(state.accepted) == 2


def test_too_large_grid_is_refused_and_snaps_back(setup):
    sc, mesh, state, scene, ctl = setup
    good = state.cell_size
    scene.reset_mock()
    state.cell_size = good / 5000
    assert "refused" in state.error and "GiB" in state.error
    assert state.cell_size == good
    assert not [c for c in scene.method_calls if c[0] == "set_volume"]


def test_cell_size_change_revotes_with_the_new_grid(setup):
    sc, mesh, state, scene, ctl = setup
    state.cell_size = 0.2
    grid = make_grid(mesh.bounds, Parameters(cell_size=0.2))
    assert _last(scene, "set_volume").args[1] == grid
    assert state.grid_shape == grid.shape


def test_analysis_error_keeps_the_last_good_result(setup, monkeypatch):
    sc, mesh, state, scene, ctl = setup
    peaks, good = state.peaks, state.cell_size

    def boom(*a, **k):
        raise RuntimeError("kernel exploded")
        yield

    monkeypatch.setattr(jobs, "engine_states", boom)
    state.cell_size = good * 1.5
    assert "kernel exploded" in state.error
    assert state.peaks == peaks and state.cell_size == good


def test_voting_lines_are_the_lines_through_the_peak_cube(setup):
    sc, mesh, state, scene, ctl = setup
    state.set_layer("lines", visible=True)
    fr = face_frames(mesh.vertices, mesh.faces)
    idx = lines_through_cell(fr.centroids, fr.normals, ctl.analysis.shown_grid()[0], state.peaks[0].cell, mask=fr.valid)
    call = _last(scene, "set_voting_lines")
    np.testing.assert_allclose(call.args[0], fr.centroids[idx])
    assert call.kwargs["length"] == pytest.approx(mesh.diagonal)
    assert _last(scene, "set_layer_style").args[0] == "lines"


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_normals_are_subsampled_on_big_meshes(qapp):
    part = S.uv_sphere((0, 0, 0), 1.0, (120, 200))
    mesh = from_arrays(part.vertices, part.faces)
    assert mesh.n_faces > 20_000
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=True, top=1)
    state.set_layer("normals", visible=True)
    ctl.open_mesh(mesh)
    call = _last(scene, "set_normals")
    assert len(call.args[0]) == jobs.MAX_LINES
    assert call.kwargs["length"] == pytest.approx(state.normals_length * mesh.diagonal)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_async_slider_moves_are_debounced_and_stale_accepts_queued(qtbot):
    sc, mesh = _scene()
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, debounce_ms=60)
    ctl.open_mesh(mesh)
    assert ctl.runner.wait(20000) and state.peaks
    scene.reset_mock()
    for s in (0.2, 0.21, 0.22):  # a drag: three values in a row
        state.cell_size = s
    qtbot.waitUntil(lambda: any(c[0] == "set_volume" for c in scene.method_calls), timeout=10000)
    assert ctl.runner.wait(20000)
    grids = [c.args[1] for c in scene.method_calls if c[0] == "set_volume"]
    assert [g.cell_size for g in grids] == [0.22]  # one re-vote, for the last value
    assert ctl.edits.accept()  # re-votes in the worker ...
    assert ctl.edits.accept()  # ... meanwhile the old peak is stale: queued, not refused
    assert "queued" in state.status and state.error == "" and len(state.accepted) == 1
    assert ctl.runner.wait(20000)
    assert len(state.accepted) == 2 and not ctl.edits.queued
    assert ctl.runner.wait(20000)
    ctl.shutdown()


def test_stale_results_are_dropped(qtbot):
    runner = Runner(synchronous=False)
    got = []

    def slow(x):
        time.sleep(0.15)
        yield x
        return x

    runner.submit("k", slow, 1, on_done=got.append)
    runner.submit("k", slow, 2, on_done=got.append)
    assert runner.wait(5000)
    assert got == [2]


def test_cancel_drops_the_running_job_and_reports_idle(qtbot):
    runner = Runner(synchronous=False)
    got, activity = [], []
    runner.activity.connect(activity.append)

    def steps():
        for i in range(50):
            time.sleep(0.02)
            yield i
        return "done"

    runner.submit("k", steps, label="Working", on_yield=got.append, on_done=got.append)
    qtbot.waitUntil(lambda: len(got) >= 2, timeout=3000)
    runner.cancel()
    assert runner.wait(3000)
    assert "done" not in got and len(got) < 50
    assert activity[0] == "Working" and activity[-1] == ""


@pytest.mark.slow  # the CLI in a subprocess
def test_export_is_byte_identical_to_the_cli(qapp, tmp_path):
    from app.demo import demo_path

    path = str(demo_path())
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=True)
    ctl.show_loaded(jobs.load(path))
    ctl.edits.accept()  # the engine's first sphere
    out = tmp_path / "viewer.obj"
    ctl.files.export(out)
    cli = tmp_path / "cli.obj"
    r = subprocess.run(
        [sys.executable, "-m", "houghcore", "simplify", path, "-o", str(cli), "--spheres", "1"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == cli.read_bytes()
    side_v = json.loads((tmp_path / "viewer.primitives.json").read_text())
    side_c = json.loads((tmp_path / "cli.primitives.json").read_text())
    assert side_v == side_c
    with pytest.raises(ValueError, match="overwrite"):
        ctl.files.export(path)
    assert load_mesh(path).n_faces == 13150  # the input is untouched


def test_switching_the_kind_back_is_a_cache_lookup(setup, monkeypatch):
    """Engine states are cached per (kind, cube size, accepted): no job runs on a switch back."""
    sc, mesh, state, scene, ctl = setup
    rows = state.peaks
    state.kind = "plane"
    assert state.peaks and all(r.kind == "plane" for r in state.peaks)
    calls = []
    monkeypatch.setattr(jobs, "engine_states", lambda *a, **k: calls.append(a))
    state.kind = "sphere"
    assert state.peaks == rows and not calls
    state.kind = "plane"
    assert state.peaks and not calls

"""An accept is never refused nor left waiting behind background work: pressed while the
candidates are recomputed it is queued and applied to the list once shown, and the user's
jobs start before the queued measuring (the error map, trimming) of earlier edits."""

from __future__ import annotations

import time
from pathlib import Path
from unittest.mock import MagicMock

import pytest

from app.controllers.controller import Controller
from app.controllers.workers import BACKGROUND, USER, Runner
from app.model.state import AppState
from app.views.scene.view import SceneView
from houghcore import synthetic as S
from houghcore.io.load import from_arrays, load_mesh

PLATE = Path("/work/shared/models/cad/plate_holes.STL")


def _mesh():
    sc = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2), S.box((1.2, 0, -1.4), (4.5, 2.0, 0.4), 2)
    )
    return from_arrays(sc.vertices, sc.faces)


def _controller(mesh, **kw):
    state, scene = AppState(), MagicMock(spec=SceneView)
    ctl = Controller(state, scene, synchronous=False, **kw)
    ctl.open_mesh(mesh)
    assert ctl.runner.wait(60000) and state.peaks
    return state, ctl


def _shown(ctl) -> bool:
    return ctl.analysis.is_current() and not getattr(ctl.edits, "queued", ())


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_accepts_pressed_while_the_candidates_are_recomputed_are_queued_and_applied(qtbot):
    state, ctl = _controller(_mesh())
    sync_state = AppState()
    sync = Controller(sync_state, MagicMock(spec=SceneView), synchronous=True)
    sync.open_mesh(_mesh())
    for _ in range(2):
        assert sync.edits.accept()
    try:
        assert ctl.edits.accept()  # applied; its candidates are computed in the worker ...
        assert ctl.edits.accept()  # ... meanwhile this one was refused ("being recomputed")
        assert state.error == "" and "queued" in state.status
        qtbot.waitUntil(lambda: _shown(ctl), timeout=20000)
        assert state.error == "" and len(state.accepted) == 2
        assert state.accepted == sync_state.accepted  # the first two the engine takes
    finally:
        ctl.shutdown()
        sync.shutdown()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_queued_accept_that_cannot_apply_says_so(qtbot, monkeypatch):
    from app.controllers import jobs

    state, ctl = _controller(_mesh())
    try:
        monkeypatch.setattr(jobs, "engine_states", lambda *a, **k: 1 / 0)
        assert ctl.edits.accept()  # its candidates fail ...
        assert ctl.edits.accept()  # ... so this one, queued, cannot apply
        qtbot.waitUntil(lambda: not ctl.runner.running("analysis"), timeout=20000)
        assert "1 queued accept/reject not applied" in state.error
        assert not ctl.edits.queued
    finally:
        ctl.shutdown()


def test_the_runner_starts_user_jobs_before_queued_background_work(qtbot):
    runner = Runner(synchronous=False)
    order = []

    def job(name, pause=0.0):
        time.sleep(pause)
        return name

    runner.submit("blocker", job, "blocker", 0.3, on_done=order.append)
    runner.submit("error", job, "error", on_done=order.append, priority=BACKGROUND)
    runner.submit("trim", job, "trim", on_done=order.append)
    runner.submit("analysis", job, "analysis", on_done=order.append, priority=USER)
    assert runner.wait(5000)
    assert order == ["blocker", "analysis", "error", "trim"]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_an_accept_does_not_wait_behind_the_error_map_of_the_last_one(qtbot, monkeypatch):
    """The measuring of an edit (decoding a CAD part's trimmed surfaces: seconds) starts only
    once the edits pause, and an accept pressed while it runs is shown while it still runs
    (a decode held on an event here: before, the accept's job queued behind it)."""
    import threading

    import houghcore.io.decoded as decode
    from app.controllers.workers import side_lane_safe

    real = decode.decoded_model
    measured, entered, release = [], threading.Event(), threading.Event()
    release.set()

    def held(*a, **k):
        measured.append(1)
        entered.set()
        release.wait(30)
        return real(*a, **k)

    monkeypatch.setattr(decode, "decoded_model", held)
    state, ctl = _controller(_mesh())
    try:
        idle = lambda: state.error_report is not None and not ctl.runner.current_labels()  # noqa: E731
        qtbot.waitUntil(idle, timeout=30000)  # the error of the mesh as opened
        measured.clear()
        state.error_report = None
        assert ctl.edits.accept()
        qtbot.waitUntil(lambda: _shown(ctl), timeout=20000)
        qtbot.wait(150)  # the next press comes soon after the list
        assert not measured  # nothing measured between two quick presses
        if side_lane_safe():  # measuring runs beside the user's job: hold it and accept
            entered.clear()
            release.clear()
            qtbot.waitUntil(entered.is_set, timeout=20000)  # the first accept's error map runs
            assert ctl.edits.accept()
            qtbot.waitUntil(lambda: _shown(ctl), timeout=20000)
            assert not release.is_set() and len(state.accepted) == 2  # shown while it is held
            release.set()
        else:  # one lane: the second press comes before the measuring starts
            assert ctl.edits.accept()
            qtbot.waitUntil(lambda: _shown(ctl), timeout=20000)
            assert not measured
        qtbot.waitUntil(idle, timeout=30000)
        assert len(state.accepted) == 2 and state.error_report is not None  # measured for both
    finally:
        release.set()
        ctl.shutdown()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.skipif(not PLATE.is_file(), reason="needs /work/shared/models/cad/plate_holes.STL")
def test_accepts_in_a_row_on_a_cad_part_are_never_refused(qtbot):
    state, ctl = _controller(load_mesh(str(PLATE)))
    try:
        state.kind = "cylinder"
        qtbot.waitUntil(lambda: _shown(ctl) and bool(state.peaks), timeout=60000)
        for _ in range(8):  # how fast is benchmarks/bench_viewer.py's to say, not a timed test's
            assert ctl.edits.accept(), state.error
            qtbot.waitUntil(lambda: _shown(ctl), timeout=30000)
            assert state.error == ""
            qtbot.wait(100)
        assert len(state.accepted) == 8 and all(s.kind == "cylinder" for s in state.accepted)
    finally:
        ctl.shutdown()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_press_of_a_during_a_kind_switch_is_queued_never_ignored(qtbot, mesh_file, make_window):
    w = make_window(mesh_file, synchronous=False, size=None)
    w.controller.analysis.states.clear()  # the other kind is not cached: it is computed
    w.controller.analysis.prefetch_timer.stop()
    w.state.kind = "plane"
    assert w.state.candidate is None and w.controller.runner.running("analysis")
    assert w.actions_["accept"].isEnabled()  # disabled before: the key did nothing, said nothing
    w.actions_["accept"].trigger()
    assert "queued" in w.state.status
    qtbot.waitUntil(lambda: _shown(w.controller), timeout=30000)
    assert [s.kind for s in w.state.accepted] == ["plane"]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_n_on_the_last_candidate_says_so(mesh_file, make_window):
    w = make_window(mesh_file, size=None)
    st, n = w.state, len(w.state.peaks)
    st.peak_index = n - 1
    w.actions_["next_peak"].trigger()
    assert st.peak_index == n - 1 and st.status == f"sphere candidate {n} of {n} is the last"
    st.peak_index = 0
    w.actions_["previous_peak"].trigger()
    assert st.status == f"sphere candidate 1 of {n} is the first"


def test_measuring_jobs_run_beside_the_users_job(qtbot):
    """A stage of the error map or of trimming (seconds on a CAD part, not interruptible)
    runs on the side lane: the accept's candidates never wait for it."""
    from app.controllers.workers import side_lane_safe

    if not side_lane_safe():
        pytest.skip("numba's threading layer is not thread-safe here: one lane only")
    import threading

    runner = Runner(synchronous=False)
    done, started, release = [], threading.Event(), threading.Event()

    def measuring():
        started.set()
        release.wait(20)  # a stage that cannot stop
        return "error"

    try:
        runner.submit("error", measuring, on_done=done.append, lane="side")
        assert started.wait(5)  # the measuring runs
        runner.submit("analysis", lambda: "analysis", on_done=done.append)
        qtbot.waitUntil(lambda: "analysis" in done, timeout=5000)  # on one lane: behind the held stage
        assert done == ["analysis"] and runner.running("error")
    finally:
        release.set()
    assert runner.wait(5000) and done == ["analysis", "error"]

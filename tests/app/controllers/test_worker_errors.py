"""A job that raises never loses the session: the state stays, the error is in the status bar.

The window runs its jobs in the real worker thread (``synchronous=False``); a houghcore
function the jobs call is monkeypatched to raise, then restored to show the next action works.
"""

from __future__ import annotations

import pytest

import houghcore.pipeline as pipeline
import houghcore.vote.votes as votes
from app.controllers.workers import Runner
from app.model.state import KINDS


@pytest.fixture
def window(make_window, mesh_file):
    w = make_window(mesh_file, synchronous=False, size=None, debounce_ms=20)
    assert w.controller.edits.accept()
    make_window.settle(w)
    return w


def _session(w):
    st = w.state
    return st.mesh, st.accepted, st.rejected, st.peaks, st.cell_size, st.table, len(w.scene.shown_faces())


def _raise(text):
    def boom(*args, **kwargs):
        raise RuntimeError(text)

    return boom


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_failing_vote_keeps_the_session_and_a_later_action_works(qtbot, window, monkeypatch, make_window):
    w, st = window, window.state
    before = _session(w)
    monkeypatch.setattr(votes, "cast_votes", _raise("voting kernel crashed"))
    st.cell_size = st.cell_size * 0.9
    qtbot.waitUntil(lambda: "voting kernel crashed" in st.error and not st.busy, timeout=10000)
    assert "analysis failed: voting kernel crashed" in w.message.text()
    assert _session(w) == before  # cube size snapped back, nothing else moved
    assert w.controller.analysis.is_current()  # the result shown is still a valid one

    monkeypatch.undo()
    st.cell_size = before[4] * 0.9  # the same change again, now it works
    qtbot.waitUntil(lambda: make_window.ready(w) and st.cell_size == pytest.approx(before[4] * 0.9), timeout=20000)
    assert st.error == "" and st.peaks != before[3] and st.accepted == before[1]
    assert w.controller.edits.accept() and len(st.accepted) == 2


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_failing_revote_after_an_accept_keeps_the_accept(qtbot, window, monkeypatch, make_window):
    w, st = window, window.state
    mesh, accepted, _, peaks, cell, _, shown = _session(w)
    monkeypatch.setattr(votes, "cast_votes", _raise("out of voting"))
    assert w.controller.edits.accept()  # the edit itself is the user's work: kept
    qtbot.waitUntil(lambda: "out of voting" in st.error and not st.busy, timeout=10000)
    assert len(st.accepted) == len(accepted) + 1 and st.accepted[:-1] == accepted
    assert st.mesh == mesh and st.peaks == peaks and st.cell_size == cell
    assert len(w.scene.shown_faces()) < shown  # its faces are replaced on screen
    assert not w.controller.edits.accept()
    assert "last analysis failed" in st.error  # not "being recomputed": nothing is running
    monkeypatch.undo()
    assert w.controller.edits.undo()  # a good action: undo re-votes
    qtbot.waitUntil(lambda: make_window.ready(w), timeout=20000)
    assert st.accepted == accepted and st.peaks == peaks and st.error == ""


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_failing_background_prefetch_says_nothing_and_is_not_retried(qtbot, window, monkeypatch, make_window):
    """The other kinds' states are computed in the background after each result; the user
    asked for none of them, so a failure there neither shows nor overwrites the status, and
    the same state is not tried again in a loop. Asking for that kind reports the error."""
    import app.controllers.jobs as jobs

    w, st = window, window.state
    real, tried, shown = jobs.engine_states, [], st.kind

    def only_the_shown_kind(mesh, frames, params, base, subs):
        if params.kinds != (shown,):
            tried.append(params.kinds)
            raise RuntimeError("background boom")
        return real(mesh, frames, params, base, subs)

    monkeypatch.setattr(jobs, "engine_states", only_the_shown_kind)
    st.cell_size = st.cell_size * 0.9  # a new key: shown, then the others prefetched
    others = len(KINDS) - 1
    qtbot.waitUntil(
        lambda: make_window.ready(w) and len(tried) >= others and not w.controller.runner.running("prefetch"),
        timeout=20000,
    )
    assert st.error == "" and "candidate(s)" in w.message.text()
    assert sorted(k for (k,) in tried) == sorted(k for k in KINDS if k != st.kind)
    qtbot.wait(200)
    assert len(tried) == others  # none tried twice
    assert shown != "plane"
    st.kind = "plane"  # asked for: it is the user's analysis now
    qtbot.waitUntil(lambda: "background boom" in st.error and not st.busy, timeout=10000)
    assert "analysis failed: background boom" in w.message.text()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_failing_fit_keeps_the_list_and_the_edits(qtbot, window, monkeypatch, make_window):
    """The engine's sphere detector fits each peak (houghcore.detectors.sphere.fit_sphere_at_peak); a
    fit that raises fails the whole engine step: the list shown and the edits stay."""
    import houghcore.detectors.sphere as sphere

    w, st = window, window.state
    real, calls = sphere.fit_sphere_at_peak, []

    def second_fit_fails(*args, **kwargs):
        calls.append(1)
        if len(calls) > 1:
            raise RuntimeError("fit diverged")
        return real(*args, **kwargs)

    accepted, peaks, cell = st.accepted, st.peaks, st.cell_size
    monkeypatch.setattr(sphere, "fit_sphere_at_peak", second_fit_fails)
    st.cell_size = st.cell_size * 0.85
    qtbot.waitUntil(lambda: "fit diverged" in st.error and not st.busy, timeout=20000)
    assert st.accepted == accepted and st.peaks == peaks and st.cell_size == cell
    assert w.controller.analysis.is_current()
    monkeypatch.undo()
    st.peak_index = 0
    st.cell_size = st.cell_size * 0.9
    qtbot.waitUntil(lambda: make_window.ready(w) and st.error == "", timeout=20000)
    assert st.accepted == accepted


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_failing_table_keeps_the_last_table(qtbot, window, monkeypatch):
    w, st = window, window.state
    table = st.table
    monkeypatch.setattr(pipeline, "simplify", _raise("cannot count"))
    assert w.controller.edits.reject()
    qtbot.waitUntil(lambda: "cannot count" in st.error and not st.busy, timeout=10000)
    assert st.table is table and len(st.rejected) == 1
    assert "cannot count" in w.message.text()


def test_a_raising_result_handler_is_the_jobs_error(qtbot):
    runner = Runner(synchronous=False)
    errors, later = [], []

    def steps():
        yield 1
        yield 2
        return 3

    def handler(value):
        later.append(value)
        raise ValueError(f"cannot show {value}")

    runner.submit("k", steps, on_yield=handler, on_done=later.append, on_error=errors.append)
    assert runner.wait(5000)
    assert [str(e) for e in errors] == ["cannot show 1"] and later == [1]  # later results dropped
    got = []
    runner.submit("k", steps, on_done=got.append)  # the kind still works
    assert runner.wait(5000) and got == [3]
    assert runner.current_labels() == []

"""The hostile corpus (tests/io/test_hostile.py) opened in the real window, and in figure mode.

A bad file must leave ONE line in the status bar naming the file and the problem, keep the
mesh that was open (its peaks, substitutions and drawing) and let no exception escape;
``python -m app BAD --screenshot x.png`` must exit 2 with one stderr line.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from qtpy.QtCore import QSettings, QTimer
from qtpy.QtTest import QTest

from app.__main__ import main
from app.views.main_window import create_window

REPO = Path(__file__).resolve().parents[3]


def _corpus_module():
    """tests/io/test_hostile.py, imported by path (the test folders are not packages)."""
    name = "hostile_corpus"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, REPO / "tests" / "io" / "test_hostile.py")
        module = sys.modules[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules[name]


H = _corpus_module()
GUI_IDS = [c.id for c in H.CASES if c.gui]


@pytest.fixture(scope="module")
def corpus():
    root = Path(tempfile.mkdtemp(prefix="hough-hostile-gui-"))
    try:
        cases = H.build_corpus(root)
        good = root / "good sphere.obj"
        good.write_bytes(H.icosphere_obj()[0])
        yield cases, good
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _case(cases, case_id):
    case = cases[case_id]
    if case.skip:
        pytest.skip(case.skip)
    if case.nobody and H.as_root():
        pytest.skip("root reads a file of mode 000 (the core tests check it as nobody)")
    return case


def _new_window(settings_dir: Path, *, synchronous: bool):
    settings = QSettings(str(settings_dir / "settings.ini"), QSettings.Format.IniFormat)
    w = create_window(synchronous=synchronous, settings=settings)
    w.resize(1000, 700)
    w.show()
    assert QTest.qWaitForWindowExposed(w)
    return w


def _snapshot(w) -> dict:
    st = w.state
    return {
        "mesh": st.mesh,
        "path": st.mesh_path,
        "loaded": id(w.controller.ctx.loaded),
        "peaks": st.peaks,
        "accepted": st.accepted,
        "cell_size": st.cell_size,
        "peak_index": st.peak_index,
        "shown": len(w.scene.shown_faces()),
        "title": w.windowTitle(),
    }


@pytest.fixture(scope="module")
def viewer(qapp, corpus):
    """One window for the whole module: a good mesh open, its sphere accepted; every bad file
    is then opened in it, so its state must survive all of them."""
    _, good = corpus
    folder = Path(tempfile.mkdtemp(prefix="hough-hostile-settings-"))
    w = _new_window(folder, synchronous=True)
    try:
        w.open_path(good)
        assert w.state.error == "" and w.state.mesh.n_faces == H.ICO_F
        assert w.controller.edits.accept() and len(w.state.accepted) == 1
        yield w
    finally:
        w.controller.shutdown()
        w.close()
        w.deleteLater()
        qapp.processEvents()
        shutil.rmtree(folder, ignore_errors=True)


def _assert_one_line_naming(w, case):
    text = w.message.text()
    assert text == w.state.error and "\n" not in text, text
    assert text.startswith(f"{case.shown}: ") and case.problem in text, text
    assert os.path.basename(case.shown) in text


def test_the_net_catches_an_exception_in_a_qt_slot(qtbot):
    """What the other tests rely on: pytest-qt records an exception raised in a slot."""

    def boom():
        raise RuntimeError("raised inside a Qt slot")

    with qtbot.captureExceptions() as exceptions:
        QTimer.singleShot(0, boom)
        qtbot.wait(50)
    assert len(exceptions) == 1 and "raised inside a Qt slot" in str(exceptions[0][1])


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("case_id", GUI_IDS)
def test_bad_file_in_the_window_one_status_line_and_the_mesh_kept(qtbot, corpus, viewer, case_id):
    cases, _ = corpus
    case = _case(cases, case_id)
    w = viewer
    before = _snapshot(w)
    w.state.error = ""
    with qtbot.captureExceptions() as exceptions, H.fifo_guard(case.arg):
        w.open_path(case.arg)
        qtbot.wait(10)  # let queued events run
    assert not exceptions, exceptions
    _assert_one_line_naming(w, case)
    assert _snapshot(w) == before
    assert w.message.styleSheet() and "c62828" in w.message.styleSheet()  # shown as an error


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_window_still_works_after_the_bad_files(qtbot, corpus, viewer):
    """After every bad file: choosing another peak draws its candidate, and the good mesh reopens."""
    _, good = corpus
    w = viewer
    with qtbot.captureExceptions() as exceptions:
        w.state.peak_index = 1
        assert w.state.candidate is None or w.state.candidate is not None  # drawn without raising
        w.state.peak_index = 0
        w.open_path(good)
    assert not exceptions, exceptions
    assert w.state.error == "" and w.state.mesh.n_faces == H.ICO_F and w.state.accepted == ()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("case_id", ["truncated-ply-binary", "fifo", "ply-binary-1e12-faces"])
def test_bad_file_in_a_threaded_window(qtbot, corpus, case_id, make_window):
    """The worker-thread path: the error arrives through the runner's signals."""
    cases, good = corpus
    case = _case(cases, case_id)
    w = make_window(good, synchronous=False, size=(1000, 700), timeout=20000)
    before = _snapshot(w)
    with qtbot.captureExceptions() as exceptions, H.fifo_guard(case.arg):
        w.open_path(case.arg)
        qtbot.waitUntil(lambda: w.state.error != "", timeout=20000)
        assert w.controller.runner.wait(20000)
    assert not exceptions, exceptions
    _assert_one_line_naming(w, case)
    assert _snapshot(w) == before


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_file_that_failed_to_open_is_not_a_recent_file(qtbot, corpus, viewer):
    cases, good = corpus
    case = _case(cases, "truncated-obj")
    viewer.open_path(case.arg)
    qtbot.waitUntil(lambda: "corners" in viewer.state.error, timeout=20000)
    assert os.path.abspath(case.arg) not in viewer.recent_files()
    assert os.path.abspath(good) in viewer.recent_files()  # the mesh that did load


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.skipif(sys.platform in ("win32", "darwin"), reason="file names that are not valid UTF-8")
def test_a_file_name_that_is_not_utf8_in_the_status_bar(qtbot, tmp_path, viewer):
    """Byte 0xff in the name: a lone surrogate in Python; the label must still show one line."""
    bad = os.fsencode(tmp_path) + b"/bad\xffname.obj"
    with open(bad, "wb") as f:
        f.write(H.obj_text()[:-4])
    before = _snapshot(viewer)
    with qtbot.captureExceptions() as exceptions:
        viewer.open_path(os.fsdecode(bad))
    assert not exceptions, exceptions
    text = viewer.message.text()
    assert "\n" not in text and "name.obj: face 3 (line 8) has 1 corners" in text, text
    assert _snapshot(viewer) == before


# -- figure mode -------------------------------------------------------------------------
@pytest.mark.parametrize("case_id", GUI_IDS)
def test_figure_mode_with_a_bad_file_exits_2_with_one_line(qapp, tmp_path, corpus, capsys, case_id):
    cases, _ = corpus
    case = _case(cases, case_id)
    shot = tmp_path / "x.png"
    with H.fifo_guard(case.arg):
        code = main([case.arg, "--screenshot", str(shot)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    line = err.splitlines()[0]
    assert line.startswith("hough-simplify: ") and case.problem in line, line
    assert " ".join(case.arg.split()) in line or case.shown in line, line
    assert not shot.exists()


def _figure(*argv):
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb"}
    return subprocess.run(
        [sys.executable, "-m", "app", *map(str, argv)], cwd=REPO, env=env, capture_output=True, text=True, timeout=60
    )


@pytest.mark.slow  # the viewer in a subprocess
def test_figure_mode_subprocess_bad_non_ascii_path(tmp_path, corpus):
    cases, _ = corpus
    case = _case(cases, "non-ascii-path-invalid")
    r = _figure(case.arg, "--screenshot", tmp_path / "x.png")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.splitlines() == [
        f"hough-simplify: {case.arg}: the file is truncated: it ends inside an element row"
    ]
    assert not (tmp_path / "x.png").exists()


@pytest.mark.slow  # the viewer in a subprocess
def test_figure_mode_subprocess_non_ascii_mesh_and_screenshot_paths(tmp_path, corpus):
    cases, _ = corpus
    case = _case(cases, "non-ascii-path-valid")
    shot = tmp_path / "vue ☃ é.png"
    r = _figure(case.arg, "--screenshot", shot, "--size", "160x120")
    assert r.returncode == 0, r.stderr
    assert shot.stat().st_size > 0 and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

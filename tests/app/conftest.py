"""GUI test setup: Qt on a virtual X server (Xvfb), Mesa llvmpipe for OpenGL.

pyvistaqt's QtInteractor is a QOpenGLWidget, so it needs a Qt platform with OpenGL:
``QT_QPA_PLATFORM=offscreen`` does NOT work for it; ``xcb`` on Xvfb does
(shared/docs/HEADLESS.md). Xvfb comes from ``scripts/apt-deps.sh`` (apt: xvfb, plus
libxcb-icccm4 libxcb-keysyms1 on this image).

- pytest-xvfb, if installed, starts Xvfb itself; otherwise this file starts one with
  ``-displayfd`` (a free display number) at 1280x1024x24 and stops it at the end.
- ``TESTS_USE_CURRENT_DISPLAY=1`` uses the current ``DISPLAY`` instead (to watch the windows).
- Before any QApplication exists, a subprocess checks that Qt's xcb plugin loads: when it
  cannot, Qt would abort the whole pytest process, so the tests in this folder are skipped
  with the reason instead (or fail, with ``HOUGH_REQUIRE_GUI=1``, for CI).
- Never ``PYVISTA_OFF_SCREEN=true`` here: the QtInteractor would then have no interactor.
  Plain ``pyvista.Plotter`` objects get ``off_screen=True`` explicitly.
- The user's own settings and data are never touched: ``XDG_CONFIG_HOME`` and
  ``XDG_DATA_HOME`` point into a temporary folder for the whole run (subprocesses inherit
  them), and ``QSettings.setPath`` sends every default ``QSettings`` there too, so a window
  made without ``settings=`` (or a viewer subprocess) writes its recent files and folders
  there, and an autosave goes to a temporary AppDataLocation.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

# Must be in place before pytest-qt's qapp fixture creates the QApplication.
os.environ["QT_QPA_PLATFORM"] = "xcb"  # override a CI-wide 'offscreen'
os.environ.setdefault("PYTEST_QT_API", "pyside6")
os.environ.setdefault("QT_API", "pyside6")  # qtpy, used by pyvistaqt

HERE = Path(__file__).resolve().parent
#: Where this run's QSettings and application data go (never the user's own).
SETTINGS_HOME = Path(tempfile.mkdtemp(prefix="hough-tests-settings-"))
os.environ["XDG_CONFIG_HOME"] = str(SETTINGS_HOME / "config")
os.environ["XDG_DATA_HOME"] = str(SETTINGS_HOME / "data")
_PROBE = "from PySide6.QtWidgets import QApplication; print(QApplication([]).platformName())"
_xvfb: subprocess.Popen | None = None
_skip_reason: str | None = None


def _start_xvfb() -> str:
    """Start Xvfb on a free display; return its name (":N") or raise RuntimeError."""
    global _xvfb
    exe = shutil.which("Xvfb")
    if exe is None:
        raise RuntimeError("Xvfb not found (run scripts/apt-deps.sh as root: apt xvfb)")
    r, w = os.pipe()
    _xvfb = subprocess.Popen(
        [exe, "-displayfd", str(w), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:  # Xvfb writes the number once it is ready
        ready, _, _ = select.select([f], [], [], 15.0)
        number = f.readline().strip() if ready else ""
    if not number:
        _stop_xvfb()
        raise RuntimeError("Xvfb did not start (no display number within 15 s)")
    return f":{number}"


def _stop_xvfb() -> None:
    global _xvfb
    if _xvfb is not None:
        _xvfb.terminate()
        try:
            _xvfb.wait(timeout=5)
        except subprocess.TimeoutExpired:
            _xvfb.kill()
            _xvfb.wait()
        _xvfb = None


def _probe_qt() -> str | None:
    """None if a QApplication starts on xcb in a subprocess, else why not."""
    try:
        out = subprocess.run(
            [sys.executable, "-c", _PROBE],
            capture_output=True,
            text=True,
            timeout=60,
            env={**os.environ, "QT_DEBUG_PLUGINS": "0"},
        )
    except subprocess.TimeoutExpired:
        return "Qt xcb probe timed out"
    if out.returncode == 0 and out.stdout.strip() == "xcb":
        return None
    tail = " | ".join((out.stderr or out.stdout).strip().splitlines()[-3:])
    return f"Qt cannot start on xcb ({tail}); run scripts/apt-deps.sh as root"


@pytest.hookimpl(trylast=True)  # after pytest-xvfb's own pytest_configure
def pytest_configure(config):
    global _skip_reason
    plugin = config.pluginmanager.get_plugin("xvfb")
    started = plugin is not None and getattr(plugin, "xvfb_instance", None) is not None
    own = os.environ.get("DISPLAY") and os.environ.get("TESTS_USE_CURRENT_DISPLAY") == "1"
    try:
        if not (started or own):
            os.environ["DISPLAY"] = _start_xvfb()
        _skip_reason = _probe_qt()
    except RuntimeError as exc:
        _skip_reason = str(exc)
    if _skip_reason and os.environ.get("HOUGH_REQUIRE_GUI") == "1":
        raise pytest.UsageError(_skip_reason)


def pytest_unconfigure(config):
    _stop_xvfb()
    shutil.rmtree(SETTINGS_HOME, ignore_errors=True)


def _settings_paths() -> None:
    """Default QSettings (organisation and application names, no file) in SETTINGS_HOME."""
    from qtpy.QtCore import QSettings

    for fmt in (QSettings.Format.NativeFormat, QSettings.Format.IniFormat):
        for scope in (QSettings.Scope.UserScope, QSettings.Scope.SystemScope):
            QSettings.setPath(fmt, scope, str(SETTINGS_HOME / "config"))


@pytest.fixture(scope="session", autouse=True)
def _own_settings():
    """Every test of this folder: default QSettings in this run's temporary folder."""
    _settings_paths()


def pytest_collection_modifyitems(config, items):
    if _skip_reason is None:
        return
    mark = pytest.mark.skip(reason=_skip_reason)
    for item in items:
        if HERE in Path(item.path).resolve().parents:
            item.add_marker(mark)


@pytest.fixture
def mesh_file(tmp_path):
    """Two spheres of different sizes beside a box, as an OBJ (the GUI tests' standard mesh)."""
    from houghcore import synthetic as S
    from houghcore.io.export import write_obj

    sc = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2), S.box((1.2, 0, -1.4), (4.5, 2.0, 0.4), 2)
    )
    path = tmp_path / "two_spheres.obj"
    write_obj(path, sc.vertices, sc.faces, number_format="%.9g")
    return path


@pytest.fixture(autouse=True)
def _collect_on_the_gui_thread():
    """After each test, free its cyclic garbage (windows, timers, views) here, on the GUI
    thread: left for the collector, it may run in a worker thread that allocates, where
    freeing a Qt object aborts the process (app/gc_guard.py does this for the viewer)."""
    yield
    import gc

    gc.collect()


def window_ready(w) -> bool:
    """True when ``w`` has nothing under way: the candidates of the shown key are listed and
    fitted, no job runs and none is about to (the other kinds' prefetch waits for the user to
    be idle: a worker-thread window's "settled")."""
    st, ctl = w.state, w.controller
    return (
        not st.busy
        and not ctl.analysis.prefetch_timer.isActive()
        and bool(st.peaks)
        and ctl.analysis.is_current()
        and all(r.status != "pending" for r in st.peaks)
    )


class WindowMaker:
    """The GUI tests' one set-up of a main window (the ``make_window`` fixture).

    ``make_window(mesh=None, *, synchronous=True, size=(1100, 750), settings_dir=None, **kw)``
    makes a window with ``create_window(synchronous=..., settings=<an INI file of its own>,
    **kw)``, sizes it (``size=None`` leaves Qt's), shows it and waits until it is exposed,
    then opens ``mesh`` if given; a worker-thread window (``synchronous=False``) is then
    waited on until :func:`window_ready`. ``settings_dir`` (default the test's ``tmp_path``)
    holds its ``settings.ini``: two windows of one test share their settings unless told
    otherwise. Every worker-thread window is shut down at the end of the test.
    """

    def __init__(self, qtbot, tmp_path):
        self.qtbot, self.tmp_path = qtbot, tmp_path
        self.made: list = []

    ready = staticmethod(window_ready)

    def __call__(self, mesh=None, *, synchronous=True, size=(1100, 750), settings_dir=None, timeout=30000, **kw):
        from qtpy.QtCore import QSettings

        from app.views.main_window import create_window

        folder = Path(settings_dir if settings_dir is not None else self.tmp_path)
        folder.mkdir(parents=True, exist_ok=True)
        settings = QSettings(str(folder / "settings.ini"), QSettings.Format.IniFormat)
        w = create_window(synchronous=synchronous, settings=settings, **kw)
        self.qtbot.addWidget(w)
        self.made.append(w)
        if size is not None:
            w.resize(*size)
        w.show()
        self.qtbot.waitExposed(w)
        if mesh is not None:
            w.open_path(mesh)
            if not synchronous:
                self.settle(w, timeout=timeout)
        return w

    def settle(self, w, *, timeout=30000) -> None:
        """Wait until ``w`` is :func:`window_ready` (at once for a synchronous window)."""
        self.qtbot.waitUntil(lambda: window_ready(w), timeout=timeout)

    def close_all(self) -> None:
        for w in self.made:
            w.controller.shutdown()


@pytest.fixture
def make_window(qtbot, tmp_path):
    """Make shown main windows, each with its own settings file (see :class:`WindowMaker`)."""
    maker = WindowMaker(qtbot, tmp_path)
    yield maker
    maker.close_all()

"""The viewer runs the one engine: its first candidate accepted is the CLI's first primitive,
and accepting the first candidate again and again is ``engine.run``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from houghcore import synthetic as S
from houghcore.io.export import write_obj

REPO = Path(__file__).resolve().parents[3]
PRIMITIVE_LINES = ("#sphere", "#cylinder", "#plane")
CAPS = {"sphere": "--spheres", "cylinder": "--cylinders", "plane": "--planes"}


def _mesh(kind: str):
    if kind == "sphere":
        return S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2))
    if kind == "cylinder":
        return S.combine(*S.closed_cylinder((0, 0, 0), 0.5, 2.0), S.icosphere((2.0, 0, 0), 0.5, 2))
    return S.combine(S.box((0, 0, 0), (2.0, 1.5, 1.0), 3), S.plane_sheet((0, 0, 2.0), (2.0, 2.0), (6, 6)))


def _write(kind: str, tmp_path) -> Path:
    sc = _mesh(kind)
    path = tmp_path / f"{kind}.obj"
    write_obj(path, sc.vertices, sc.faces)
    return path


def _run(*args, timeout=300):
    env = {**os.environ, "QT_QPA_PLATFORM": "xcb"}  # the test display (conftest starts Xvfb)
    return subprocess.run(
        [sys.executable, *map(str, args)], cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout
    )


def _primitive_lines(path) -> list[str]:
    return [ln for ln in Path(path).read_text().splitlines() if ln.startswith(PRIMITIVE_LINES)]


@pytest.mark.slow  # the viewer and the CLI in subprocesses
@pytest.mark.parametrize("kind", ["sphere", "cylinder", "plane"])
def test_viewer_accept_first_equals_cli_first(kind, tmp_path):
    mesh = _write(kind, tmp_path)
    a, b = tmp_path / "A.obj", tmp_path / "B.obj"
    r = _run("-m", "app", mesh, "--kind", kind, "--peak", "1", "--accept", "--export", a)
    assert r.returncode == 0, r.stderr
    r = _run("-m", "houghcore", "simplify", mesh, "--kinds", kind, CAPS[kind], "1", "-o", b)
    assert r.returncode == 0, r.stderr
    la, lb = _primitive_lines(a), _primitive_lines(b)
    assert lb and any(ln.startswith("#" + kind) for ln in lb)  # the mesh has that kind
    assert la == lb


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@pytest.mark.parametrize("kind", ["sphere", "plane"])
def test_accepting_the_first_candidate_again_and_again_is_engine_run(kind, qapp):
    from app.views.main_window import create_window
    from houghcore.detectors.engine import run
    from houghcore.io.load import Mesh

    sc = _mesh(kind)
    mesh = Mesh(sc.vertices, sc.faces)
    w = create_window(synchronous=True, autosave=False)
    try:
        ctl, st = w.controller, w.state
        ctl.open_mesh(mesh)
        st.kind = kind
        while st.peaks:
            assert ctl.edits.accept()
        expected = run(mesh, ctl.analysis.engine_params(kind)).primitives
        got = ctl.files.accepted_primitives()
        assert len(got) == len(expected) > 0
        for p, q in zip(got, expected):
            assert p.kind == q.kind and list(p.faces) == list(q.faces)
            assert p.as_dict() == q.as_dict()
        assert ctl.analysis.engine_state().primitives == tuple(got)
        while st.can_undo:  # undo walks back the engine's states
            ctl.edits.undo()
        assert not st.accepted and ctl.analysis.engine_state().taken == ()
    finally:
        w.close()
        w.deleteLater()


@pytest.mark.slow  # the viewer and the CLI in subprocesses
def test_the_viewer_takes_the_budget_and_the_objective_of_the_cli(tmp_path):
    """``--max-error`` and ``--objective`` reach the viewer's engine: its first fillet of a
    milled plate is the CLI's at the same budget and objective, and its sidecar records both."""
    import json

    parts, _ = S.pocket_grid((2, 2))
    sc = S.weld(S.combine(*parts))
    mesh = tmp_path / "pockets.obj"
    write_obj(mesh, sc.vertices, sc.faces)
    a, b = tmp_path / "A.obj", tmp_path / "B.obj"
    opts = ("--max-error", "0.001", "--objective", "coverage")
    r = _run("-m", "app", mesh, "--kind", "cylinder", *opts, "--peak", "1", "--accept", "--export", a)
    assert r.returncode == 0, r.stderr
    r = _run("-m", "houghcore", "simplify", mesh, "--kinds", "cylinder", "--cylinders", "1", *opts, "-o", b)
    assert r.returncode == 0, r.stderr
    la, lb = _primitive_lines(a), _primitive_lines(b)
    assert len(lb) == 1 and lb[0].startswith("#cylinder") and la == lb
    params = json.loads(a.with_suffix(".primitives.json").read_text())["parameters"]
    assert params["objective"] == "coverage" and params["max_error"] == 0.001
    r = _run("-m", "app", mesh, "--objective", "area", "--export", a)
    assert r.returncode == 2 and "--objective" in r.stderr

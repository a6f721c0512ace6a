"""Workspace files: a save/load round trip restores the same result and view."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from app.controllers.jobs import file_sha256
from app.model import workspace as wsio
from houghcore import synthetic as S
from houghcore.io.export import write_obj


@pytest.fixture
def mesh_file(tmp_path):
    sc = S.combine(
        S.icosphere((0, 0, 0), 1.0, 3), S.icosphere((2.6, 0, 0), 0.6, 2), S.box((1.2, 0, -1.4), (4.5, 2.0, 0.4), 2)
    )
    path = tmp_path / "models" / "two_spheres.obj"
    path.parent.mkdir()
    write_obj(path, sc.vertices, sc.faces, number_format="%.9g")
    return path


def _edited(make_window, mesh_file):
    w = make_window(mesh_file)
    st, ctl = w.state, w.controller
    st.cell_size = st.cell_size * 0.8
    assert ctl.edits.accept() and ctl.edits.reject()
    st.peak_index = 1
    st.set_layer("volume", visible=False)
    st.volume_threshold = 0.5
    ctl.display.camera_preset("+x")
    w.scene.plotter.camera.azimuth += 20
    return w


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_round_trip_restores_result_and_view(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    path = tmp_path / "session.json"
    a.controller.files.save_workspace(path)
    doc = json.loads(path.read_text())
    assert doc["mesh"]["sha256"] == file_sha256(mesh_file)
    assert doc["parameters"]["cell_size"] == a.state.cell_size
    assert len(doc["accepted"]) == 1 and len(doc["rejected"]) == 1
    assert set(doc["accepted"][0]) >= {"kind", "record", "faces", "cell"}

    b = make_window(path)
    sa, sb = a.state, b.state
    assert sb.error == ""
    assert sb.cell_size == sa.cell_size and sb.grid_shape == sa.grid_shape
    assert sb.accepted == sa.accepted and sb.rejected == sa.rejected
    # the engine lists only candidates that pay: after one accepted and one rejected there may
    # be fewer than two rows, and the restored current row is clamped to the list
    assert sb.peaks == sa.peaks and sb.peak_index == min(1, max(len(sb.peaks) - 1, 0))
    assert (sb.candidate is None) == (sa.candidate is None)
    if sa.candidate is not None:
        np.testing.assert_array_equal(sb.candidate.faces, sa.candidate.faces)
    assert sb.table == sa.table
    assert sb.layers == sa.layers and sb.volume_threshold == 0.5
    ca, cb = a.scene.camera_state(), b.scene.camera_state()
    for key in ("position", "focal_point", "view_up"):
        np.testing.assert_allclose(cb[key], ca[key], atol=1e-9)
    np.testing.assert_array_equal(b.scene.shown_faces(), a.scene.shown_faces())
    assert b.recent_files()[0] == str(path)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_sha256_mismatch_is_reported(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    path = tmp_path / "session.json"
    a.controller.files.save_workspace(path)
    with open(mesh_file, "a") as f:
        f.write("# edited later\n")
    b = make_window(path)
    assert "sha256 mismatch" in b.state.error
    assert b.state.accepted == a.state.accepted  # faces still fit: loaded anyway


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_mesh_found_relative_to_a_moved_workspace(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    a.controller.files.save_workspace(tmp_path / "session.json")
    moved = tmp_path / "moved"
    shutil.copytree(mesh_file.parent, moved / "models")
    shutil.copy(tmp_path / "session.json", moved / "session.json")
    mesh_file.unlink()
    ws = wsio.load(moved / "session.json")
    assert ws.mesh_path == str(moved / "models" / "two_spheres.obj")


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_bad_workspaces_are_refused_and_keep_the_state(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    good = tmp_path / "session.json"
    a.controller.files.save_workspace(good)
    doc = json.loads(good.read_text())
    doc["accepted"][0]["faces"].append(10**6)
    bad_faces = tmp_path / "bad_faces.json"
    bad_faces.write_text(json.dumps(doc))
    broken = tmp_path / "broken.json"
    broken.write_text("{ not json")
    before = a.state.accepted
    a.open_path(broken)
    assert "not valid JSON" in a.state.error
    a.open_path(bad_faces)
    assert "refers to face 1000000" in a.state.error
    assert a.state.accepted == before
    with pytest.raises(wsio.WorkspaceError, match="not a hough-simplify-workspace"):
        wsio.from_dict({"format": "other"})


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_the_workspace_reopens_on_the_kind_it_was_saved_on(tmp_path, mesh_file, make_window):
    """Not only in figure mode: the interactive viewer lists the saved kind's candidates."""
    a = make_window(mesh_file)
    a.state.kind = "plane"
    assert a.state.peaks and all(r.kind == "plane" for r in a.state.peaks)
    path = tmp_path / "planes.json"
    a.controller.files.save_workspace(path)
    b = make_window(path)
    assert b.state.error == "" and b.state.kind == "plane"
    assert b.state.peaks == a.state.peaks


def test_a_version_1_workspace_still_loads(tmp_path):
    """A workspace written before substitutions kept their kind's OBJ record (version 1: a
    sphere as centre and radius, with no kind in the oldest records; a cylinder or plane as
    parameters; a cone or torus as its OBJ line) loads to the same primitives, provenance and
    list texts, and saves again in the current form that reads back equal."""
    from pathlib import Path

    from app.views.substitutions_panel import describe

    ws = wsio.load(Path(__file__).parent / "data" / "workspace_v1.json")
    assert [s.kind for s in ws.accepted] == ["sphere", "cylinder", "plane", "cone", "torus"]
    sph, cyl, pla, con, tor = ws.accepted
    assert sph.record == "#sphere 0 0 1 0.5" and (sph.cell, sph.cell_size, sph.votes) == ((4, 5, 6), 0.125, 40.0)
    assert sph.faces == (1, 2, 3) and sph.primitive.info == {"rms": 0.001}
    assert cyl.primitive.obj_line("%.6g") == "#cylinder 0 0 0 0 0 1 0.75 -0.5 1.5" and cyl.faces == (7, 8)
    assert np.allclose(pla.primitive.outline, [[0, 0, 0.3], [1, 0, 0.3], [0, 1, 0.3]])
    assert pla.primitive.info == {"seed_faces": 3}  # the old "faces" key dropped from the provenance
    assert con.primitive.obj_line("%.6g") == "#cone 0 0 0 0 0 1 0.523599 0.5 2" and con.faces == (12, 13)
    assert tor.primitive.obj_line("%.6g") == "#torus 1 2 3 0 0 1 2 0.5" and tor.faces == (14,)
    (rej,) = ws.rejected
    assert rej.faces == () and describe(rej, rejected=True) == "peak at (1, 0, 0), 20 votes — peak (1, 1, 1) at s=0.125"
    # what the substitutions list shows of them (a cone and a torus in their own words)
    assert [describe(s) for s in ws.accepted] == [
        "sphere r=0.5 at (0, 0, 1), 3 faces — peak (4, 5, 6) at s=0.125",
        "cylinder r=0.75 h=2 axis (0.00, 0.00, 1.00) at (0, 0, 0.5), 2 faces",
        "plane n=(0.00, 0.00, 1.00) d=0.3 at (0.3333, 0.3333, 0.3), 3 faces",
        "cone half-angle 30° axis (0.00, 0.00, 1.00) at (0, 0, 1.25), 2 faces",
        "torus R=2 r=0.5 at (1, 2, 3), 1 faces",
    ]
    path = tmp_path / "again.json"
    wsio.save(path, ws)
    saved = json.loads(path.read_text())
    assert saved["version"] == wsio.VERSION and all("record" in s and "params" not in s for s in saved["accepted"])
    back = wsio.load(path)
    assert back.accepted == ws.accepted and back.rejected == ws.rejected
    assert [s.primitive.info for s in back.accepted] == [s.primitive.info for s in ws.accepted]

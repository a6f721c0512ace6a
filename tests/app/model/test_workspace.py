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
    assert ctl.accept() and ctl.reject()
    st.peak_index = 1
    st.set_layer("volume", visible=False)
    st.volume_threshold = 0.5
    ctl.camera_preset("+x")
    w.scene.plotter.camera.azimuth += 20
    return w


def test_round_trip_restores_result_and_view(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    path = tmp_path / "session.json"
    a.controller.save_workspace(path)
    doc = json.loads(path.read_text())
    assert doc["mesh"]["sha256"] == file_sha256(mesh_file)
    assert doc["parameters"]["cell_size"] == a.state.cell_size
    assert len(doc["accepted"]) == 1 and len(doc["rejected"]) == 1
    assert set(doc["accepted"][0]) >= {"center", "radius", "faces", "cell"}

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


def test_sha256_mismatch_is_reported(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    path = tmp_path / "session.json"
    a.controller.save_workspace(path)
    with open(mesh_file, "a") as f:
        f.write("# edited later\n")
    b = make_window(path)
    assert "sha256 mismatch" in b.state.error
    assert b.state.accepted == a.state.accepted  # faces still fit: loaded anyway


def test_mesh_found_relative_to_a_moved_workspace(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    a.controller.save_workspace(tmp_path / "session.json")
    moved = tmp_path / "moved"
    shutil.copytree(mesh_file.parent, moved / "models")
    shutil.copy(tmp_path / "session.json", moved / "session.json")
    mesh_file.unlink()
    ws = wsio.load(moved / "session.json")
    assert ws.mesh_path == str(moved / "models" / "two_spheres.obj")


def test_bad_workspaces_are_refused_and_keep_the_state(tmp_path, mesh_file, make_window):
    a = _edited(make_window, mesh_file)
    good = tmp_path / "session.json"
    a.controller.save_workspace(good)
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


def test_the_workspace_reopens_on_the_kind_it_was_saved_on(tmp_path, mesh_file, make_window):
    """Not only in figure mode: the interactive viewer lists the saved kind's candidates."""
    a = make_window(mesh_file)
    a.state.kind = "plane"
    assert a.state.peaks and all(r.kind == "plane" for r in a.state.peaks)
    path = tmp_path / "planes.json"
    a.controller.save_workspace(path)
    b = make_window(path)
    assert b.state.error == "" and b.state.kind == "plane"
    assert b.state.peaks == a.state.peaks

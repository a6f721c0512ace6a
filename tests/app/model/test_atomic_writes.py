"""Every file the viewer writes is written atomically and never replaces the input mesh.

A symlink named like an output but pointing at the input mesh stands for the user choosing
the mesh itself as the target.
"""

from __future__ import annotations

import pytest

from houghcore import synthetic as S
from houghcore.io.export import write_obj


@pytest.fixture
def window(make_window, tmp_path):
    sc = S.combine(S.icosphere((0, 0, 0), 1.0, 3), S.box((1.6, 0, -1.4), (3.5, 2.0, 0.4), 2))
    mesh = tmp_path / "model.obj"
    write_obj(mesh, sc.vertices, sc.faces, number_format="%.9g")
    w = make_window(mesh, size=None)
    assert w.state.candidate is not None
    return w, mesh, mesh.read_bytes()


def _link(tmp_path, name, target):
    link = tmp_path / name
    link.symlink_to(target)
    return link


def test_the_criterion_plot_is_written_atomically(window, tmp_path, monkeypatch):
    w, mesh, data = window
    out = tmp_path / "plot.png"
    w.plot.save(out, protect=[mesh])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    good = out.read_bytes()

    def half_written(path, **kw):
        with open(path, "wb") as f:
            f.write(b"\x89PNG partial")
        raise OSError("disk full")

    monkeypatch.setattr(w.plot.figure, "savefig", half_written)
    with pytest.raises(OSError, match="disk full"):
        w.plot.save(out)
    assert out.read_bytes() == good  # the old plot is intact
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    monkeypatch.undo()
    with pytest.raises(ValueError, match="protected"):
        w.plot.save(_link(tmp_path, "mesh_plot.png", mesh), protect=[mesh])
    assert mesh.read_bytes() == data


def test_the_save_plot_action_protects_the_mesh(window, tmp_path, monkeypatch):
    from app.views import actions

    w, mesh, data = window
    link = _link(tmp_path, "mesh.png", mesh)
    monkeypatch.setattr(actions.QFileDialog, "getSaveFileName", lambda *a, **k: (str(link), ""))
    w.actions_["save_plot"].trigger()
    assert "protected" in w.state.error and mesh.read_bytes() == data


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_table_workspace_and_export_never_replace_the_mesh(window, tmp_path):
    w, mesh, data = window
    ctl = w.controller
    assert ctl.edits.accept()
    with pytest.raises(ValueError, match="input mesh"):
        ctl.files.save_table(_link(tmp_path, "t.md", mesh))
    with pytest.raises(ValueError, match="input mesh"):
        ctl.files.save_workspace(_link(tmp_path, "ws.json", mesh))
    _link(tmp_path, "out.primitives.json", mesh)  # the sidecar would hit the mesh
    with pytest.raises(ValueError, match="input mesh"):
        ctl.files.export(tmp_path / "out.obj")
    assert not (tmp_path / "out.obj").exists()  # refused before writing anything
    assert mesh.read_bytes() == data
    ctl.files.save_table(tmp_path / "t2.md")
    assert "Model" in (tmp_path / "t2.md").read_text()

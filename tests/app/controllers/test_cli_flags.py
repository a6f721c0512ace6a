"""The command line means the same in the window as in figure mode: display flags applied
to the interactive viewer, layers named as the Layers panel names them, and an unwritable
screenshot suffix refused before any work."""

from __future__ import annotations

import pytest

from app.__main__ import _open_interactive, build_parser, main


def test_layers_are_named_as_in_the_layers_panel():
    parse = build_parser().parse_args
    assert parse(["--layers", "mesh,votes"]).layers == ("mesh", "volume")  # refused before
    assert parse(["--layers", "peak-cube,voting lines,Distance_to_model"]).layers == ("peak_cell", "lines", "error")
    assert parse(["--layers", "peak_cell,accepted-primitives"]).layers == ("peak_cell", "accepted")
    assert parse(["--opacity", "votes=0.4"]).opacity == [("volume", 0.4)]


def test_the_interactive_viewer_applies_the_display_flags(mesh_file, make_window):
    argv = [str(mesh_file), "--kind", "plane", "--up", "y", "--layers", "mesh,votes", "--opacity", "mesh=0.3"]
    argv += ["--threshold", "0.6", "--volume-mode", "slices"]
    from app.__main__ import _check

    args = build_parser().parse_args(argv)
    _check(args)  # refused before ("apply in figure mode"), and --up and --kind were ignored
    w = make_window(size=None)
    _open_interactive(args, w)
    st = w.state
    assert st.mesh is not None and st.kind == "plane" and all(r.kind == "plane" for r in st.peaks)
    assert st.up_axis == "y"
    assert {n for n, s in st.layers.items() if s.visible} == {"mesh", "volume"}
    assert st.layers["mesh"].opacity == pytest.approx(0.3)
    assert st.volume_threshold == pytest.approx(0.6) and st.volume_mode == "slices"


def test_an_unwritable_screenshot_suffix_is_refused_before_any_work(capsys, mesh_file, monkeypatch):
    from app.controllers import jobs

    monkeypatch.setattr(jobs, "load", lambda *a, **k: pytest.fail("the mesh was read first"))
    code = main([str(mesh_file), "--screenshot", "x.jpg"])  # refused before the mesh is read
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and ".png" in err[0] and "x.jpg" in err[0], err

"""Cylinder and plane candidates in the viewer, and the heat map of the distance to the model.

A closed cylinder (wall + two caps), a sphere and a box; the controller runs synchronously
against a real off-screen SceneView, so the layers' datasets can be checked.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.controllers.controller import Controller
from app.model import workspace as wsio
from app.model.primitives import surface, trimmed_surface
from app.model.state import KINDS as KINDS_ALL
from app.model.state import AppState, Substitution
from app.views.scene.view import SceneView
from houghcore import synthetic as S
from houghcore.io.load import from_arrays
from houghcore.pipeline import simplify

WALL, SPHERE = 0, 3  # part indices in the scene


def _scene():
    wall, bottom, top = S.closed_cylinder((3.0, 0, 0), 0.5, 2.0)
    sc = S.combine(wall, bottom, top, S.icosphere((0, 0, 0), 1.0, 3), S.box((0, 0, -2.0), (3.0, 2.0, 0.4), 2))
    return sc, from_arrays(sc.vertices, sc.faces)


@pytest.fixture
def setup(qapp):
    sc, mesh = _scene()
    state, scene = AppState(), SceneView(off_screen=True, window_size=(320, 240))
    ctl = Controller(state, scene, synchronous=True)
    ctl.open_mesh(mesh)
    yield sc, mesh, state, scene, ctl
    ctl.shutdown()
    scene.close()


def _choose_wall(sc, state) -> int:
    wall = tuple(int(v) for v in sc.faces_of(WALL))
    rows = [i for i, f in enumerate(state.peaks) if f.kind == "cylinder"]
    assert rows and len(rows) == len(state.peaks)
    hits = [i for i in rows if state.peaks[i].faces == len(wall)]
    assert hits, [r.summary for r in state.peaks]
    state.peak_index = hits[0]
    assert tuple(int(v) for v in state.candidate.faces) == wall
    return hits[0]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_cylinder_is_listed_accepted_hiding_its_faces_and_undone(setup):
    sc, mesh, st, scene, ctl = setup
    st.kind = "cylinder"
    _choose_wall(sc, st)
    row = st.current_peak
    assert row.kind == "cylinder" and abs(row.radius - 0.5) < 0.01 and row.summary.startswith("r=0.5")
    cand = scene.layer_dataset("candidate")
    assert cand is not None and cand.n_cells == len(surface(st.candidate.primitive)[1])
    assert ctl.edits.accept()
    wall = sc.faces_of(WALL)
    sub = st.accepted[-1]
    assert sub.kind == "cylinder" and np.array_equal(st.removed_faces(), wall)
    assert abs(sub.primitive.radius - 0.5) < 0.01
    shown = scene.shown_faces()
    assert len(shown) == mesh.n_faces - len(wall) and not np.isin(wall, shown).any()
    assert scene.layer_dataset("accepted").n_cells == len(trimmed_surface(sub.primitive, mesh.vertices, mesh.faces)[1])
    assert all(len(np.intersect1d(f.faces, wall)) == 0 for f in ctl.analysis.view.candidates)  # listed again without it
    assert ctl.edits.undo()
    assert st.accepted == () and len(scene.shown_faces()) == mesh.n_faces
    assert scene.layer_dataset("accepted") is None
    assert ctl.edits.redo() and st.accepted == (sub,)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_reject_leaves_the_cylinder_out_and_sphere_kind_still_works(setup):
    sc, mesh, st, scene, ctl = setup
    st.kind = "cylinder"
    _choose_wall(sc, st)
    n = len(st.peaks)
    assert ctl.edits.reject() and st.rejected[-1].kind == "cylinder"
    assert len(st.peaks) == n - 1 and all(r.faces != len(sc.faces_of(WALL)) for r in st.peaks)
    st.kind = "sphere"
    assert st.peaks and all(r.kind == "sphere" for r in st.peaks)
    fit = ctl.analysis.current_fit()
    assert fit is not None and abs(fit.primitive.radius - 1.0) < 0.05
    assert ctl.edits.accept() and st.accepted[-1].kind == "sphere"


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_error_layer_is_the_distance_to_the_decoded_file_and_zero_far_from_substitutions(setup):
    """The error layer is what ``table --error`` measures: the distance of the original
    vertices to the simplified OBJ as a reader rebuilds it (``decoded_model``). Far from a
    substitution it is zero up to the written coordinates' precision (9 significant digits)."""
    from houghcore.closest import point_to_mesh_distance
    from houghcore.io.decoded import decoded_model

    sc, mesh, st, scene, ctl = setup
    digits = 1e-8 * float(np.abs(mesh.vertices).max())  # what %.9g keeps of a coordinate
    d0 = np.asarray(scene.layer_dataset("error")["distance"]) * mesh.diagonal / 100  # drawn in % of the diagonal
    assert np.allclose(d0, 0.0, atol=digits)  # nothing substituted yet
    st.kind = "cylinder"
    _choose_wall(sc, st)
    assert ctl.edits.accept()
    st.set_layer("error", visible=True)
    d = np.asarray(scene.layer_dataset("error")["distance"]) * mesh.diagonal / 100  # drawn in % of the diagonal
    decoded = decoded_model(mesh, simplify(mesh, [s.primitive for s in st.accepted]))
    expected = point_to_mesh_distance(mesh.vertices, *decoded)
    assert d.shape == (mesh.n_vertices,)
    assert np.allclose(d, expected, atol=1e-12)
    assert d.max() > 100 * digits  # the cylinder is a tessellation of its own
    far = np.unique(mesh.faces[sc.faces_of(SPHERE)])  # the sphere, far from the cylinder
    assert np.all(d[far] <= digits)
    assert "distance, % of diagonal" in scene.plotter.scalar_bars
    rep = st.error_report
    assert rep is not None and np.isfinite(rep.hausdorff) and rep.relative["hausdorff"] < 0.01

    from app.views.stats_panel import StatsPanel

    panel = StatsPanel(st)
    model, own = panel.error.text().split("\n")
    # each line says what it measures: the decoded file, sampled; the primitives' own error vs E
    assert model.startswith("Model (decoded file) vs input, ") and f"{rep.n_samples:,} samples" in model
    assert f"Hausdorff {100 * rep.relative['hausdorff']:.3g} %" in model and "RMS" in model
    taken = ctl.analysis.engine_state().taken
    assert st.own_errors == tuple(c.error for c in taken) and len(taken) == 1
    assert st.budget == ctl.analysis.engine_state().context.budget and max(st.own_errors) <= st.budget
    assert own == (
        f"Primitives' own error (exact surface vs its faces): max {100 * taken[0].error:.3g} %, "
        f"budget {100 * st.budget:.3g} %"
    )
    assert ctl.edits.undo()
    assert np.allclose(np.asarray(scene.layer_dataset("error")["distance"]) * mesh.diagonal / 100, 0.0, atol=digits)
    panel.deleteLater()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_workspace_round_trips_cylinder_and_plane(setup, tmp_path):
    sc, mesh, st, scene, ctl = setup
    st.kind = "cylinder"
    _choose_wall(sc, st)
    assert ctl.edits.accept()
    st.kind = "plane"
    assert st.peaks and all(r.kind == "plane" for r in st.peaks)
    assert ctl.edits.accept() and st.accepted[-1].kind == "plane"
    assert ctl.edits.reject()
    path = tmp_path / "ws.json"
    wsio.save(path, wsio.Workspace(mesh_path=str(tmp_path / "m.obj"), accepted=st.accepted, rejected=st.rejected))
    back = wsio.load(path)
    assert back.accepted == st.accepted and back.rejected == st.rejected
    for a, b in zip(back.accepted, st.accepted):
        pa, pb = a.primitive, b.primitive
        assert pa.kind == pb.kind and np.array_equal(pa.faces, pb.faces)
        assert pa.obj_line() == pb.obj_line()
    # an old workspace record (no "kind") is a sphere
    old = {"center": [0, 0, 0], "radius": 1.0, "faces": [1, 2], "cell": [1, 2, 3], "cell_size": 0.1}
    s = Substitution.from_dict(old)
    assert s.kind == "sphere" and s.primitive.kind == "sphere"
    with pytest.raises(ValueError):
        Substitution.from_dict({**old, "kind": "cylinder", "params": {"radius": 1.0}})


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_candidate_cylinder_is_drawn(qapp):
    sc, mesh = _scene()
    from houghcore.detectors.cylinder.detector import find_cylinders
    from houghcore.vote.normals import face_frames

    fit = next(
        f
        for f in find_cylinders(mesh.vertices, mesh.faces, face_frames(mesh.vertices, mesh.faces))
        if len(f.faces) == len(sc.faces_of(WALL))
    )
    view = SceneView(off_screen=True, window_size=(320, 240))
    try:
        view.set_mesh(mesh.vertices, mesh.faces)
        view.set_camera_preset("+y")  # fitted to the mesh, then the mesh hidden:
        view.set_layer_style("mesh", visible=False)  # only the candidate against the background
        before = view.screenshot(None)
        ren = view.plotter.renderer

        def display(p):
            ren.SetWorldPoint(*p, 1.0)
            ren.WorldToDisplay()
            return np.asarray(ren.GetDisplayPoint()[:2])

        edge, axis = display((3.5, 0.0, 0.0)), display((3.0, 0.0, 0.0))  # silhouette x = 3 + r
        x, y = edge + 2.0 * np.sign(axis - edge)  # two pixels inside it
        view.set_candidate_surface(*surface(fit.cylinder))
        after = view.screenshot(None)
        h = before.shape[0]
        col, row = int(round(x)), h - 1 - int(round(y))
        assert np.array_equal(before[row, col, :3], [255, 255, 255])
        assert not np.array_equal(after[row, col, :3], before[row, col, :3])
        assert after[row, col, 0] > after[row, col, 2]  # orange-ish over white
    finally:
        view.close()


@pytest.mark.parametrize("make", ["cone", "torus"])
def test_new_kinds_are_named_drawn_and_round_trip_as_substitutions(make):
    """A cone or a torus (the engine's newer kinds) has a row summary, a centre, a surface to
    draw and a colour, and survives a workspace record (kept as its exact OBJ line)."""
    from app.model.primitives import center_of, summary, surface
    from app.model.state import Substitution
    from app.views.scene import colors
    from houghcore.kinds import Cone, Torus

    if make == "cone":
        prim = Cone((0, 0, 0), (0, 0, 1), np.radians(30), 0.5, 2.0, np.arange(7))
        assert summary(prim).startswith("half-angle 30")
        assert np.allclose(center_of(prim), (0, 0, 1.25))
    else:
        prim = Torus((1, 2, 3), (0, 0, 1), 2.0, 0.5, np.arange(7))
        assert summary(prim) == "R=2 r=0.5" and np.allclose(center_of(prim), (1, 2, 3))
    v, f = surface(prim)
    assert len(f) > 0 and np.isfinite(v).all()
    assert make in colors.KIND_COLORS and colors.kind_name(make, 2) in ("cones", "tori")
    sub = Substitution.from_primitive(prim)
    back = Substitution.from_dict(sub.as_dict()).primitive
    assert back.kind == make and back.obj_line("%.9g") == prim.obj_line("%.9g")
    assert np.array_equal(back.faces, prim.faces)


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_an_accepted_fillet_is_drawn_over_its_region_not_as_the_whole_cylinder(qapp):
    """What the file holds: a quarter-turn fillet's cylinder is drawn inside its loops (the
    area of its faces), not as the full turn the primitive's parameters describe (four times
    that)."""
    fillet = S.arc_cylinder((0, 0, 0), 0.5, 2.0, arc=(0.0, 90.0), sections=24, rings=8)
    sc = S.combine(fillet, S.box((2.0, 0, 0), (1.0, 1.0, 1.0), 3))
    mesh = from_arrays(sc.vertices, sc.faces)
    state, scene = AppState(), SceneView(off_screen=True, window_size=(320, 240))
    ctl = Controller(state, scene, synchronous=True)
    try:
        ctl.open_mesh(mesh)
        state.kind = "cylinder"
        rows = [i for i, r in enumerate(state.peaks) if r.faces == len(sc.faces_of(0))]
        assert rows
        state.peak_index = rows[0]
        assert ctl.edits.accept()
        drawn = scene.layer_dataset("accepted").area
        region = trimesh_area(sc.vertices, sc.faces[sc.faces_of(0)])
        assert abs(drawn - region) <= 0.02 * region
    finally:
        ctl.shutdown()
        scene.close()


def trimesh_area(v, f) -> float:
    t = v[f]
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_all_kinds_is_the_engines_one_ranking_and_every_label_names_the_kind(make_window, mesh_file):
    """Defect 9: the GUI had no "all kinds" ranking, and its labels said "Peaks" and "preview
    with the spheres tessellated" for every kind."""
    from app.views.dialogs import ExportDialog
    from houghcore.detectors.engine import start

    w = make_window(mesh_file)
    st, ctl = w.state, w.controller
    assert w.docks["peaks"].windowTitle() == "Peaks (sphere candidates)"
    w.peaks.kind.setCurrentText("all")  # the user picks "all" in the selector
    assert st.kind == "all" and ctl.analysis.engine_params().kinds == tuple(KINDS_ALL)
    expected = start(ctl.ctx.loaded.mesh, ctl.analysis.engine_params()).ranking()
    assert [(r.kind, r.bytes_saved) for r in st.peaks] == [(c.kind, c.bytes_saved) for c in expected][: len(st.peaks)]
    assert {"sphere", "plane"} <= {r.kind for r in st.peaks}  # one list of several kinds
    assert w.docks["peaks"].windowTitle() == "Primitive candidates"
    assert w.layers.visible["candidate"].text() == "candidate"
    assert w.actions_["accept"].text() == "&Accept candidate primitive"
    assert ctl.edits.accept() and st.accepted[0].kind == expected[0].kind
    st.kind = "plane"
    assert w.docks["peaks"].windowTitle() == "Plane candidates"
    assert w.layers.visible["candidate"].text() == "candidate plane"
    dialog = ExportDialog("m.obj", w)
    assert dialog.preview.text() == "also write a preview with the primitives tessellated (.glb)"
    dialog.deleteLater()

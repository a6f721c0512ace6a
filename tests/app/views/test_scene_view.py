"""SceneView rendered for real (Xvfb + Mesa llvmpipe): pixels, files, camera, actors."""

from __future__ import annotations

import json

import numpy as np
import pytest
import pyvista as pv
from PIL import Image

from app.views.scene import colors
from app.views.scene.figure import render_figure
from app.views.scene.screenshot import grab_window
from app.views.scene.view import LAYERS, SceneView
from houghcore.vote.grid import VoxelGrid as Grid

W, H = 320, 240
WHITE = np.array([255, 255, 255])


@pytest.fixture(scope="module")
def ico():
    s = pv.Icosphere(radius=1.0, nsub=3)
    v, f = np.asarray(s.points, dtype=float), np.asarray(s.regular_faces)
    return v, f, v[f].mean(axis=1)


def shot(view):
    view.render()
    return view.screenshot(None).astype(int)


def px(img, x, y):
    """Pixel at window fraction (x, y) from the top-left corner."""
    h, w = img.shape[:2]
    return img[int(y * (h - 1)), int(x * (w - 1)), :3]


def is_bluish(p):
    return p[2] > p[0] + 20 and p[2] >= p[1] and not np.array_equal(p, WHITE)


def test_mesh_centre_has_mesh_colour_and_corners_background(view, ico):
    v, f, _ = ico
    view.set_mesh(v, f)
    view.set_camera_preset("+z")
    img = shot(view)
    assert is_bluish(px(img, 0.5, 0.5)), px(img, 0.5, 0.5)
    for cx, cy in ((0, 0), (1, 0), (0, 1), (1, 1)):
        assert np.array_equal(px(img, cx, cy), WHITE)


def test_highlighted_faces_recolour_and_hidden_faces_show_background(view, ico):
    v, f, c = ico
    view.set_mesh(v, f)
    view.set_camera_preset("+z")  # x right, y up; the sphere spans ~0.3..0.7
    view.set_face_state(hidden=c[:, 0] > 0, highlighted=np.flatnonzero(c[:, 1] > 0.2))
    img = shot(view)
    right, upper_left, lower_left = px(img, 0.6, 0.5), px(img, 0.42, 0.38), px(img, 0.42, 0.6)
    assert np.array_equal(right, WHITE)  # hidden: background shows
    assert upper_left[0] > upper_left[2] + 50 and upper_left[0] > upper_left[1] + 50  # magenta
    assert is_bluish(lower_left)
    assert view.layer_dataset("mesh").n_cells == np.count_nonzero(c[:, 0] <= 0)
    np.testing.assert_array_equal(view.shown_faces(), np.flatnonzero(c[:, 0] <= 0))
    view.set_face_state(hidden=None, highlighted=None)  # back to the plain mesh
    assert is_bluish(px(shot(view), 0.6, 0.5))
    view.set_face_state(highlighted=np.ones(len(f), bool))  # all highlighted: no rescaling
    centre = px(shot(view), 0.5, 0.5)
    assert centre[0] > centre[2] + 50 and centre[0] > centre[1] + 50


def test_mesh_colour_style_changes_rendered_colour(view, ico):
    view.set_mesh(*ico[:2])
    view.set_camera_preset("+z")
    view.set_layer_style("mesh", color="#ffff00")
    p = px(shot(view), 0.5, 0.5)
    assert p[0] > p[2] + 60 and p[1] > p[2] + 60  # yellow, not blue


def test_candidate_is_translucent_orange_and_accepted_opaque_green(view):
    view.set_candidate_sphere((-1.5, 0.0, 0.0), 1.0)
    view.set_accepted_spheres([((1.5, 0.0, 0.0), 1.0)])
    view.set_camera_preset("+z")
    img = shot(view)
    cand, acc = px(img, 0.5 - 0.17, 0.5), px(img, 0.5 + 0.17, 0.5)
    assert acc[1] > acc[0] + 40 and acc[1] > acc[2] + 40  # green
    assert cand[0] > cand[1] > cand[2]  # orange hue ...
    assert cand[2] > 100  # ... blended with the white
    assert np.abs(cand - acc).sum() > 150


def test_accepted_spheres_are_one_actor(view):
    view.set_accepted_spheres([((0.0, 0.0, 0.0), 0.3)])
    single = view.layer_dataset("accepted").n_cells
    n_actors = len(view.plotter.renderer.actors)
    view.set_accepted_spheres([((i, 0.0, 0.0), 0.3) for i in range(40)])
    assert view.layer_dataset("accepted").n_cells == 40 * single
    assert len(view.plotter.renderer.actors) == n_actors


def test_png_scale_and_transparency(view, ico, tmp_path):
    view.set_mesh(*ico[:2])
    view.set_camera_preset("+z")
    view.render()
    img = view.screenshot(tmp_path / "x2.png", scale=2)
    with Image.open(tmp_path / "x2.png") as im:
        assert im.size == (2 * W, 2 * H) and img.shape[:2] == (2 * H, 2 * W)
    view.screenshot(tmp_path / "t.png", transparent=True)
    with Image.open(tmp_path / "t.png") as im:
        assert im.mode == "RGBA"
        rgba = np.asarray(im)
    assert rgba[0, 0, 3] == 0 and rgba[H // 2, W // 2, 3] == 255
    for bad in (0, 5, 1.5, True):
        with pytest.raises(ValueError):
            view.screenshot(tmp_path / "bad.png", scale=bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.png", "x2.png"]  # no temp files


def test_vector_exports_and_protected_paths(view, ico, tmp_path):
    view.set_mesh(*ico[:2])
    view.render()
    view.screenshot(tmp_path / "fig.svg")
    view.screenshot(tmp_path / "fig.pdf")
    head = (tmp_path / "fig.svg").read_bytes()[:200]
    assert head.startswith(b"<?xml") and b"<svg" in head
    assert (tmp_path / "fig.pdf").read_bytes().startswith(b"%PDF")
    mesh_file = tmp_path / "input.png"
    mesh_file.write_bytes(b"not an image")
    with pytest.raises(ValueError, match="protected"):
        view.screenshot(mesh_file, protect=[mesh_file])
    assert mesh_file.read_bytes() == b"not an image"
    with pytest.raises(ValueError):
        view.screenshot(tmp_path / "fig.bmp")


def test_legend_and_scalar_bar_are_optional_in_exports(view, ico):
    view.set_mesh(*ico[:2])
    n_actors = len(view.plotter.renderer.actors)
    view.render()
    plain = view.screenshot(None)
    with_legend = view.screenshot(None, legend=True)
    assert np.abs(plain.astype(int) - with_legend).sum() > 0
    assert len(view.plotter.renderer.actors) == n_actors  # the legend was removed
    votes = np.zeros((4, 4, 4))
    votes[1, 1, 1] = 5.0
    view.set_volume(votes, Grid((-1, -1, -1), 0.5, (4, 4, 4)), threshold=1)
    view.render()
    assert "votes" in view.plotter.scalar_bars
    no_bar = view.screenshot(None, scalar_bar=False)
    bar = view.screenshot(None)
    assert np.abs(bar[:, int(0.86 * W) :].astype(int) - no_bar[:, int(0.86 * W) :]).sum() > 0
    view.set_show_scalar_bar(False)
    assert "votes" not in view.plotter.scalar_bars
    view.set_show_scalar_bar(True)
    view.set_layer_style("volume", visible=False)
    assert "votes" not in view.plotter.scalar_bars


def test_camera_presets_and_state_round_trip(view, ico):
    view.set_mesh(*ico[:2])
    for name, direction in (("+z", (0, 0, -1)), ("-z", (0, 0, 1)), ("+x", (-1, 0, 0)), ("-y", (0, 1, 0))):
        view.set_camera_preset(name)
        cam = view.camera_state()
        d = np.subtract(cam["focal_point"], cam["position"])
        np.testing.assert_allclose(d / np.linalg.norm(d), direction, atol=1e-9)
    view.set_camera_preset("+x")
    state = json.loads(json.dumps(view.camera_state()))
    before = shot(view)
    view.set_camera_preset("isometric")
    assert not np.allclose(view.camera_state()["position"], state["position"])
    view.restore_camera(state)
    restored = view.camera_state()
    assert restored.keys() == state.keys()
    for key, value in state.items():
        assert restored[key] == pytest.approx(value), key
    np.testing.assert_array_equal(shot(view), before)
    with pytest.raises(ValueError):
        view.set_camera_preset("+w")


def test_volume_shows_exactly_the_cubes_above_threshold(view):
    grid = Grid((1.0, 2.0, 3.0), 0.25, (6, 5, 4))
    votes = np.zeros(grid.shape)
    votes[2, 3, 1], votes[0, 0, 0], votes[5, 4, 3] = 9.0, 4.0, 7.0
    info = view.set_volume(votes, grid, threshold=5.0)
    assert info == (5.0, 2, False)
    pts = np.asarray(view.layer_dataset("volume").points).reshape(-1, 8, 3)
    ijk = np.rint((pts.min(axis=1) - grid.origin) / grid.cell_size).astype(int)
    assert sorted(map(tuple, ijk)) == [(2, 3, 1), (5, 4, 3)]
    np.testing.assert_allclose(np.ptp(pts, axis=1), grid.cell_size, rtol=1e-6)
    one = view.set_volume(votes, grid, threshold=8.0)
    assert one.n_cubes == 1 and view.layer_dataset("volume").n_cells == 6
    assert view.set_volume(votes, grid, threshold=100.0).n_cubes == 0
    assert view.layer_dataset("volume") is None
    assert view.set_volume(None, grid, threshold=1.0) is None
    with pytest.raises(ValueError):
        view.set_volume(np.zeros((2, 2, 2)), grid, threshold=1.0)


def test_volume_cap_raises_the_threshold(view):
    rng = np.random.default_rng(0)
    grid = Grid((0.0, 0.0, 0.0), 1.0, (64, 64, 64))
    votes = rng.poisson(3.0, grid.shape).astype(np.float32)
    info = view.set_volume(votes, grid, threshold=1.0, max_cubes=5000)
    assert info.capped and info.threshold > 1.0
    assert info.n_cubes == np.count_nonzero(votes >= info.threshold) <= 5000
    lower = votes[votes < info.threshold].max()  # the next value down ...
    assert np.count_nonzero(votes >= lower) > 5000  # ... would exceed the cap
    assert view.layer_dataset("volume").n_cells == 6 * info.n_cubes
    big = Grid((0.0, 0.0, 0.0), 1.0, (128, 128, 128))  # the default cap: 200k
    info = view.set_volume(rng.random(big.shape), big, threshold=0.0)
    assert info.capped and 0 < info.n_cubes <= 200_000


def test_one_actor_per_layer_and_styles_persist(view, ico):
    v, f, c = ico
    rng = np.random.default_rng(1)
    grid = Grid((-1, -1, -1), 0.25, (8, 8, 8))
    view.set_layer_style("normals", visible=False)
    view.set_layer_style("accepted", color="red", opacity=0.5)
    counts = []
    for _ in range(3):
        view.set_mesh(v, f)
        view.set_normals(np.repeat(c, 10, axis=0), rng.normal(size=(10 * len(c), 3)), length=0.1)
        view.set_voting_lines(c, rng.normal(size=c.shape), length=0.5)
        view.set_volume(rng.random(grid.shape), grid, threshold=0.5)
        view.set_peak_cell(grid, (1, 2, 3))
        view.set_peaks(c[:20], np.arange(20))
        view.set_candidate_sphere((0, 0, 0), 1.1)
        view.set_accepted_spheres([((0, 0, 0), 0.5), ((1, 1, 1), 0.2)])
        view.set_error_map(v, f, np.linalg.norm(v, axis=1))
        view.render()
        names = set(view.plotter.renderer.actors)
        assert set(LAYERS) <= names and len(names) <= len(LAYERS) + len(view.plotter.scalar_bars), names
        counts.append(len(names))
    assert counts == [counts[0]] * 3 and set(view.plotter.scalar_bars.keys()) == {"votes", "distance, % of diagonal"}
    assert view.layer_dataset("normals").n_cells == 10 * len(c)
    assert not view.plotter.renderer.actors["normals"].GetVisibility()
    acc = view.plotter.renderer.actors["accepted"]
    assert acc.prop.color.hex_rgb == "#ff0000" and acc.prop.opacity == 0.5
    view.set_normals(None, None, length=1.0)
    view.set_candidate_sphere(None, None)
    assert "normals" not in view.plotter.renderer.actors
    assert "candidate" not in view.plotter.renderer.actors
    assert view.layer_style("normals").visible is False
    with pytest.raises(ValueError):
        view.set_layer_style("nonsense", visible=True)
    with pytest.raises(ValueError):
        view.set_layer_style("mesh", opacity=2.0)


def test_set_methods_do_not_render_only_render_does(view, ico):
    v, f, c = ico
    frames = []
    view.plotter.render_window.AddObserver("StartEvent", lambda *_: frames.append(1))
    grid = Grid((-1, -1, -1), 0.5, (4, 4, 4))
    view.set_mesh(v, f)
    view.set_face_state(hidden=c[:, 0] > 0.5, highlighted=c[:, 1] > 0.5)
    view.set_normals(c, c, length=0.1)
    view.set_volume(np.ones(grid.shape), grid, threshold=0.5)
    view.set_peak_cell(grid, (0, 0, 0))
    view.set_peaks(c[:5], None)
    view.set_voting_lines(c, c, length=0.2)
    view.set_candidate_sphere((0, 0, 0), 1.0)
    view.set_accepted_spheres([((0, 0, 0), 0.5)])
    for layer in LAYERS:
        view.set_layer_style(layer, visible=True, opacity=0.9)
    view.set_show_scalar_bar(False)
    for preset in ("isometric", "+x"):
        view.set_camera_preset(preset)
    view.restore_camera(view.camera_state())
    view.set_volume(None, grid, threshold=0.5)
    assert frames == []
    view.render()
    assert len(frames) == 1


def test_render_figure_off_screen_and_window_grab(view, ico, tmp_path):
    v, f, c = ico
    img = render_figure(
        tmp_path / "fig.png",
        {"mesh": {"vertices": v, "faces": f}, "face_state": {"hidden": None, "highlighted": c[:, 1] > 0.2}},
        size=(200, 150),
        camera="+z",
        scale=2,
        legend=True,
    )
    with Image.open(tmp_path / "fig.png") as im:
        assert im.size == (400, 300)
    assert is_bluish(px(img, 0.5, 0.65)) and np.array_equal(px(img, 0, 1), WHITE)
    view.set_mesh(v, f)
    view.render()
    grab_window(view.widget, tmp_path / "grab.png")
    with Image.open(tmp_path / "grab.png") as im:
        assert im.size == (W, H)
    with pytest.raises(ValueError):
        render_figure(tmp_path / "x.png", {"bogus": {}})


def test_default_palette_is_complete():
    assert set(colors.DEFAULT_STYLES) == set(LAYERS) == set(colors.LABELS)


def _model_columns(v) -> tuple:
    """First and last image columns of the model's viewport where the mesh is drawn, and the
    viewport's width (pixels that are not the white background)."""
    img = v.screenshot(None).astype(int)[..., :3]
    x1 = int(round(v.model_viewport()[2] * img.shape[1]))
    cols = np.flatnonzero((np.abs(img[:, :x1] - WHITE).sum(-1) > 30).any(axis=0))
    return int(cols[0]), int(cols[-1]), x1


def test_a_plate_is_refitted_when_the_view_narrows_after_its_fit_unless_the_user_moved_it(qtbot):
    """Defect 8: the fit happened before the docks widened, so a plate was clipped at both
    sides; an untouched camera is fitted again to the view's new size."""
    from houghcore import synthetic as S

    plate = S.box((0.0, 0.0, 0.0), (10.0, 4.0, 0.3), 1)
    v = SceneView(window_size=(900, 360))
    try:
        v.widget.show()
        qtbot.waitExposed(v.widget)
        v.set_mesh(plate.vertices, plate.faces)  # fitted to the wide view
        v.render()
        v.widget.resize(300, 360)  # the docks widen after the first frame
        qtbot.waitUntil(lambda: tuple(v.plotter.window_size) == (300, 360), timeout=3000)
        qtbot.wait(50)
        v.render()
        first, last, width = _model_columns(v)
        assert first > 0 and last < width - 1, (first, last, width)  # not clipped at either side
        assert last - first > 0.6 * width  # and still fitted, not tiny
        v.plotter.renderer.camera.zoom(3.0)  # the user zooms in: that camera is kept
        kept = v.camera_state()
        v.widget.resize(500, 360)
        qtbot.waitUntil(lambda: tuple(v.plotter.window_size) == (500, 360), timeout=3000)
        qtbot.wait(50)
        assert v.camera_state() == kept
    finally:
        v.close()

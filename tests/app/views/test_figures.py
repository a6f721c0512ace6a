"""Figures a journal accepts, and a viewer that never misleads: kind names and colours, the
heat volume, overlays beside (never over) the model, no z-fighting, real vector exports,
figure-mode flags saved in the workspace."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv

from app.model.state import AppState, Substitution
from app.views.scene import colors
from houghcore.vote.grid import VoxelGrid as Grid

COW = Path("/work/shared/models/cow.obj")
REPO = Path(__file__).resolve().parents[3]
W, H = 480, 320


@pytest.fixture(scope="module")
def ico():
    s = pv.Icosphere(radius=1.0, nsub=3)
    return np.asarray(s.points, dtype=float), np.asarray(s.regular_faces)


def _votes():
    g = Grid((-1.0, -1.0, -1.0), 0.2, (10, 10, 10))
    x = np.indices(g.shape).transpose(1, 2, 3, 0) - 4.5
    votes = np.round(200 * np.exp(-(x**2).sum(-1) / 6))
    votes[0] = 0  # a slab of empty cubes
    return g, votes


def _cylinder():
    from houghcore.kinds import Cylinder

    return Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.397, 0.0, 2.0, np.arange(10))


def _plane():
    from houghcore.kinds import Plane

    outline = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    return Plane(np.array([0.0, 0.0, 1.0]), 0.0, outline, np.arange(4))


# -- 1. kinds ---------------------------------------------------------------------------------
def test_kind_colours_defined_once_and_exported_as_rgb():
    from houghcore.parameters import all_kinds

    assert set(colors.KIND_COLORS) == set(all_kinds())  # one colour per kind the engine has
    assert len(set(colors.KIND_COLORS.values())) == len(colors.KIND_COLORS)
    for k, hexc in colors.KIND_COLORS.items():
        assert colors.KIND_RGB[k] == pv.Color(hexc).int_rgb
    assert colors.count_kinds(["sphere", "cylinder", "sphere"]) == "2 spheres, 1 cylinder"


def test_lists_summary_and_layers_name_each_kind(qtbot):
    from app.views.layers_panel import LayersPanel
    from app.views.stats_panel import StatsPanel
    from app.views.substitutions_panel import SubstitutionsPanel
    from houghcore.assess.metrics import Counts, TableRow

    state = AppState()
    subs = SubstitutionsPanel(state)
    stats = StatsPanel(state)
    layers = LayersPanel(state)
    for w in (subs, stats, layers):
        qtbot.addWidget(w)
    state.accepted = (Substitution.from_primitive(_cylinder()), Substitution.from_primitive(_plane()))
    items = [subs.lists["accepted"].item(i) for i in range(2)]
    assert items[0].text().startswith("1. cylinder r=1.397 h=2")
    assert items[1].text().startswith("2. plane n=(0.00, 0.00, 1.00)")
    assert not any("sphere" in i.text() for i in items)
    assert items[0].toolTip().startswith("cylinder:") and items[1].toolTip().startswith("plane:")
    assert items[0].foreground().color().name() == colors.KIND_COLORS["cylinder"]
    state.table = TableRow("cow", Counts(10, 20, 10, 100), Counts(5, 10, 5, 50), 2)
    assert stats.primitives.text() == "cow: 1 cylinder, 1 plane"
    state.kind = "plane"
    assert layers.visible["candidate"].text() == "candidate plane"
    assert layers.visible["accepted"].text() == "accepted primitives"
    assert "cylinder" in layers.color["accepted"].toolTip()


def test_accepted_kinds_drawn_in_their_colours_and_legend(view):
    cyl, pl = _cylinder(), _plane()
    view.set_accepted_spheres(
        [((3.0, 0.0, 0.0), 0.5)], surfaces=[cyl.tessellate(24), pl.tessellate()], surface_kinds=["cylinder", "plane"]
    )
    ds = view.layer_dataset("accepted")
    rgb = {tuple(c) for c in np.asarray(ds.cell_data["rgb"])}
    assert rgb == {colors.KIND_RGB[k] for k in ("sphere", "cylinder", "plane")}
    labels = [e[0] for e in view.legend_entries()]
    assert {"accepted spheres", "accepted cylinders", "accepted planes"} <= set(labels)
    assert "accepted spheres" not in [lab for lab in labels if "cylinder" in lab]


# -- 2. heat volume -----------------------------------------------------------------------------
def test_volume_shares_the_bar_lut_opacity_rises_ticks_are_integers(view, ico):
    view.set_mesh(*ico)
    g, votes = _votes()
    info = view.set_volume(votes, g, threshold=0.0, mode="cubes")
    assert info.n_cubes == int((votes > 0).sum())  # empty cubes are never drawn
    assert float(view.layer_dataset("volume").cell_data["votes"].min()) > 0
    actor = view.plotter.renderer.actors["volume"]
    bar = view.plotter.scalar_bars["votes"]
    drawn, shown = np.asarray(actor.mapper.lookup_table.values), np.asarray(bar.GetLookupTable().values)
    assert bar.GetLookupTable().GetRange() == actor.mapper.lookup_table.GetRange()
    assert [colors.over_background(c) for c in drawn] == [tuple(c[:3]) for c in shown]  # one cube on white
    assert np.all(shown[:, 3] == 255)  # opaque: the same bar on screen and in a PDF
    alpha = np.asarray(actor.mapper.lookup_table.values)[:, 3]
    assert alpha[0] < alpha[-1] and np.all(np.diff(alpha.astype(int)) >= 0)
    assert not actor.prop.lighting  # unlit: exactly the LUT colours
    ticks = view.bar_ticks("votes")
    assert ticks and all(float(t).is_integer() for t in ticks)
    assert view.plotter.renderer.actors["mesh"].prop.opacity <= 0.35  # see-through over the volume
    view.set_layer_style("volume", visible=False)
    assert view.plotter.renderer.actors["mesh"].prop.opacity == 1.0


def test_volume_colour_in_the_render_is_on_the_bar(view):
    g, votes = _votes()
    view.set_volume(votes, g, threshold=0.9 * votes.max(), mode="glyphs")
    view.set_camera_preset("+z")
    view.render()
    img = view.screenshot(None).astype(int)[..., :3]
    lut = view.plotter.scalar_bars["votes"].GetLookupTable()
    table = np.array([lut.map_value(v)[:3] for v in np.linspace(*lut.GetRange(), 64)], float)
    table = table * (255 if table.max() <= 1 else 1)
    x0 = int((1 - 0.2) * img.shape[1])
    px = img[:, :x0].reshape(-1, 3)
    px = px[np.abs(px - 255).sum(1) > 60]  # not background
    px = px[px.sum(1) > 150]  # not the dark glyph edges
    d = np.min(np.abs(px[:, None, :] - table[None]).sum(-1), axis=1)
    assert len(px) > 50 and np.median(d) < 12  # the colours drawn are on the bar


def _pixel(view, img, p) -> np.ndarray:
    """The colour ``img`` (the view's screenshot) shows at world point ``p``."""
    r = view.plotter.renderer
    r.SetWorldPoint(*p, 1.0)
    r.WorldToDisplay()
    x, y, _ = r.GetDisplayPoint()
    return img[img.shape[0] - 1 - int(round(y)), int(round(x)), :3].astype(int)


def _bar_table(view) -> np.ndarray:
    """(n, 3) 0..255: the colours the exported figure's "votes" bar draws (view.bars())."""
    [(name, lut, rng, ticks)] = [b for b in view.bars() if b[0] == "votes"]
    return np.asarray(lut.values, float)[:, :3]


def _bar_colour(view, v) -> np.ndarray:
    lut = view.plotter.scalar_bars["votes"].GetLookupTable()
    rgb = np.asarray(lut.map_value(float(v))[:3], float)
    return rgb * (255 if rgb.max() <= 1 else 1)


def test_the_heat_volume_reads_on_white_in_the_colours_its_bar_states(view, tmp_path):
    """Paper's Fig. 3: each voted cube shows on the white background the colour the bar gives
    its votes (the fewest clearly not white, the most the bar's top), and the bar on screen is
    the bar of the vector figure (defect 5)."""
    import re

    g = Grid((0.0, 0.0, 0.0), 1.0, (6, 1, 1))  # six cubes in a row, seen from above
    votes = np.array([3.0, 10, 30, 60, 100, 135]).reshape(6, 1, 1)
    view.set_volume(votes, g, threshold=1.0, mode="cubes")
    view.set_camera_preset("+z")
    view.render()
    img = view.screenshot(None).astype(int)
    shown = np.array([_pixel(view, img, (i + 0.5, 0.5, 1.0)) for i in range(6)])
    lowest = 255 - shown[0]
    assert lowest.max() >= 60, shown[0]  # the fewest votes are not near-white on white
    for v, px in zip(votes.ravel(), shown):
        assert np.abs(px - _bar_colour(view, v)).max() <= 12, (v, px, _bar_colour(view, v))
    table = _bar_table(view)
    # the bar on screen: its colour strip holds the figure bar's colours, low end included
    (x0, y0, x1, y1) = dict(view.overlay_boxes())["votes"]
    strip = img[img.shape[0] - int(y1) : img.shape[0] - int(y0), int(x0) : int(x1), :3].reshape(-1, 3)
    strip = strip[(strip.max(1) - strip.min(1)) > 30]  # coloured, not the black or grey text
    d = np.abs(strip[:, None, :] - table[None]).max(-1)
    assert len(strip) > 100 and np.median(d.min(1)) <= 6  # on screen as in the PDF/SVG
    assert d[:, 0].min() <= 8 and d[:, -1].min() <= 8  # both ends shown
    # the SVG's bar is drawn in those colours (vector paths)
    out = view.screenshot(tmp_path / "fig.svg")
    assert out is not None
    fills = {
        tuple(int(h[i : i + 2], 16) for i in (0, 2, 4))
        for h in re.findall(r"fill: ?#([0-9a-f]{6})", (tmp_path / "fig.svg").read_text())
    }
    fills = np.array(sorted(fills), float)
    assert np.abs(fills[:, None, :] - table[[0, -1]][None]).max(-1).min(0).max() <= 2  # both ends


def _two_cubes_shot(view, tmp_path, mode):
    """A figure of the two cubes of 3 and 135 votes seen from +z: the image, the pixel of the
    peak cube and its bar colour."""
    from PIL import Image

    g = Grid((-1.0, -0.5, -0.5), 1.0, (2, 1, 1))
    view.set_volume(np.array([3.0, 135.0]).reshape(2, 1, 1), g, threshold=1.0, mode=mode)
    view.set_camera_preset("+z")
    view.render()
    view.screenshot(tmp_path / "fig.png")
    img = np.asarray(Image.open(tmp_path / "fig.png").convert("RGB")).astype(int)
    return img, _pixel(view, img, (0.5, 0.0, 0.5)), _bar_colour(view, 135.0)


def test_a_cube_inside_the_see_through_mesh_shows_its_bar_colour_in_a_figure(view, ico, tmp_path):
    """Defect 5: the 135-vote peak cube rendered (198, 106, 69) where the bar's top is
    (142, 26, 60): the see-through mesh's far side was blended over it. A written image sorts
    the translucent layers per pixel (depth peeling)."""
    v, f = ico
    view.set_mesh(v * 3.0, f)  # a closed surface around the cubes
    img, px, top = _two_cubes_shot(view, tmp_path, "cubes")  # the peak cube's top face
    assert np.abs(px - top).max() <= 12, (px, top)
    assert not view.plotter.renderer.GetUseDepthPeeling()  # the screen's frames stay as fast


@pytest.mark.parametrize("mode", ["cubes", "glyphs"])
def test_a_cube_inside_a_mesh_made_fainter_by_hand_shows_its_bar_colour(view, ico, tmp_path, mode):
    """The gallery's Fig. 3 (``--opacity mesh=0.25``, glyphs): the mesh, already fainter than
    the see-through opacity, was not cut away, and its near side tinted every cube inside the
    cow: of the cubes' pixels 5 % were within 12 of a bar colour, against 96 % without the
    mesh. While the volume is shown a translucent mesh is cut away at any opacity."""
    v, f = ico
    view.set_mesh(v * 3.0, f)
    view.set_layer_style("mesh", opacity=0.25)  # under SEE_THROUGH: the view did not lower it
    img, px, top = _two_cubes_shot(view, tmp_path, mode)  # the peak cube's face
    assert np.abs(px - top).max() <= 12, (px, top)
    view.set_layer_style("volume", visible=False)  # no volume: the mesh whole again
    assert view.plotter.renderer.actors["mesh"].prop.culling == "none"


@pytest.mark.parametrize("mode", ["glyphs", "mip", "slices"])
def test_other_volume_modes(view, mode):
    g, votes = _votes()
    info = view.set_volume(votes, g, threshold=0.5 * votes.max(), mode=mode, cell=(5, 5, 5))
    actor = view.plotter.renderer.actors["volume"]
    assert view.volume_mode() == mode and info.n_cubes > 0
    if mode == "mip":
        assert isinstance(actor, pv.Volume) and actor.mapper.blend_mode == "maximum"
    elif mode == "slices":
        on = np.isin(np.arange(10), [5])
        slabs = on[:, None, None] | on[None, :, None] | on[None, None, :]
        assert info.n_cubes == int((slabs & (votes > 0)).sum())
    else:
        assert info.n_cubes == int((votes >= 0.5 * votes.max()).sum())
        assert actor.prop.show_edges
    view.render()


def test_volume_mode_selector_assigns_state(qtbot):
    from app.views.layers_panel import LayersPanel

    state = AppState()
    panel = LayersPanel(state)
    qtbot.addWidget(panel)
    panel.volume_mode.setCurrentText("mip")
    assert state.volume_mode == "mip"
    state.volume_mode = "slices"
    assert panel.volume_mode.currentText() == "slices"


# -- 3. overlays --------------------------------------------------------------------------------
def _cow():
    m = pv.read(str(COW)).triangulate()
    return np.asarray(m.points, float), np.asarray(m.regular_faces, np.int64)


@pytest.mark.skipif(not COW.exists(), reason="needs the cow")
def test_no_overlay_covers_the_cow_in_side_view(view):
    v, f = _cow()
    view.set_mesh(v, f)
    lo, hi = v.min(0), v.max(0)
    g = Grid(tuple(lo), float((hi - lo).max() / 12), tuple(int(n) for n in np.ceil((hi - lo) / ((hi - lo).max() / 12))))
    rng = np.random.default_rng(0)
    view.set_volume(rng.integers(0, 50, g.shape).astype(float), g, threshold=10)
    view.set_error_map(v, f, np.linalg.norm(v - v.mean(0), axis=1))
    view.set_layer_style("error", visible=True)
    view.set_peaks(v[:5], None)
    for preset in ("+y", "-y", "+x"):
        view.set_camera_preset(preset)
        view.render()
        boxes = dict(view.overlay_boxes())
        assert {"votes", "distance, % of diagonal"} <= set(boxes)
        # the model alone (overlays hidden, the same layout)
        bars = list(view.plotter.scalar_bars.values())
        for b in bars:
            b.SetVisibility(False)
        view.plotter.render()
        img = np.asarray(view.plotter.screenshot(None))[..., :3].astype(int)
        for b in bars:
            b.SetVisibility(True)
        ys, xs = np.nonzero(np.abs(img - 255).sum(-1) > 30)
        h = img.shape[0]
        model = (xs.min(), h - 1 - ys.max(), xs.max(), h - 1 - ys.min())  # bottom-left origin
        for name, (x0, y0, x1, y1) in boxes.items():
            apart = model[2] < x0 or x1 < model[0] or model[3] < y0 or y1 < model[1]
            assert apart, (preset, name, model, (x0, y0, x1, y1))
        assert boxes["votes"][1] > boxes["distance, % of diagonal"][3]  # bars stacked, not overlapping


def test_legend_is_transparent_and_peaks_swatch_is_the_rank_colours(view):
    view.set_peaks(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float), None)
    entries = dict(view.legend_entries())
    swatch = entries["peaks (rank 1 → n)"]
    lut = view.plotter.renderer.actors["peaks"].mapper.lookup_table
    first = np.array(lut.map_value(0.0)[:3], float)
    first = first / 255 if first.max() > 1 else first
    assert np.allclose(swatch[0], first, atol=0.02)  # rank 1's colour first
    from app.views.scene.geometry import legend

    box = legend(list(entries.items()))
    assert not box.GetUseBackground() and not box.GetBorder()


# -- 4. z-fighting ------------------------------------------------------------------------------
@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_candidate_is_offset_towards_the_camera(view, ico):
    view.set_mesh(*ico)
    view.set_face_state(highlighted=np.arange(len(ico[1])))
    view.set_candidate_sphere((0, 0, 0), 1.0)
    m = view.plotter.renderer.actors["candidate"].mapper
    import vtk

    factor, units = vtk.reference(0.0), vtk.reference(0.0)
    m.GetRelativeCoincidentTopologyPolygonOffsetParameters(factor, units)
    assert float(factor) < 0 and float(units) < 0
    view.set_camera_preset("+z")
    shots = []
    for r in (1.0, 1.03):  # coincident with the faces, then clearly in front of them
        view.set_candidate_sphere((0, 0, 0), r)
        view.render()
        shots.append(view.screenshot(None).astype(int)[..., :3][H // 2 - 80 : H // 2 + 80, W // 2 - 120 : W // 2 + 40])
    patchy = (np.abs(shots[0] - shots[1]).sum(-1) > 30).mean()
    assert patchy < 0.08, patchy  # without the offset ~21 % of the pixels z-fight


# -- 5. vector export ---------------------------------------------------------------------------
needs_poppler = pytest.mark.skipif(shutil.which("pdffonts") is None, reason="poppler-utils")


def _pdffonts(path) -> list[list[str]]:
    out = subprocess.run(["pdffonts", str(path)], capture_output=True, text=True, check=True).stdout
    return [ln.split() for ln in out.splitlines()[2:] if ln.strip()]


def _pdfimages(path) -> list[list[str]]:
    out = subprocess.run(["pdfimages", "-list", str(path)], capture_output=True, text=True, check=True).stdout
    return [ln.split() for ln in out.splitlines()[2:] if ln.strip()]


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
@needs_poppler
@pytest.mark.skipif(not COW.exists(), reason="needs the cow")
def test_pdf_svg_are_vector_with_embedded_fonts_image_at_scale(view, tmp_path):
    v, f = _cow()
    view.set_mesh(v, f)
    view.set_error_map(v, f, np.linalg.norm(v - v.mean(0), axis=1))
    view.set_camera_preset("+y")
    view.render()
    view.screenshot(tmp_path / "cow.pdf", scale=2, legend=True)  # how fast: bench_viewer's to say
    view.screenshot(tmp_path / "cow.svg", scale=2, legend=True)
    fonts = _pdffonts(tmp_path / "cow.pdf")
    assert fonts and all(row[-5] == "yes" for row in fonts), fonts  # emb = yes
    assert all("Type 1" not in " ".join(row) for row in fonts)
    images = _pdfimages(tmp_path / "cow.pdf")
    assert len(images) == 1, images  # the 3-D render only
    width, height, xppi = int(images[0][3]), int(images[0][4]), int(images[0][12])
    assert (width, height) == (2 * W, 2 * H) and xppi >= 144
    svg = (tmp_path / "cow.svg").read_text()
    assert svg.count("<image") == 1 and "<text" in svg and "distance" in svg


@needs_poppler
def test_criterion_plot_pdf_embeds_fonts_and_keeps_redrawing(qtbot, tmp_path):
    from app.views.criterion_plot import CriterionPlot

    state = AppState()
    plot = CriterionPlot(state)
    qtbot.addWidget(plot)
    plot.save(tmp_path / "criterion.pdf")
    fonts = _pdffonts(tmp_path / "criterion.pdf")
    assert fonts and all(row[-5] == "yes" for row in fonts), fonts
    assert plot.figure.canvas is plot.canvas
    plot.canvas.draw()
    before = bytes(plot.canvas.buffer_rgba())
    plot.ax.plot([0, 1], [0, 1])
    plot.canvas.draw()
    assert bytes(plot.canvas.buffer_rgba()) != before


# -- 6. figure flags and the workspace ----------------------------------------------------------
def test_figure_flags_parse_and_apply_to_the_state():
    from app.__main__ import _apply_figure_settings, build_parser

    args = build_parser().parse_args(
        [
            "m.obj",
            "--layers",
            "mesh,volume",
            "--opacity",
            "mesh=0.4",
            "--threshold",
            "0.3",
            "--volume-mode",
            "glyphs",
            "--no-colorbar",
            "--camera",
            "+x",
            "--size",
            "400x300",
            "--screenshot",
            "x.png",
        ]
    )
    st = AppState()
    _apply_figure_settings(args, st)
    assert [n for n, s in st.layers.items() if s.visible] == ["mesh", "volume"]
    assert st.layers["mesh"].opacity == 0.4 and st.volume_threshold == 0.3 and st.volume_mode == "glyphs"
    assert args.no_scalar_bar and args.size == (400, 300)


def test_workspace_keeps_the_figure_settings(tmp_path):
    from app.model import workspace as wsio

    ws = wsio.Workspace(
        "m.obj",
        volume_mode="mip",
        kind="cylinder",
        figure={"size": [400, 300], "scale": 2, "legend": True, "colorbar": False},
    )
    wsio.save(tmp_path / "w.json", ws)
    back = wsio.load(tmp_path / "w.json")
    assert back.volume_mode == "mip" and back.kind == "cylinder"
    assert back.figure == {"size": [400, 300], "scale": 2, "legend": True, "colorbar": False}


def _text_runs(column: np.ndarray, background) -> int:
    """Runs of rows holding text (pixels off the background) in an image column."""
    ink = (np.abs(column - np.asarray(background)).sum(-1) > 90).any(axis=1)
    return int(np.sum(ink[1:] & ~ink[:-1]) + ink[0])


def test_bar_labels_never_collide(view, ico):
    """In the render, each colour bar's title and each of its tick labels is a run of text rows
    of its own: the range's ends beside round ticks (176 beside 160 on a bar 90 pixels high)
    used to print over each other."""
    v, f = ico
    view.set_mesh(v, f)
    g, votes = _votes()
    view.set_volume(votes, g, threshold=10)
    view.set_error_map(v, f, 0.0123 * np.linalg.norm(v - v.mean(0), axis=1))
    view.set_layer_style("error", visible=True)
    view.render()
    img = np.asarray(view.plotter.screenshot(None))[..., :3].astype(int)
    h, w = img.shape[:2]
    boxes = dict(view.overlay_boxes())
    for title in ("votes", "distance, % of diagonal"):
        x0, y0, x1, y1 = boxes[title]
        # the labels' column, right of the colour strip; from a little above the box (the title)
        column = img[max(int(h - y1) - 20, 0) : int(h - y0) + 8, int(x0 + 0.4 * (x1 - x0)) : min(int(x1) + 24, w)]
        assert _text_runs(column, pv.Color(colors.BACKGROUND).int_rgb) == len(view.bar_ticks(title)) + 1, title


# -- 6. figures by physical size ------------------------------------------------------------------
def _box_scene(view):
    from houghcore import synthetic as S

    plate = S.box((0.0, 0.0, 0.0), (6.0, 3.0, 0.4), 1)
    view.set_mesh(plate.vertices, plate.faces)
    g, votes = _votes()
    view.set_volume(votes, g, threshold=0.5 * votes.max(), mode="cubes")
    view.render()


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
def test_a_figure_is_built_by_physical_size_text_in_points(view, tmp_path):
    """Defect 6: a PDF's page was its pixel size in points (--size 1200x800 gave 16.7 x 11.1 in
    with 7 pt text), and a fifth of the width was kept for bars even with none drawn."""
    import re

    from PIL import Image

    _box_scene(view)
    pdf, png, svg = tmp_path / "f.pdf", tmp_path / "f.png", tmp_path / "f.svg"
    view.screenshot(pdf, width=3.5, dpi=300, legend=True)
    box = re.search(rb"/MediaBox \[\s*0 0 ([0-9.]+) ([0-9.]+)\s*\]", pdf.read_bytes())
    assert box and float(box.group(1)) == pytest.approx(252.0, abs=0.5)  # 3.5 in
    view.screenshot(png, width=3.5, dpi=300, legend=True)
    im = Image.open(png)
    assert im.size[0] == 1050 and im.info["dpi"][0] == pytest.approx(300, abs=1)
    view.screenshot(svg, width=3.5, dpi=300, legend=True)
    sizes = {float(s) for s in re.findall(r"font-size: ?([0-9.]+)px", svg.read_text())}
    assert sizes and all(8.0 <= s <= 10.0 for s in sizes), sizes  # every text 8-10 pt at print size
    assert "votes" in svg.read_text() and "mesh" in svg.read_text()
    # no bar, no legend: no margin kept for them; the model spans the page
    bare = tmp_path / "bare.png"
    view.set_layer_style("volume", visible=False)
    view.screenshot(bare, width=3.5, dpi=150, scalar_bar=False)
    img = np.asarray(Image.open(bare).convert("RGB")).astype(int)
    cols = np.flatnonzero((np.abs(img - 255).sum(-1) > 30).any(axis=0))
    assert img.shape[1] == 525 and img.shape[0] <= round(525 * H / W)  # the page is the scene alone
    assert cols[-1] > 0.8 * img.shape[1], (cols[0], cols[-1], img.shape)  # its right fifth is no margin


def test_a_figure_keeps_no_blank_around_the_model(view, tmp_path):
    """The cow's Fig. 5 at 7 in was a 5.7 in tall page with the model in its middle third: the
    camera's fit leaves blank around the model (more in a perspective view), and the page kept
    it. Now the model reaches the page's edges on all four sides, less a thin pad."""
    from PIL import Image

    from app.views.scene import physical

    _box_scene(view)
    view.set_layer_style("volume", visible=False)
    view.plotter.camera.zoom(0.4)  # the plate in the middle of the view, blank all round
    view.render()
    out = tmp_path / "far.png"
    view.screenshot(out, width=3.5, dpi=150, scalar_bar=False)
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    ink = np.abs(img - 255).sum(-1) > 30
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    h, w = img.shape[:2]
    pad = physical.TRIM * max(h, w) + 3
    assert w == 525
    assert rows[0] <= pad and h - 1 - rows[-1] <= pad, (rows[0], rows[-1], h)
    assert cols[0] <= pad and w - 1 - cols[-1] <= pad, (cols[0], cols[-1], w)
    # a figure whose model reaches a corner (no background corner to go by) is not cut
    full = np.zeros((40, 60, 3), np.uint8)
    full[:, 30:] = 255
    assert physical.trim(full).shape == full.shape


def test_every_text_of_a_narrow_figure_is_inside_it(tmp_path):
    """The PNG legend was clipped at the right and lost its "→"; at 3.5 in every legend and
    bar text lies inside the figure (no tick, title or label cut)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from app.views.scene import physical

    image = np.full((400, 600, 3), 255, np.uint8)
    legend = [["mesh", "#a0b0c0"], ["peaks (rank 1 → n)", ["#ff0000", "#0000ff"]], ["accepted cylinders", "#1f5fbf"]]
    legend += [["distance to model", ["#fee0d2", "#a50f15"]], ["highlighted faces", colors.HIGHLIGHT]]
    bars = [("distance, % of diagonal", "Reds", (0.0, 0.5), [0.0, 0.25, 0.5]), ("votes", "YlOrRd", (1, 176), [1, 176])]
    with physical.rc():
        fig = physical.figure(image, width=3.5, viewport=(0, 0, 0.8, 1), bars=bars, legend=legend)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        page = fig.bbox
        texts = [t for t in fig.findobj(lambda a: hasattr(a, "get_text") and a.get_text())]
        assert len(texts) >= len(legend) + 2
        for t in texts:
            b = t.get_window_extent(renderer=canvas.get_renderer())
            assert page.x0 - 0.5 <= b.x0 and b.x1 <= page.x1 + 0.5 and page.y0 - 0.5 <= b.y0, t.get_text()
    assert fig.get_figwidth() == pytest.approx(3.5)


@pytest.mark.parametrize("aspect", [0.6, 1.0, 1.4])
def test_a_bar_title_never_covers_its_top_tick(aspect):
    """The cow's 7 in Fig. 3 (a 5.7 in tall page) printed "votes" over "259": the bar was
    lifted by 2 % of the page's height above the room kept for its title, so the taller the
    figure, the more the top tick label rose into the title."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from app.views.scene import physical

    image = np.full((int(400 * aspect), 400, 3), 255, np.uint8)
    image[40:-40, 40:-40] = 90  # a model filling the scene: nothing trimmed
    bars = [("votes", "YlOrRd", (77.0, 259.0), [77.0, 120.0, 160.0, 200.0, 240.0, 259.0])]
    with physical.rc():
        fig = physical.figure(image, width=7.0, bars=bars)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        r = canvas.get_renderer()
        [title] = [t for t in fig.texts if t.get_text() == "votes"]
        ticks = [t for t in fig.axes[-1].get_yticklabels() if t.get_text()]
        top = max(ticks, key=lambda t: t.get_window_extent(renderer=r).y1)
        assert top.get_text() == "259"
        tb, kb = title.get_window_extent(renderer=r), top.get_window_extent(renderer=r)
        assert kb.y1 <= tb.y0 + 0.5, (kb, tb)  # the top tick label wholly under the title


# A see-through mesh over the heat volume: a cube inside shows the colour its bar gives its votes,
# whatever part of the mesh lies in front of it (the gallery's Fig. 3: the cow's ears, neck and
# eyes fold in front of the cubes inside its head).
def _folded():
    """A closed surface round the cubes with a fold in front of the peak cube, as seen from
    +z: a small closed surface inside the large one, whose far half (back faces, drawn while
    the near side is cut away) lies between the camera and the cube."""
    big, small = pv.Icosphere(radius=3.0, nsub=3), pv.Icosphere(radius=0.5, nsub=3, center=(0.5, 0.0, 1.5))
    v = np.vstack([big.points, small.points])
    f = np.vstack([big.regular_faces, small.regular_faces + big.n_points])
    return v, f


@pytest.mark.parametrize("mode", ["glyphs", "cubes"])
def test_a_fold_of_the_mesh_in_front_of_a_cube_does_not_tint_it_in_a_figure(view, tmp_path, mode):

    view.set_mesh(*_folded())
    img, px, top = _two_cubes_shot(view, tmp_path, mode)  # the peak cube, behind the fold
    assert np.abs(px - top).max() <= 12, (px, top)
    # the mesh is still drawn round the cubes (the frame), and the view's actors are as before
    assert np.abs(_pixel(view, img, (-2.0, 1.5, 0.0)) - 255).max() > 8
    actors = view.plotter.renderer.actors
    assert actors["mesh"].GetVisibility() and actors["volume"].GetVisibility()

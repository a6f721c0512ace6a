"""The see-through mesh over the heat volume: a cube inside shows the colour its bar gives its
votes, whatever part of the mesh lies in front of it (the gallery's Fig. 3: the cow's ears,
neck and eyes fold in front of the cubes inside its head)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import pyvista as pv

W, H = 480, 320


@dataclass(frozen=True)
class Grid:
    origin: tuple
    cell_size: float
    shape: tuple


def _folded():
    """A closed surface round the cubes with a fold in front of the peak cube, as seen from
    +z: a small closed surface inside the large one, whose far half (back faces, drawn while
    the near side is cut away) lies between the camera and the cube."""
    big, small = pv.Icosphere(radius=3.0, nsub=3), pv.Icosphere(radius=0.5, nsub=3, center=(0.5, 0.0, 1.5))
    v = np.vstack([big.points, small.points])
    f = np.vstack([big.regular_faces, small.regular_faces + big.n_points])
    return v, f


def _pixel(view, img, p) -> np.ndarray:
    r = view.plotter.renderer
    r.SetWorldPoint(*p, 1.0)
    r.WorldToDisplay()
    x, y, _ = r.GetDisplayPoint()
    return img[img.shape[0] - 1 - int(round(y)), int(round(x)), :3].astype(int)


def _bar_colour(view, v) -> np.ndarray:
    lut = view.plotter.scalar_bars["votes"].GetLookupTable()
    rgb = np.asarray(lut.map_value(float(v))[:3], float)
    return rgb * (255 if rgb.max() <= 1 else 1)


@pytest.mark.parametrize("mode", ["glyphs", "cubes"])
def test_a_fold_of_the_mesh_in_front_of_a_cube_does_not_tint_it_in_a_figure(view, tmp_path, mode):
    from PIL import Image

    view.set_mesh(*_folded())
    g = Grid((-1.0, -0.5, -0.5), 1.0, (2, 1, 1))
    view.set_volume(np.array([3.0, 135.0]).reshape(2, 1, 1), g, threshold=1.0, mode=mode)
    view.set_camera_preset("+z")
    view.render()
    view.screenshot(tmp_path / "fig.png")
    img = np.asarray(Image.open(tmp_path / "fig.png").convert("RGB")).astype(int)
    px, top = _pixel(view, img, (0.5, 0.0, 0.5)), _bar_colour(view, 135.0)  # the peak cube, behind the fold
    assert np.abs(px - top).max() <= 12, (px, top)
    # the mesh is still drawn round the cubes (the frame), and the view's actors are as before
    assert np.abs(_pixel(view, img, (-2.0, 1.5, 0.0)) - 255).max() > 8
    actors = view.plotter.renderer.actors
    assert actors["mesh"].GetVisibility() and actors["volume"].GetVisibility()

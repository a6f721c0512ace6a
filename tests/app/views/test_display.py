"""What the 3-D view shows can be read: parallel accepted planes apart, an error map whose
zero is not black (pixels of real renders)."""

from __future__ import annotations

import numpy as np
import pyvista as pv

from app.views.scene import colors

W, H = 360, 280


def _square(x0, z):
    v = np.array([[x0, 0, z], [x0 + 1, 0, z], [x0 + 1, 1, z], [x0, 1, z]], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def _image(view) -> np.ndarray:
    view.render()
    return np.asarray(view.plotter.screenshot(None))[..., :3].astype(int)


def _main_colours(img, share=0.03) -> list:
    bg = np.array(pv.Color(colors.BACKGROUND).int_rgb)
    px = img.reshape(-1, 3)
    px = px[np.abs(px - bg).sum(1) > 30]
    cols, counts = np.unique(px, axis=0, return_counts=True)
    return [tuple(c) for c, n in zip(cols, counts) if n > share * len(px)]


def test_parallel_accepted_planes_are_told_apart(view):
    """The top and the bottom of a plate face the same way and were drawn in one colour, so
    the holes between them vanished; each primitive now has its own shade of its kind."""
    view.set_mesh(*_square(0.0, 0.0))
    view.set_layer_style("mesh", visible=False)
    view.set_accepted_spheres([], surfaces=[_square(0.0, 0.0), _square(1.5, -1.0)], surface_kinds=["plane", "plane"])
    view.set_camera_preset("+z")
    view.plotter.reset_camera(bounds=(0, 2.5, 0, 1, -1, 0))
    main = _main_colours(_image(view))
    assert len(main) == 2, main  # one colour before
    ds = view.layer_dataset("accepted")
    first, second = (tuple(c) for c in np.asarray(ds.cell_data["rgb"])[[0, 2]])
    assert first == colors.KIND_RGB["plane"] and second != first  # the first of a kind keeps its colour
    assert all(colors.shade(colors.KIND_RGB["plane"], j) != first for j in range(1, 50))


def test_the_error_map_draws_zero_light_not_black(view):
    s = pv.Icosphere(radius=1.0, nsub=3)
    v, f = np.asarray(s.points, float), np.asarray(s.regular_faces)
    d = np.zeros(len(v))
    d[0] = 0.5  # one vertex off the model; everything else exact
    view.set_mesh(v, f)
    view.set_error_map(v, f, d)
    view.set_layer_style("error", visible=True)
    view.set_layer_style("mesh", visible=False)
    view.set_camera_preset("+x")
    img = _image(view)
    centre = img[H // 2 - 10 : H // 2 + 10, int(W * 0.35) - 10 : int(W * 0.35) + 10]
    assert centre.mean() > 120, centre.mean()  # a black silhouette (inferno's 0) before

"""Off-screen figures: a :class:`~app.views.scene.view.SceneView` without a window (no Qt),
given its layers as keyword dicts, rendered once and written atomically."""

from __future__ import annotations

import numpy as np

from app.views.scene.screenshot import check_target
from app.views.scene.view import SceneView

#: Layer key of :func:`render_figure` -> the SceneView method its keyword dict is passed to.
_SETTERS = {
    "mesh": "set_mesh",
    "face_state": "set_face_state",
    "normals": "set_normals",
    "volume": "set_volume",
    "peak_cell": "set_peak_cell",
    "peaks": "set_peaks",
    "lines": "set_voting_lines",
    "candidate": "set_candidate_sphere",
    "accepted": "set_accepted_spheres",
    "error": "set_error_map",
}


def render_figure(
    path,
    layers: dict,
    *,
    size=(1200, 900),
    camera="isometric",
    styles=None,
    scale: int = 1,
    transparent: bool = False,
    scalar_bar: bool = True,
    legend: bool = False,
    show_scalar_bar: bool = True,
    protect=(),
) -> np.ndarray:
    """Render a figure off screen (no window, no Qt) and write it to ``path``.

    Parameters
    ----------
    path : str or Path or None
        Target image (.png, .svg, .pdf, .eps, .ps); ``None`` only returns the image.
    layers : dict
        Layer key -> keyword dict for the matching SceneView method, applied in this order:
        "mesh" (vertices, faces), "face_state" (hidden, highlighted), "normals" (centroids,
        normals, length), "volume" (votes, grid, threshold), "peak_cell" (grid, cell),
        "peaks" (centers, ranks), "lines" (points, directions, length), "candidate" (center,
        radius), "accepted" (spheres).
    size : (2,) int
        Window size in pixels; the image is ``size * scale``.
    camera : str or dict or None
        A preset name, a :meth:`SceneView.camera_state` dict, or None (fit after the mesh).
    styles : dict, optional
        Layer name -> keyword dict for :meth:`SceneView.set_layer_style`.

    Returns
    -------
    (h, w, 3 or 4) uint8
        The rendered image.
    """
    unknown = set(layers) - set(_SETTERS)
    if unknown:
        raise ValueError(f"unknown layer keys {sorted(unknown)}; expected some of {list(_SETTERS)}")
    if path is not None:
        check_target(path, protect)  # fail before the (slow) rendering
    view = SceneView(off_screen=True, window_size=tuple(int(v) for v in size))
    try:
        for key in _SETTERS:
            if key in layers:
                getattr(view, _SETTERS[key])(**layers[key])
        for layer, style in (styles or {}).items():
            view.set_layer_style(layer, **style)
        view.set_show_scalar_bar(show_scalar_bar)
        if isinstance(camera, str):
            view.set_camera_preset(camera)
        elif camera is not None:
            view.restore_camera(camera)
        return view.screenshot(
            path, scale=scale, transparent=transparent, scalar_bar=scalar_bar, legend=legend, protect=protect
        )
    finally:
        view.close()

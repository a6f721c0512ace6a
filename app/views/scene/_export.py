"""One image of a plotter with its overlays: PNG (raster, scaled) or SVG/PDF/EPS/PS (the 3-D
scene as one image under vector overlays, :mod:`app.views.scene.vector_export`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.views.scene.screenshot import VECTOR_SUFFIXES, atomic_path, write_image


def screenshot(
    plotter, overlays, path, *, scale: int, transparent: bool, scalar_bar: bool, entries: list, protect=()
) -> np.ndarray:
    """Write ``path`` (None: none) and return the 3-D image; see :meth:`SceneView.screenshot
    <app.views.scene.view.SceneView.screenshot>`. ``entries`` is the legend (empty: none)."""
    if isinstance(scale, bool) or int(scale) != scale or not 1 <= scale <= 4:
        raise ValueError(f"scale must be an integer 1..4, got {scale!r}")
    vector = path is not None and Path(path).suffix.lower() in VECTOR_SUFFIXES
    bars = [b for b in plotter.scalar_bars.values() if b.GetVisibility()]
    bar_info = overlays.bars() if scalar_bar else []
    for bar in bars if not scalar_bar else ():
        bar.SetVisibility(False)
    if entries:
        overlays.add_legend(entries)
    overlays.layout()
    if vector:  # overlays as vectors: the margin stays blank
        for a in bars + [overlays.legend] if overlays.legend is not None else bars:
            a.SetVisibility(False)
    sized = [a.prop for a in plotter.renderer.actors.values() if hasattr(a, "prop") and hasattr(a.prop, "point_size")]
    for prop in sized:  # pixel sizes would shrink in a scaled image
        prop.point_size, prop.line_width = prop.point_size * scale, prop.line_width * scale
    viewport = tuple(plotter.renderer.GetViewport())
    try:
        plotter.render()
        img = plotter.screenshot(None, transparent_background=bool(transparent), scale=int(scale))
        if vector:
            from app.views.scene import vector_export

            with atomic_path(path, protect) as tmp:
                vector_export.compose(tmp, img, scale=int(scale), viewport=viewport, bars=bar_info, legend=entries)
        elif path is not None:
            write_image(plotter, img, path, protect=protect)
    finally:
        for prop in sized:
            prop.point_size, prop.line_width = prop.point_size / scale, prop.line_width / scale
        for bar in bars:
            bar.SetVisibility(True)
        overlays.remove_legend()
        overlays.layout()
        plotter.render()  # the window shows the scene again
    return np.asarray(img)

"""One image of a plotter with its overlays: PNG (raster, scaled) or SVG/PDF/EPS/PS (the 3-D
scene as one image under vector overlays, :mod:`app.views.scene.vector_export`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.views.scene.screenshot import VECTOR_SUFFIXES, atomic_path, write_image

DEPTH_PEELS = 4  # layers of translucency sorted in an image written (see screenshot)


def screenshot(
    plotter,
    overlays,
    path,
    *,
    scale: int,
    transparent: bool,
    scalar_bar: bool,
    entries: list,
    protect=(),
    width: float | None = None,
    dpi: int = 300,
) -> np.ndarray:
    """Write ``path`` (None: none) and return the 3-D image; see :meth:`SceneView.screenshot
    <app.views.scene.view.SceneView.screenshot>`. ``entries`` is the legend (empty: none);
    ``width`` (inches) a figure of that physical size at ``dpi`` (:mod:`.physical`)."""
    if isinstance(scale, bool) or int(scale) != scale or not 1 <= scale <= 4:
        raise ValueError(f"scale must be an integer 1..4, got {scale!r}")
    if width is not None:
        if not 0.5 <= float(width) <= 40:
            raise ValueError(f"a figure width must be 0.5 to 40 inches, got {width!r}")
        if not 50 <= int(dpi) <= 2400:
            raise ValueError(f"dpi must be 50..2400, got {dpi!r}")
        x0, _, x1, _ = plotter.renderer.GetViewport()
        wanted = float(width) * int(dpi) / max((x1 - x0) * plotter.render_window.GetSize()[0], 1.0)
        scale = int(min(4, max(1, np.ceil(wanted - 1e-9))))  # the image's pixels for that dpi
    vector = path is not None and (width is not None or Path(path).suffix.lower() in VECTOR_SUFFIXES)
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
    # translucent layers sorted per pixel (depth peeling) in an image written, not on screen (a
    # cost per frame there): without it the see-through mesh's far side is blended over the
    # voted cubes inside it, which then show other colours than their bar's. Not on a plain
    # off-screen plotter: its window, made without alpha planes, then drops translucent layers
    peel = not getattr(plotter, "off_screen", False) and any(
        a.HasTranslucentPolygonalGeometry() for a in plotter.renderer.actors.values() if a.GetVisibility()
    )
    if peel:
        plotter.enable_depth_peeling(DEPTH_PEELS)
    try:
        plotter.render()
        img = _image(plotter, bool(transparent), int(scale))
        if vector and width is not None:
            from app.views.scene import physical

            with atomic_path(path, protect) as tmp:
                physical.write(
                    tmp, img, width=float(width), dpi=int(dpi), viewport=viewport, bars=bar_info, legend=entries
                )
        elif vector:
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
        if peel:
            plotter.disable_depth_peeling()
        plotter.render()  # the window shows the scene again
    return np.asarray(img)


def cutaway_meshes(plotter) -> list:
    """The mesh actors drawn cut away over the heat volume (their near side culled, see
    :func:`._actors.paint`): the see-through frame of the cubes inside."""
    found = (plotter.renderer.actors.get(name) for name in ("mesh", "mesh_lod"))
    return [a for a in found if a is not None and a.GetVisibility() and a.prop.culling == "front"]


def _shot_without(plotter, hidden: list, transparent: bool, scale: int) -> np.ndarray:
    """The plotter's image (float) with the actors ``hidden`` hidden, then shown again."""
    for a in hidden:
        a.SetVisibility(False)
    try:
        plotter.render()  # (a screenshot at scale 1 reads the last frame)
        return np.asarray(plotter.screenshot(None, transparent_background=transparent, scale=scale), float)
    finally:
        for a in hidden:
            a.SetVisibility(True)


def _image(plotter, transparent: bool, scale: int) -> np.ndarray:
    """The plotter's image; with a cut-away mesh, the mesh drawn first and everything else
    over it. Culling the mesh's near side leaves the back faces of its folds (a cow's ears,
    the neck, the eyes) in front of the cubes inside the head, and they tinted the cubes there
    in Fig. 3 (its specks): 3 % of the cubes' pixels moved by more than 40 levels. The frame is
    behind every cube, wherever it lies in depth."""
    under = cutaway_meshes(plotter)
    if not under:
        return np.asarray(plotter.screenshot(None, transparent_background=transparent, scale=scale))
    solid = [a for a in plotter.renderer.actors.values() if a.GetVisibility() and a not in under and a.IsA("vtkProp3D")]
    frame = _shot_without(plotter, solid, transparent, scale)
    top = _shot_without(plotter, under, True, scale)
    # ``top`` was blended over the background b: rgb = C + (1 - a) b, so over the frame F
    # it is C + (1 - a) F = rgb + (1 - a) (F - b)
    bg = np.asarray(plotter.background_color.int_rgb, float)
    alpha = top[..., 3:4] / 255.0
    rgb = top[..., :3] + (1.0 - alpha) * (frame[..., :3] - bg)
    out = [rgb]
    if frame.shape[-1] == 4:
        out.append(255.0 * (1.0 - (1.0 - alpha) * (1.0 - frame[..., 3:4] / 255.0)))
    return np.clip(np.rint(np.concatenate(out, axis=-1)), 0, 255).astype(np.uint8)

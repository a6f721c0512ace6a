"""Figure export, independent of Qt widgets: atomic image files, off-screen figures, window grabs.

Every file is written to a temporary name in the target's directory and then moved over the
target with ``os.replace``, so a reader never sees half an image, and no path given as
``protect`` (e.g. the input mesh) is ever written.
"""
from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np

#: Suffixes written by ``save_graphic`` (GL2PS): text is vector, the 3-D scene one raster image.
VECTOR_SUFFIXES = (".svg", ".pdf", ".eps", ".ps")
RASTER_SUFFIXES = (".png",)

#: Layer key of :func:`render_figure` -> the SceneView method its keyword dict is passed to.
_SETTERS = {"mesh": "set_mesh", "face_state": "set_face_state", "normals": "set_normals",
            "volume": "set_volume", "peak_cell": "set_peak_cell", "peaks": "set_peaks",
            "lines": "set_voting_lines", "candidate": "set_candidate_sphere",
            "accepted": "set_accepted_spheres", "error": "set_error_map"}


def check_target(path, protect=()) -> Path:
    """``path`` as a Path after checking it is a supported image and not protected.

    Raises
    ------
    ValueError
        The suffix is not .png/.svg/.pdf/.eps/.ps, or ``path`` is (or links to) a file in
        ``protect`` (a path or an iterable of paths).
    """
    path = Path(path)
    if path.suffix.lower() not in RASTER_SUFFIXES + VECTOR_SUFFIXES:
        raise ValueError(f"image path must end in one of {RASTER_SUFFIXES + VECTOR_SUFFIXES}, got {path}")
    if isinstance(protect, (str, os.PathLike)):
        protect = [protect]
    for other in protect or ():
        same = os.path.realpath(path) == os.path.realpath(other)
        if not same and path.exists() and os.path.exists(other):
            same = os.path.samefile(path, other)
        if same:
            raise ValueError(f"refusing to overwrite protected file {other}")
    return path


@contextlib.contextmanager
def atomic_path(path, protect=()) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); on success move it onto ``path``."""
    path = check_target(path, protect)
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.tmp{path.suffix}")
    try:
        yield tmp
        if not tmp.is_file():
            raise OSError(f"nothing was written for {path}")
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_image(plotter, img: np.ndarray, path, *, protect=()) -> Path:
    """Write ``img`` (PNG) or, for a vector suffix, ``plotter.save_graphic``; atomically."""
    with atomic_path(path, protect) as tmp:
        if tmp.suffix.lower() in VECTOR_SUFFIXES:
            plotter.save_graphic(str(tmp), raster=True, painter=True)
        else:
            from PIL import Image

            Image.fromarray(np.ascontiguousarray(img)).save(tmp, format="PNG")
    return Path(path)


def render_figure(path, layers: dict, *, size=(1200, 900), camera="isometric", styles=None,
                  scale: int = 1, transparent: bool = False, scalar_bar: bool = True,
                  legend: bool = False, show_scalar_bar: bool = True, protect=()) -> np.ndarray:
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
    from .scene_view import SceneView

    unknown = set(layers) - set(_SETTERS)
    if unknown:
        raise ValueError(f"unknown layer keys {sorted(unknown)}; expected some of {list(_SETTERS)}")
    if path is not None:
        check_target(path, protect)          # fail before the (slow) rendering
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
        return view.screenshot(path, scale=scale, transparent=transparent,
                               scalar_bar=scalar_bar, legend=legend, protect=protect)
    finally:
        view.close()


def grab_window(widget, path, *, protect=()) -> Path:
    """Save ``widget.grab()`` (the whole Qt window, 3-D view included) as a PNG, atomically.

    Render the view and let Qt process events first, or the grab shows the previous frame.
    """
    if Path(path).suffix.lower() != ".png":
        raise ValueError(f"window grabs are written as PNG, got {path}")
    with atomic_path(path, protect) as tmp:
        if not widget.grab().save(str(tmp), "PNG"):
            raise OSError(f"could not write {path}")
    return Path(path)

"""Image files, independent of Qt widgets: atomic writes, window grabs (off-screen figures:
:mod:`app.views.scene.figure`).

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

"""Figures by physical size: a page ``width`` wide (inches), text in points, the 3-D image
at ``dpi``, and margins only for what is drawn (the colour bars' strip, the legend's rows).

The screen's layout keeps a fifth of the window on the right for the colour bars and the
legend, and sizes their text in pixels; a journal wants a figure 3.5 in (a column) or 7 in
(a page) wide with 8-10 pt text whatever the pixels. Here the 3-D render (cropped to the
scene's viewport, then to what is drawn in it with :data:`TRIM` of blank around, so no
blank margin is kept) fills the width, a strip of
:data:`BAR_STRIP` inches on its right holds the colour bars when there are any, and the
legend goes below it in as many columns as its labels allow. PNG, PDF, SVG, EPS and PS
come from the same matplotlib figure (a PNG at ``dpi``, with that resolution recorded).

No Qt, no VTK: numpy arrays and matplotlib only.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import numpy as np

from app.views.scene import colors
from app.views.scene.vector_export import _rgb, rc

FONT = 8.0  #: points of every label, tick and title
BAR_STRIP = 0.9  #: inches right of the image for the colour bars (only when there are any)
EM = 0.62  #: DejaVu Sans: the width of an average character, in font sizes
BAR_WIDTH = 0.11  #: inches of a bar's colour strip
SWATCH = 0.22  #: inches of a legend swatch
ROW = 1.45 * FONT / 72.0  #: inches per legend row
PAD = 0.04  #: inches between the parts
TRIM = 0.02  #: blank kept around what is drawn, a fraction of its longer side
_UNITS = {"in": 1.0, "cm": 1 / 2.54, "mm": 1 / 25.4, "pt": 1 / 72.0}


def parse_width(text: str) -> float:
    """``"3.5in"``, ``"8.9cm"``, ``"89mm"``, ``"252pt"`` (or a bare number of inches) in
    inches; a ValueError names what was expected."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*(in|cm|mm|pt)?\s*", str(text))
    if not m:
        raise ValueError(f"a figure width is a length such as 3.5in, 8.9cm or 89mm, got {text!r}")
    inches = float(m.group(1)) * _UNITS[m.group(2) or "in"]
    if not 0.5 <= inches <= 40:
        raise ValueError(f"a figure width must be 0.5 to 40 inches, got {text!r}")
    return inches


def crop(image: np.ndarray, viewport) -> np.ndarray:
    """The columns and rows of ``image`` (the whole window) the 3-D scene is drawn in."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (float(v) for v in viewport)
    c0, c1 = int(round(x0 * w)), max(int(round(x1 * w)), int(round(x0 * w)) + 1)
    r0, r1 = int(round((1 - y1) * h)), max(int(round((1 - y0) * h)), int(round((1 - y1) * h)) + 1)
    return image[r0:r1, c0:c1]


def trim(image: np.ndarray, *, pad: float = TRIM) -> np.ndarray:
    """``image`` cut to the rows and columns holding anything but its background, with
    ``pad`` x the longer side of what is drawn of background kept around. The background is the corners'
    colour; with corners of different colours (the model reaches one) nothing is cut."""
    corners = image[[0, 0, -1, -1], [0, -1, 0, -1]].astype(np.int16)
    if np.ptp(corners, axis=0).max() > 2:
        return image
    ink = np.abs(image.astype(np.int16) - corners[0]).max(axis=-1) > 2
    if not ink.any():
        return image
    h, w = ink.shape
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    p = int(round(pad * max(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1)))
    return image[max(rows[0] - p, 0) : min(rows[-1] + p + 1, h), max(cols[0] - p, 0) : min(cols[-1] + p + 1, w)]


def figure(image: np.ndarray, *, width: float, viewport=(0.0, 0.0, 1.0, 1.0), bars=(), legend=()):
    """The matplotlib ``Figure`` of ``image`` (the window's render) ``width`` inches wide:
    the scene cropped from ``viewport`` and to what is drawn in it (:func:`trim`), ``bars``
    (``(title, lookup table or colormap name, (lo, hi), ticks)``) in a strip on its right,
    ``legend`` (``[label, colour or colours]``) in rows below it. Every text is
    :data:`FONT` points."""
    from matplotlib.figure import Figure

    scene = trim(crop(np.ascontiguousarray(image), viewport))
    strip = BAR_STRIP if bars else 0.0
    img_w = width - strip
    img_h = img_w * scene.shape[0] / max(scene.shape[1], 1)
    legend = list(legend)
    cols, rows, col_w = _legend_grid(legend, width)
    leg_h = rows * ROW + (PAD if rows else 0.0)
    height = img_h + leg_h
    fig = Figure(figsize=(width, height))
    ax = fig.add_axes((0, leg_h / height, img_w / width, img_h / height))
    ax.imshow(scene, interpolation="none", aspect="auto")
    ax.set_axis_off()
    for k, bar in enumerate(bars):
        _bar(
            fig, bar, k, len(bars), x=img_w / width, strip=strip / width, bottom=leg_h / height, top=1.0, height=height
        )
    for i, (label, color) in enumerate(legend):
        r, c = divmod(i, cols)
        _entry(fig, label, color, x=c * col_w / width, y=(leg_h - PAD - (r + 0.5) * ROW) / height, width=width)
    return fig


def write(path, image, *, width: float, dpi: int = 300, viewport=(0.0, 0.0, 1.0, 1.0), bars=(), legend=()) -> Path:
    """Write :func:`figure` to ``path`` (.png at ``dpi``, or .pdf/.svg/.eps/.ps)."""
    path = Path(path)
    with rc():
        fig = figure(image, width=width, viewport=viewport, bars=bars, legend=legend)
        transparent = image.shape[2] == 4
        fig.savefig(path, format=path.suffix[1:].lower(), dpi=int(dpi), transparent=transparent)
    return path


def _legend_grid(legend, width: float) -> tuple:
    """``(columns, rows, column width in inches)`` of the legend's entries."""
    if not legend:
        return 1, 0, width
    longest = max(len(str(label)) for label, _ in legend)
    col_w = SWATCH + 0.12 + EM * FONT / 72.0 * longest
    cols = max(1, min(len(legend), int(width // col_w)))
    return cols, -(-len(legend) // cols), width / cols


def _entry(fig, label: str, color, *, x: float, y: float, width: float) -> None:
    from matplotlib.patches import Rectangle

    cols = color if isinstance(color, list) else [color]
    sw, h = SWATCH / width, 0.7 * ROW / fig.get_figheight()
    for k, c in enumerate(cols):
        fig.add_artist(
            Rectangle(
                (x + 0.04 / width + sw * k / len(cols), y - h / 2),
                sw / len(cols),
                h,
                facecolor=_rgb(c),
                edgecolor="none",
                transform=fig.transFigure,
            )
        )
    fig.text(x + 0.08 / width + sw, y, label, va="center", ha="left", fontsize=FONT, color=colors.TEXT)


def _bar(fig, bar, k: int, n: int, *, x: float, strip: float, bottom: float, top: float, height: float) -> None:
    """Colour bar ``k`` of ``n`` in the strip right of the image: its title wrapped above it."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Colormap, ListedColormap, Normalize

    title, lut, (lo, hi), ticks = bar
    inset = 0.04 / fig.get_figwidth()  # figure fraction
    chars = int((BAR_STRIP - 0.08) / (EM * FONT / 72.0))
    lines = textwrap.wrap(str(title), chars) or [""]
    share = (top - bottom) / n
    half = 0.5 * FONT / 72.0 / height  # the end ticks' labels stand out of the bar by half a line
    title_h = (len(lines) * 1.25 * FONT / 72.0 + PAD) / height + half
    y1 = top - k * share - 0.5 * PAD / height
    y0 = y1 - share + PAD / height
    bax = fig.add_axes((x + inset, y0 + half, BAR_WIDTH / fig.get_figwidth(), y1 - y0 - title_h - half))
    cmap: Colormap
    if hasattr(lut, "values"):
        cmap = ListedColormap(np.asarray(lut.values, dtype=float)[:, :3] / 255.0)
    else:
        import matplotlib

        cmap = matplotlib.colormaps[lut]
    cb = fig.colorbar(ScalarMappable(norm=Normalize(lo, hi), cmap=cmap), cax=bax)
    ticks = list(ticks)
    if ticks:
        cb.set_ticks(ticks)
        integral = all(float(t).is_integer() for t in ticks)
        cb.set_ticklabels([f"{t:.0f}" if integral else f"{t:.3g}" for t in ticks])
    cb.solids.set_rasterized(False)
    cb.solids.set_edgecolor("face")
    cb.ax.tick_params(labelsize=FONT, length=2, pad=1.5, width=0.5)
    cb.outline.set_linewidth(0.5)
    fig.text(x + inset, y1, "\n".join(lines), va="top", ha="left", fontsize=FONT, color=colors.TEXT)

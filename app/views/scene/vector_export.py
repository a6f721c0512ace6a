"""Vector figures: the 3-D render as ONE image under vector overlays, composed by matplotlib.

GL2PS (``Plotter.save_graphic``) can only write VTK's 3-D props as a window-size raster and
its text in an unembedded base font. Here the 3-D image (already rendered at the scale
asked) is placed at 72 ppi per window pixel (``scale=2`` gives 144 ppi) and the colour bars,
their integer ticks, titles and the legend are drawn by matplotlib as vector paths and
text, with TrueType fonts embedded (``pdf.fonttype`` 42) in PDF/PS and text kept as text
(``svg.fonttype`` "none") in SVG. The overlays go in the right margin the 3-D view keeps
free (:data:`app.views.scene.view.MARGIN`), so they never cover the model.

No Qt, no VTK: numpy arrays and matplotlib only. :func:`rc` is the one set of font
settings, shared with :mod:`app.views.criterion_plot`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from app.views.scene import colors

if TYPE_CHECKING:
    from matplotlib.colors import Colormap
    from matplotlib.typing import RcKeyType

#: matplotlib settings of every vector export (fonts embedded as TrueType / text as text).
RC: dict[RcKeyType, Any] = {
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "svg.fonttype": "none",
    "font.family": "DejaVu Sans",
    "pdf.compression": 6,
    "svg.image_inline": True,
}
PPI = 72.0  # points per window pixel: the 3-D image's scale-1 resolution


def rc():
    """A ``matplotlib.rc_context`` with :data:`RC`."""
    import matplotlib

    return matplotlib.rc_context(RC)


def _rgb(c):
    import matplotlib.colors as mc

    return mc.to_rgb(c) if isinstance(c, str) else tuple(float(v) for v in c[:3])


def compose(
    path, image: np.ndarray, *, scale: int = 1, viewport=(0.0, 0.0, 1.0, 1.0), bars=(), legend=(), title: str = ""
) -> Path:
    """Write ``image`` ((h, w, 3|4) uint8, the whole window at some scale) with overlays.

    Parameters
    ----------
    path : str or Path
        .pdf, .svg, .eps or .ps (the format follows the suffix).
    scale : int
        The image is the window at ``scale`` x: it is placed at ``72 * scale`` ppi.
    viewport : (4,) float
        Window fractions (x0, y0, x1, y1) of the 3-D scene; overlays go right of ``x1``.
    bars : list of (title, lookup table, (lo, hi), ticks)
        Colour bars: ``lookup table`` is a ``pyvista.LookupTable`` (its ``values`` give the
        colours, so the bar shows exactly the colours drawn) or a matplotlib colormap name.
    legend : list of [label, colour or list of colours]
        Legend entries (a list of colours is a gradient swatch).
    """
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    path = Path(path)
    image = np.ascontiguousarray(image)
    h, w = image.shape[:2]
    x1 = float(viewport[2])
    with rc():
        # the figure is the window at scale 1, in points; the image keeps all its pixels
        fig = Figure(figsize=(w / scale / PPI, h / scale / PPI), dpi=PPI)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.imshow(image, interpolation="none", aspect="auto", extent=(0, 1, 0, 1))
        ax.set_axis_off()
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        fig_h_pt = fig.get_figheight() * 72.0
        top = 0.97
        if legend:
            n = len(legend)
            row = min(18.0 / fig_h_pt, 0.45 / n)
            lax = fig.add_axes((x1 + 0.01, top - row * n, 1.0 - x1 - 0.02, row * n))
            lax.set_axis_off()
            lax.set_xlim(0, 1)
            lax.set_ylim(n, 0)
            for i, (label, color) in enumerate(legend):
                cols = color if isinstance(color, list) else [color]
                for k, c in enumerate(cols):
                    lax.add_patch(
                        Rectangle(
                            (0.02 + 0.16 * k / len(cols), i + 0.2),
                            0.16 / len(cols),
                            0.6,
                            facecolor=_rgb(c),
                            edgecolor="none",
                        )
                    )
                lax.text(0.22, i + 0.5, label, va="center", ha="left", fontsize=8, color=colors.TEXT)
            top -= row * n + 0.05
        if bars:
            share = (top - 0.03) / len(bars)
            for k, (name, lut, (lo, hi), ticks) in enumerate(bars):
                y1 = top - k * share
                bax = fig.add_axes((x1 + 0.03, y1 - share + 0.04, 0.035, share - 0.12))
                cmap: Colormap
                if hasattr(lut, "values"):
                    vals = np.asarray(lut.values, dtype=float)[:, :3] / 255.0
                    cmap = ListedColormap(vals)
                else:
                    import matplotlib

                    cmap = matplotlib.colormaps[lut]
                from matplotlib.cm import ScalarMappable

                cb = fig.colorbar(ScalarMappable(norm=Normalize(lo, hi), cmap=cmap), cax=bax)
                ticks = list(ticks) or None
                if ticks:
                    cb.set_ticks(ticks)
                    integral = all(float(t).is_integer() for t in ticks)
                    cb.set_ticklabels([f"{t:.0f}" if integral else f"{t:.3g}" for t in ticks])
                solids = cb.solids
                assert solids is not None  # drawn by fig.colorbar (a ScalarMappable's colours)
                solids.set_rasterized(False)  # a vector gradient, not a 72-ppi image
                solids.set_edgecolor("face")
                cb.ax.tick_params(labelsize=8)
                cb.outline.set_linewidth(0.5)
                bax.set_title(name, fontsize=9, pad=8, loc="left")
        if title:
            fig.text(0.02, 0.98, title, va="top", fontsize=9)
        fig.savefig(path, format=path.suffix[1:].lower(), dpi=PPI, transparent=image.shape[2] == 4)
    return path

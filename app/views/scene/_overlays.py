"""The 2-D overlays of the 3-D view: colour bars and legend, in a right margin of their own.

:class:`Overlays` owns the margin renderer (the model is fitted into the rest of the window,
:data:`MARGIN`), the colour bars' placement and the legend actor while one is shown. The view
tells it which colormapped actors are shown (:meth:`Overlays.sync`); it draws no layer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np
import pyvista as pv

from app.views.scene import colors, geometry

if TYPE_CHECKING:
    from vtkmodules.vtkRenderingAnnotation import vtkLegendBoxActor
    from vtkmodules.vtkRenderingCore import vtkProp

BARS = {"volume": "votes", "error": "distance, % of diagonal"}  # layer -> title of its colour bar
MARGIN = 0.2  # window fraction kept on the right for bars + legend
LABEL_FONT = 12  # points of a bar's tick labels (the title: 14)
LABEL_PITCH = 1.4  # a label's height with its gap to the next, in font sizes
STRIP = 0.8  # the share of a bar's box its colour strip spans (the title takes the rest)


class Overlays:
    """Colour bars and legend of one plotter."""

    def __init__(self, plotter) -> None:
        from vtkmodules.vtkRenderingCore import vtkRenderer

        self.plotter = plotter
        self.margin = vtkRenderer()  # colour bars and legend: never over the model
        self.margin.SetViewport(1.0 - MARGIN, 0.0, 1.0, 1.0)
        self.margin.SetBackground(pv.Color(colors.BACKGROUND).float_rgb)
        self.margin.InteractiveOff()
        self.margin.DrawOff()
        plotter.render_window.AddRenderer(self.margin)
        self.legend: vtkLegendBoxActor | None = None  # the legend actor while shown
        self.show_bar = True  # the colour bars are wanted
        self.volume_ticks: list = []  # integer ticks of the "votes" bar
        self.wanted: dict = {}  # bar title -> its ticks before spacing (:meth:`set_ticks`)
        self.bar_luts: dict = {}  # bar title -> the opaque lookup table it shows (else its actor's)

    def boxes(self) -> list:
        """``(name, (x0, y0, x1, y1))`` in window pixels (origin bottom left) of every shown
        overlay: colour bars and legend. They all lie in the right margin."""
        w, h = self.plotter.render_window.GetSize()
        out = [
            (name, _box(bar, self.margin, w, h))
            for name, bar in self.plotter.scalar_bars.items()
            if bar.GetVisibility()
        ]
        if self.legend is not None:
            out.append(("legend", _box(self.legend, self.margin, w, h)))
        return out

    def add_legend(self, entries) -> None:
        self.legend = legend = geometry.legend(entries)
        self.margin.AddViewProp(legend)
        legend.GetPositionCoordinate().SetViewport(self.margin)

    def remove_legend(self) -> None:
        if self.legend is not None:
            self.margin.RemoveViewProp(self.legend)
            self.legend = None

    def layout(self) -> None:
        """Stack the legend and the bars in the right margin; the scene gets the rest."""
        items = ([("legend", self.legend)] if self.legend is not None else []) + [
            (n, b) for n, b in self.plotter.scalar_bars.items() if b.GetVisibility()
        ]
        on = bool(items)
        self.margin.SetDraw(on)
        self.plotter.renderer.SetViewport(0.0, 0.0, 1.0 - MARGIN if on else 1.0, 1.0)
        if not on:
            return
        top = 0.97
        if self.legend is not None:
            n = self.legend.GetNumberOfEntries()
            height = min(0.055 * n + 0.02, 0.5)
            self.legend.SetPosition(0.04, top - height)
            self.legend.SetPosition2(0.94, height)
            top -= height + 0.04
        bars = [b for n, b in items if n != "legend"]
        if not bars:
            return
        share = (top - 0.03) / len(bars)
        for k, bar in enumerate(bars):
            y1 = top - k * share
            bar.SetPosition(0.08, y1 - share + 0.03)
            bar.SetPosition2(0.5, share - 0.12)  # the title sits above the bar, clear of the top tick
        for title, bar in self.plotter.scalar_bars.items():
            self._space(title, bar)

    def set_ticks(self, title: str, ticks) -> None:
        """The ticks wanted on bar ``title``; it shows those its height can hold apart."""
        self.wanted[title] = list(ticks)
        if title in self.plotter.scalar_bars:
            self._space(title, self.plotter.scalar_bars[title])

    def _space(self, title: str, bar) -> None:
        """Set the bar's labels: the wanted ticks, no two closer than a label's height in the
        pixels the bar now spans (both ends always shown)."""
        lo, hi = bar.GetLookupTable().GetRange()
        ticks = self.wanted.get(title)
        if ticks is None or not hi > lo:
            return
        _, h = self.plotter.render_window.GetSize()
        _, vy0, _, vy1 = self.margin.GetViewport()
        strip = max(STRIP * bar.GetPosition2()[1] * (vy1 - vy0) * h, 1.0)  # pixels of the colour strip
        gap = (hi - lo) * LABEL_PITCH * LABEL_FONT / strip
        geometry.set_bar_ticks(bar, geometry.spaced_ticks(ticks, lo, hi, gap))

    def sync(self, shown: dict, *, rebuild: bool = False) -> None:
        """The "votes" ("distance") bar exists iff the volume (error) layer is shown through
        its colormap and wanted; ``shown`` maps each layer of :data:`BARS` to its ``(actor or
        None, style)``; ``rebuild`` ties the bars to new actors. Bars live in the right margin
        (a renderer of their own), the model is fitted into the rest."""
        plotter = self.plotter
        live = list(plotter.scalar_bars.values())
        props = self.margin.GetViewProps()
        # a vtkPropCollection: its items are props (GetItemAsObject is typed as vtkCollection's)
        for stale in [cast("vtkProp", props.GetItemAsObject(i)) for i in range(props.GetNumberOfItems())]:
            if stale is not self.legend and not any(stale is b for b in live):
                self.margin.RemoveViewProp(stale)  # pyvista dropped it with its old actor
        for layer, title in BARS.items():
            actor, style = shown[layer]
            want = self.show_bar and actor is not None and style.visible and style.color is None
            have = title in plotter.scalar_bars
            if have and (rebuild or not want):
                self.margin.RemoveViewProp(plotter.scalar_bars[title])
                plotter.remove_scalar_bar(title, render=False)
                have = False
            if want and not have:
                bar = plotter.add_scalar_bar(
                    title,
                    mapper=actor.mapper,
                    color=colors.TEXT,
                    vertical=True,
                    fmt="%.0f" if layer == "volume" else "%.3g",
                    render=False,
                )
                plotter.renderer.remove_actor(bar, reset_camera=False, render=False)
                if title in self.bar_luts:
                    bar.SetLookupTable(self.bar_luts[title])
                self.margin.AddViewProp(bar)
                bar.GetPositionCoordinate().SetViewport(self.margin)
                bar.SetVerticalTitleSeparation(6)
                bar.SetTextPad(3)
                bar.UnconstrainedFontSizeOn()
                bar.GetTitleTextProperty().SetFontSize(14)
                bar.GetLabelTextProperty().SetFontSize(LABEL_FONT)
                bar.SetTitleRatio(0.5)
                ticks = self.volume_ticks if layer == "volume" else geometry.nice_ticks(*actor.mapper.scalar_range)
                self.wanted[title] = ticks
        self.layout()

    def bar_ticks(self, title: str) -> list:
        """Tick values of the colour bar ``title`` ("votes": integers)."""
        arr = self.plotter.scalar_bars[title].GetCustomLabels()
        return [arr.GetValue(i) for i in range(arr.GetNumberOfTuples())] if arr is not None else []

    def bars(self) -> list:
        """``[(title, lookup table, (lo, hi), ticks)]`` of the shown colour bars."""
        out = []
        for title, bar in self.plotter.scalar_bars.items():
            if bar.GetVisibility():
                lut = bar.GetLookupTable()
                out.append(
                    (
                        title,
                        pv.LookupTable(lut) if not isinstance(lut, pv.LookupTable) else lut,
                        tuple(lut.GetRange()),
                        self.bar_ticks(title),
                    )
                )
        return out


def legend_entries(layers, *, candidate_kind: str, accepted_kinds, highlighted: bool) -> list:
    """[label, colour or list of colours] of every visible, non-empty layer of ``layers``
    (``(name, actor or None, style)`` in drawing order): colormapped layers show the colours
    drawn (peaks: rank 0..n; accepted: one entry per kind); ``highlighted`` adds the mesh's
    highlighted faces."""
    import matplotlib

    out = []
    for layer, actor, style in layers:
        if actor is None or not style.visible:
            continue
        color = style.color
        label = colors.layer_label(layer, candidate_kind)
        if layer == "accepted" and color is None:
            out += [[f"accepted {colors.kind_name(k, 2)}", colors.KIND_COLORS[k]] for k in accepted_kinds]
            continue
        if color is None:
            if layer == "peaks":
                lut, rng = actor.mapper.lookup_table, actor.mapper.scalar_range
                color = [lut.map_value(v)[:3] for v in np.linspace(rng[0], rng[1], 5)]
                color = [tuple(c / 255.0 for c in rgb) if max(rgb) > 1 else rgb for rgb in color]
                label = "peaks (rank 1 → n)"
            elif layer == "volume":
                color = colors.volume_colors(5)
            else:
                color = [matplotlib.colormaps[colors.ERROR_CMAP](t)[:3] for t in np.linspace(0, 1, 5)]
        out.append([label, color])
        if layer == "mesh" and highlighted:
            out.append(["highlighted faces", colors.HIGHLIGHT])
    return out


def _box(actor2d, renderer, w: int, h: int) -> tuple:
    """Window-pixel box of a 2-D actor placed in ``renderer``'s normalized viewport."""
    vx0, vy0, vx1, vy1 = renderer.GetViewport()
    (px, py), (sx, sy) = actor2d.GetPosition(), actor2d.GetPosition2()
    x0, y0 = (vx0 + px * (vx1 - vx0)) * w, (vy0 + py * (vy1 - vy0)) * h
    return (x0, y0, x0 + sx * (vx1 - vx0) * w, y0 + sy * (vy1 - vy0) * h)

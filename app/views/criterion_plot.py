"""The paper's radius criterion of the current peak: F_A, F_B and F_A − F_B against r.

Draws ``state.curve`` (the ``houghcore.detectors.radius.RadiusCurve`` of the current sphere candidate)
on a matplotlib QtAgg canvas, with its two radii named apart: the criterion's maximum (about
the peak cube's centre) and the fitted sphere's (centre and radius refined on the faces),
the legend beside the axes and the x-axis near the peak (:func:`x_range`). Other kinds have
no such criterion: the panel says so, with no empty axes. The figure is saved as PNG/SVG/PDF by
:meth:`CriterionPlot.save` (``Figure.savefig``, atomically, fonts embedded as in :mod:`app.views.scene.vector_export`).

matplotlib (half a second of imports) is not needed for the first frame: the canvas is made
when it is first needed (:meth:`CriterionPlot.materialize`): just after the first candidates
are drawn (a radius curve or the list of another kind: the next turn of the event loop, so
the 3-D view and the list show them first), when ``figure``, ``canvas`` or ``ax`` is first
read (saving, tests) or when the window is grabbed. Until then a label says what the empty
plot would say ("no peak", "fitting…").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from qtpy.QtCore import Qt, QTimer
from qtpy.QtWidgets import QLabel, QSizePolicy, QVBoxLayout, QWidget

from app.model.primitives import from_peaks
from app.views.viewbase import StateView

if TYPE_CHECKING:  # matplotlib is imported when the canvas is made (materialize)
    from matplotlib.axes import Axes
    from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
    from matplotlib.figure import Figure
    from matplotlib.legend import Legend

COLORS = {"fa": "#1e88e5", "fb": "#e53935", "score": "#000000", "fitted": "#2e7d32"}
MIN_HEIGHT = 160
#: The plot follows the 3-D view: it is redrawn this long after the candidate changed (the
#: changes of a held key coalesce). Drawn at once, its artists (ax.clear, the curves) came
#: before the view's frame, and its draw (0.27 s of constrained layout on the cow) before the
#: window showed that frame: a peak step seen from outside took 0.40 s, the frame 0.20 s.
REDRAW_MS = 120
SPAN = 2.5  #: the x-axis ends at this many times the larger of the two radii (or the curve's end)


def x_range(curve, fitted: float) -> tuple[float, float]:
    """The radii plotted: from 0 to :data:`SPAN` times the larger of the criterion's maximum
    and the fitted radius, or to the curve's last radius if that comes first (the curve runs
    to the farthest face, r = 10 on the cow for a peak at 0.4: the peak was in its first 5 %)."""
    top = float(curve.radii[-1]) if len(curve.radii) else 1.0
    return 0.0, min(top, SPAN * max(float(curve.radius), fitted)) or 1.0


class CriterionPlot(QWidget, StateView):
    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self._figure: Figure | None = None  # the three made by materialize
        self._canvas: FigureCanvasQTAgg | None = None
        self._ax: Axes | None = None
        self._lay = QVBoxLayout(self)
        self._lay.setContentsMargins(0, 0, 0, 0)
        self._placeholder: QLabel | None = QLabel(self)  # until the canvas exists (materialize)
        self._placeholder.setObjectName("criterion_placeholder")
        self._placeholder.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self._placeholder.setStyleSheet("color: #666666;")
        self._placeholder.setMinimumHeight(MIN_HEIGHT)
        self._placeholder.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self._lay.addWidget(self._placeholder)
        self.shown = None  # the RadiusCurve drawn (None: empty plot)
        self._fit = None  # the candidate of the last redraw
        self._legend: Legend | None = None  # the figure legend, beside the axes
        self._soon = False  # materialize is due at the next turn of the event loop
        self._due = QTimer(self)  # the redraw, once the 3-D view has shown the change (REDRAW_MS)
        self._due.setSingleShot(True)
        self._due.setInterval(REDRAW_MS)
        self._due.timeout.connect(lambda: self._draw(self._fit))
        self.bind("candidate", self._redraw)
        self.bind("peaks", self._redraw_pending, now=False)

    # -- the matplotlib canvas, made on first use -------------------------------------------
    def materialized(self) -> bool:
        """Whether the matplotlib canvas exists (see :meth:`materialize`)."""
        return self._canvas is not None

    def materialize(self) -> None:
        """Make the matplotlib figure and canvas (once) and draw the current state on it."""
        if self._canvas is not None:
            return
        import matplotlib

        matplotlib.use("QtAgg")
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
        from matplotlib.figure import Figure

        placeholder = self._placeholder
        assert placeholder is not None  # shown until the canvas exists
        self._figure = figure = Figure(figsize=(4.0, 2.8), dpi=100, layout="constrained")
        canvas = FigureCanvasQTAgg(figure)
        canvas.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        canvas.setMinimumHeight(MIN_HEIGHT)
        self._ax = figure.add_subplot(1, 1, 1)
        self._canvas = canvas
        self._lay.replaceWidget(placeholder, canvas)
        placeholder.hide()
        placeholder.deleteLater()
        self._placeholder = None
        self._draw(self._fit)

    # read, the plot is made and drawn as the state is now (a redraw due is done first)
    @property
    def figure(self) -> Figure:
        self.materialize()
        self._flush()
        assert self._figure is not None
        return self._figure

    @property
    def canvas(self) -> FigureCanvasQTAgg:
        self.materialize()
        self._flush()
        assert self._canvas is not None
        return self._canvas

    @property
    def ax(self) -> Axes:
        self.materialize()
        self._flush()
        assert self._ax is not None
        return self._ax

    def redraw_due(self) -> bool:
        """Whether the plot waits to follow a change of the candidate (:data:`REDRAW_MS`)."""
        return self._due.isActive()

    def _flush(self) -> None:
        if self._due.isActive():
            self._due.stop()
            self._draw(self._fit)

    def placeholder_text(self) -> str:
        """What the label says while there is no canvas ("" once the canvas exists)."""
        return self._placeholder.text() if self._placeholder is not None else ""

    # -- state -> plot ------------------------------------------------------------------
    def _redraw_pending(self, peaks) -> None:
        if self.shown is None:  # "fitting…" may have become "no sphere"; the first candidates ask for the canvas
            self._redraw(self.state.candidate)

    def _redraw(self, fit) -> None:
        self._fit = fit
        curve = self.state.curve if fit is not None else None  # cylinders and planes have none
        self.shown = curve
        if self._canvas is None:  # what the plot will say, until it exists
            assert self._placeholder is not None  # shown until the canvas exists
            self._placeholder.setText(self._why())
            if curve is not None or self.state.peaks:
                self._materialize_soon()
            return
        self._due.start()  # after the 3-D view's frame (REDRAW_MS)

    def _materialize_soon(self) -> None:
        """The canvas (and its matplotlib imports, 0.5 s) once the candidates that asked for
        it are on screen: made while they were drawn, it delayed them by as much."""
        if not self._soon:
            self._soon = True
            QTimer.singleShot(0, self, self.materialize)

    def _why(self) -> str:
        row = self.state.current_peak
        return (
            "no peak"
            if row is None
            else f"No radius criterion for a {row.kind}:\nthe F_A / F_B curve is the sphere detector's"
            if not from_peaks(row.kind)
            else ("fitting…" if row.status == "pending" else "no sphere at this peak")
        )

    def _draw(self, fit) -> None:
        ax, figure, canvas = self._ax, self._figure, self._canvas
        assert ax is not None and figure is not None and canvas is not None  # drawn once materialized
        ax.clear()
        if self._legend is not None:
            self._legend.remove()
            self._legend = None
        curve = self.shown
        if curve is None:  # no curve to plot: say so, with no empty axes
            ax.set_axis_off()
            ax.text(0.5, 0.5, self._why(), ha="center", va="center", transform=ax.transAxes, color="0.4", wrap=True)
            canvas.draw_idle()
            return
        ax.set_axis_on()
        ax.set_xlabel("r (about the peak cube's centre)", fontsize=8)
        ax.set_ylabel("faces")
        fitted = float(fit.primitive.radius)
        ax.plot(curve.radii, curve.fa, color=COLORS["fa"], label="$F_A$ (lines hit C)")
        ax.plot(curve.radii, curve.fb, color=COLORS["fb"], label="$F_B$ (lines miss C)")
        ax.plot(curve.radii, curve.score, color=COLORS["score"], lw=1.6, label="$F_A - F_B$")
        ax.axvline(curve.radius, color="0.35", ls="--", lw=1, label=f"criterion max, r = {curve.radius:.4g}")
        ax.axvline(fitted, color=COLORS["fitted"], ls=":", lw=1.4, label=f"fitted sphere, r = {fitted:.4g}")
        ax.plot([curve.radius], [curve.best_score], "o", color=COLORS["score"], ms=5)
        ax.axhline(0, color="0.8", lw=0.8)
        lo, hi = x_range(curve, fitted)
        ax.set_xlim(lo, hi)
        seen = np.asarray(curve.radii) <= hi  # the y-axis fits the curves as far as they are shown
        if seen.any():
            ys = np.concatenate([np.asarray(v)[seen] for v in (curve.fa, curve.fb, curve.score)] + [[0.0]])
            pad = 0.06 * (float(ys.max() - ys.min()) or 1.0)
            ax.set_ylim(float(ys.min()) - pad, float(ys.max()) + pad)
        # below the axes, never over the curves (the figure's constrained layout makes room)
        self._legend = figure.legend(
            *ax.get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=7, frameon=False
        )
        rank = self.state.peak_index + 1
        ax.set_title(f"peak {rank}: sphere r = {fitted:.4g} (fitted), {len(fit.faces):,} faces", fontsize=9)
        canvas.draw_idle()

    def save(self, path, *, dpi: int = 200, transparent: bool = False, protect=()) -> None:
        """Write the plot; the format follows the extension (png, svg, pdf).

        Atomically (a temporary file beside ``path``, then ``os.replace``), never over a
        ``protect`` path such as the input mesh (:func:`app.views.scene.screenshot.atomic_path`).
        """
        from app.views.scene.screenshot import atomic_path
        from app.views.scene.vector_export import rc

        figure = self.figure  # made now if it was not yet
        try:
            with atomic_path(path, protect) as tmp, rc():  # TrueType fonts embedded, text as text
                figure.savefig(tmp, dpi=dpi, transparent=transparent, format=tmp.suffix[1:].lower())
        finally:
            # FigureCanvasQTAgg.print_figure leaves its "draw pending" flag set for the next
            # paint event but asks for none, and draw_idle() does nothing while the flag is
            # set: the plot on screen froze until something else repainted it (after a save
            # dialog, nothing did). Asking for that paint event draws the pending frame.
            self.canvas.update()

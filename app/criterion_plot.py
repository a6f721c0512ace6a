"""The paper's radius criterion of the current peak: F_A, F_B and F_A − F_B against r.

Draws ``state.curve`` (the ``houghcore.detectors.sphere.RadiusCurve`` of the current sphere candidate) on a matplotlib QtAgg
canvas, with the chosen radius marked. The figure is saved as PNG/SVG/PDF by
:meth:`CriterionPlot.save` (``Figure.savefig``, atomically, fonts embedded as in :mod:`app.vector_export`).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("QtAgg")

from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from qtpy.QtWidgets import QSizePolicy, QVBoxLayout, QWidget  # noqa: E402

from .viewbase import StateView  # noqa: E402

COLORS = {"fa": "#1e88e5", "fb": "#e53935", "score": "#000000"}


class CriterionPlot(QWidget, StateView):
    def __init__(self, state, parent=None) -> None:
        super().__init__(parent)
        self.state = state
        self.figure = Figure(figsize=(4.0, 2.8), dpi=100, layout="constrained")
        self.canvas = FigureCanvasQTAgg(self.figure)
        self.canvas.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.canvas.setMinimumHeight(160)
        self.ax = self.figure.add_subplot(1, 1, 1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.canvas)
        self.shown = None           # the RadiusCurve drawn (None: empty plot)
        self.bind("candidate", self._redraw)
        self.bind("peaks", self._redraw_pending, now=False)

    def _redraw_pending(self, peaks) -> None:
        if self.shown is None:          # "fitting…" may have become "no sphere"
            self._redraw(self.state.candidate)

    def _redraw(self, fit) -> None:
        ax = self.ax
        ax.clear()
        ax.set_xlabel("radius r")
        ax.set_ylabel("faces")
        curve = self.state.curve if fit is not None else None   # cylinders and planes have none
        self.shown = curve
        if curve is None:
            row = self.state.current_peak
            why = ("no peak" if row is None else f"no radius criterion for a {row.kind}" if row.kind != "sphere"
                   else ("fitting…" if row.status == "pending" else "no sphere at this peak"))
            ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes, color="0.4")
            ax.set_title("radius criterion")
        else:
            ax.plot(curve.radii, curve.fa, color=COLORS["fa"], label="$F_A$ (lines hit C)")
            ax.plot(curve.radii, curve.fb, color=COLORS["fb"], label="$F_B$ (lines miss C)")
            ax.plot(curve.radii, curve.score, color=COLORS["score"], lw=1.6, label="$F_A - F_B$")
            ax.axvline(curve.radius, color="0.35", ls="--", lw=1)
            ax.plot([curve.radius], [curve.best_score], "o", color=COLORS["score"], ms=5)
            ax.annotate(f"chosen r = {curve.radius:.4g}", (curve.radius, curve.best_score), xytext=(6, 6),
                        textcoords="offset points", fontsize=8)
            ax.axhline(0, color="0.8", lw=0.8)
            ax.legend(fontsize=7, loc="best", frameon=False)
            rank = self.state.peak_index + 1
            ax.set_title(f"peak {rank}: sphere r = {fit.primitive.radius:.4g}, {len(fit.faces):,} faces",
                         fontsize=9)
        self.canvas.draw_idle()

    def save(self, path, *, dpi: int = 200, transparent: bool = False, protect=()) -> None:
        """Write the plot; the format follows the extension (png, svg, pdf).

        Atomically (a temporary file beside ``path``, then ``os.replace``), never over a
        ``protect`` path such as the input mesh (:func:`app.screenshot.atomic_path`).
        """
        from .screenshot import atomic_path
        from .vector_export import rc

        with atomic_path(path, protect) as tmp, rc():     # TrueType fonts embedded, text as text
            self.figure.savefig(tmp, dpi=dpi, transparent=transparent, format=tmp.suffix[1:].lower())
        self.canvas.draw_idle()                            # the on-screen canvas keeps redrawing

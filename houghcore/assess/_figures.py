"""The figure canvas of the report and the rate-distortion curve: matplotlib's Agg, no GUI.

matplotlib is an optional dependency of the core (the ``plot`` extra): without it, drawing a
figure is a one-line error, and everything else runs.
"""

from __future__ import annotations


def agg_figure(width: float, height: float, dpi: int = 100):
    """A matplotlib ``Figure`` of ``width x height`` inches on an Agg canvas.

    Raises ValueError (one line, no traceback at the command line) when matplotlib is absent.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise ValueError("drawing figures needs matplotlib: pip install 'hough-simplify[plot]'") from None
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig

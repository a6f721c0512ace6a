"""How each layer of the 3-D view is drawn (:class:`LayerStyle`) and the default of each
(:data:`DEFAULT_STYLES`, in drawing order): part of the state, so it is here with the model;
the rest of the palette is :mod:`app.views.scene.colors`."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LayerStyle:
    """How one layer is drawn: ``color=None`` means "through the layer's colormap"."""

    visible: bool = True
    color: str | None = None
    opacity: float = 1.0


#: Layer name -> default style. The order is the drawing/legend order of the layers.
DEFAULT_STYLES: dict[str, LayerStyle] = {
    "mesh": LayerStyle(color="#a7c7e7"),  # light blue, as in the paper
    "normals": LayerStyle(color="#3c3c3c"),
    "volume": LayerStyle(color=None),  # heat volume: its LUT sets the opacity
    "peak_cell": LayerStyle(color="#000000"),
    "peaks": LayerStyle(color=None),  # by rank, PEAKS_CMAP
    "lines": LayerStyle(color="#7b1fa2"),
    "candidate": LayerStyle(color="#ff8c00", opacity=0.35),  # translucent orange
    "accepted": LayerStyle(color=None),  # opaque, by kind (KIND_COLORS)
    "error": LayerStyle(color=None),  # distance heat map, ERROR_CMAP
}

#: The layers drawn through a colormap (the accepted primitives: by kind) when their colour is None.
COLORMAPPED = ("volume", "peaks", "error", "accepted")

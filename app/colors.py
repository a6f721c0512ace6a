"""The default look of the 3-D view: layer colours, opacities and colormaps.

One place to change the palette. Colours are hex strings (anything pyvista's ``Color`` takes
is accepted by :meth:`app.scene_view.SceneView.set_layer_style`). A layer whose default
``color`` is ``None`` is coloured through its colormap (``volume`` by votes, ``peaks`` by rank,
``error`` by the distance to the simplified model).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LayerStyle:
    """How one layer is drawn: ``color=None`` means "through the layer's colormap"."""

    visible: bool = True
    color: str | None = None
    opacity: float = 1.0


#: Window background (white, like the paper's figures) and 2-D text (scalar bar, legend).
BACKGROUND = "#ffffff"
TEXT = "#000000"

#: Colour of the candidate sphere's faces in the mesh layer.
HIGHLIGHT = "#d81b60"

#: Colormaps: votes of the accumulator cubes; peak rank (rank 0, the most salient, is red).
VOLUME_CMAP = "YlOrRd"
PEAKS_CMAP = "coolwarm_r"
#: Colormap of the distance from the original mesh to the simplified model (0 is dark).
ERROR_CMAP = "inferno"

#: Layer name -> default style. The order is the drawing/legend order of the layers.
DEFAULT_STYLES: dict[str, LayerStyle] = {
    "mesh": LayerStyle(color="#a7c7e7"),                    # light blue, as in the paper
    "normals": LayerStyle(color="#3c3c3c"),
    "volume": LayerStyle(color=None, opacity=0.35),         # heat volume, VOLUME_CMAP
    "peak_cell": LayerStyle(color="#000000"),
    "peaks": LayerStyle(color=None),                        # by rank, PEAKS_CMAP
    "lines": LayerStyle(color="#7b1fa2"),
    "candidate": LayerStyle(color="#ff8c00", opacity=0.35),  # translucent orange
    "accepted": LayerStyle(color="#2ca02c"),                # opaque green, as in Fig. 4
    "error": LayerStyle(color=None),                        # distance heat map, ERROR_CMAP
}

#: Display name of each layer (legend entries).
LABELS: dict[str, str] = {
    "mesh": "mesh", "normals": "normals", "volume": "votes", "peak_cell": "peak cube",
    "peaks": "peaks", "lines": "voting lines", "candidate": "candidate sphere",
    "accepted": "accepted spheres", "error": "distance to model",
}

"""The display settings of the 3-D view (layer styles, normals, heat volume, colour bar, up
axis), coalesced while a slider is dragged, and the level-of-detail copy of a large mesh
drawn while the user interacts. Collaborators of :class:`app.controllers.controller.Controller`."""

from __future__ import annotations

import numpy as np
from qtpy.QtCore import QTimer

from app.controllers import jobs
from app.model.styles import COLORMAPPED

DRAW_MS = 40  # display knobs (threshold, normals length, styles) coalesce for this long
IDLE_MS = 400  # the full mesh is drawn again after this long without input or work


def style_kwargs(layer: str, style) -> dict:
    """``set_layer_style`` keywords; a colour of None means the layer's colormap."""
    color = style.color if style.color is not None else ("colormap" if layer in COLORMAPPED else None)
    return {"visible": style.visible, "color": color, "opacity": style.opacity}


class Lod:
    """The level-of-detail copy: drawn on input that changes the frame, the full mesh again
    once ``busy()`` (input or work under way) is False for :data:`IDLE_MS`."""

    def __init__(self, ctx, busy, *, faces: int, target: int, parent=None) -> None:
        self.ctx, self._busy = ctx, busy
        self.faces, self.target = int(faces), int(target)  # meshes with more faces get a copy of ``target``
        self.timer = QTimer(parent)  # back to the full mesh once idle
        self.timer.setSingleShot(True)
        self.timer.setInterval(IDLE_MS)
        self.timer.timeout.connect(self.settle)
        ctx.opening.connect(lambda opened: self.timer.stop())
        ctx.opened.connect(self._on_opened, priority=-1)  # after the user's work is asked for

    def _on_opened(self, opened) -> None:
        """A large mesh: its level-of-detail copy, made in the background."""
        mesh = opened.loaded.mesh
        if mesh.n_faces > self.faces:
            from app.controllers.workers import JobKind

            self.ctx.runner.submit(
                JobKind.LOD,
                jobs.lod_mesh,
                mesh.vertices,
                mesh.faces,
                self.target,
                label="Simplifying the display copy",
                on_done=lambda vf, m=mesh: self.on_lod(m, vf),
                on_error=self.ctx.fail,
            )

    def on_lod(self, mesh, vf) -> None:
        if self.ctx.loaded is not None and self.ctx.loaded.mesh is mesh:
            self.ctx.scene.set_lod_mesh(*vf)

    def interact(self) -> None:
        """Input that will change the frame: draw the level-of-detail copy until idle."""
        if self.ctx.scene.show_lod(True):
            self.ctx.scene.render()
        self.timer.start()

    def settle(self) -> None:
        """Idle: the full mesh again (after the input and the work it started are done)."""
        if self._busy():
            self.timer.start()
        elif self.ctx.scene.show_lod(False):
            self.ctx.scene.render()


class Display:
    """Redraws of the display settings; a dragged slider redraws at most every :data:`DRAW_MS`."""

    def __init__(self, ctx, analysis, parent=None) -> None:
        self.ctx, self.analysis = ctx, analysis
        self._pending: dict = {}  # display redraws waiting for the timer
        self.timer = QTimer(parent)
        self.timer.setSingleShot(True)
        self.timer.setInterval(DRAW_MS)
        self.timer.timeout.connect(self.flush)
        ctx.opening.connect(lambda opened: self.clear_layers())
        ctx.showing.connect(lambda opened: self.show_all_styles())

    def camera_preset(self, name: str) -> None:
        """Look at the mesh from a named side ("+x", "-z", "iso", ...)."""
        self.ctx.scene.set_camera_preset(name)
        self.ctx.scene.render()

    def _later(self, key: str, fn) -> None:
        if self.ctx.quiet:
            return
        if not self.analysis.debounce:
            fn()
            self.ctx.scene.render()
            return
        self._pending[key] = fn
        if not self.timer.isActive():
            self.timer.start()

    def flush(self) -> None:
        pending, self._pending = self._pending, {}
        for fn in pending.values():
            fn()
        if pending:
            self.ctx.scene.render()

    def on_layers(self, new, old=None) -> None:
        old = old or {}
        for name in [k for k, v in new.items() if old.get(k) != v]:
            self._later(f"style:{name}", lambda n=name: self._apply_style(n))

    def _apply_style(self, name: str) -> None:
        s = self.ctx.state.layers[name]
        self.ctx.scene.set_layer_style(name, **style_kwargs(name, s))
        if self.ctx.loaded is not None and s.visible:
            if name == "normals":
                self.draw_normals()
            elif name == "lines" and self.analysis.view is not None:
                self.analysis.draw_current_peak()

    def draw_normals(self) -> None:
        st, loaded = self.ctx.state, self.ctx.loaded
        if loaded is None or not st.layers["normals"].visible:
            return
        fr = loaded.frames
        idx = np.flatnonzero(fr.valid & self.analysis.active_mask())
        idx = idx[jobs.subsample(len(idx))]
        self.ctx.scene.set_normals(fr.centroids[idx], fr.normals[idx], length=st.normals_length * loaded.mesh.diagonal)

    def on_normals(self, value=None, old=None) -> None:
        self._later("normals", self.draw_normals)

    def on_volume(self, value=None, old=None) -> None:
        self._later("volume", self.analysis.draw_volume)

    def on_scalar_bar(self, value, old=None) -> None:
        self._later("scalar_bar", lambda: self.ctx.scene.set_show_scalar_bar(bool(self.ctx.state.show_scalar_bar)))

    def show_all_styles(self) -> None:
        """Every layer's style and the colour bar as the state has them (a new mesh)."""
        st = self.ctx.state
        for layer in st.layers:
            self.ctx.scene.set_layer_style(layer, **style_kwargs(layer, st.layers[layer]))
        self.ctx.scene.set_show_scalar_bar(st.show_scalar_bar)

    def clear_layers(self) -> None:
        """Drop the previous mesh's layers (their bounds would enlarge the new camera fit)."""
        sc = self.ctx.scene
        sc.set_volume(None, None, threshold=0.0)
        sc.set_peaks(None, None)
        sc.set_peak_cell(None, None)
        sc.set_candidate_sphere(None, None)
        sc.set_voting_lines(None, None, length=0.0)
        sc.set_normals(None, None, length=0.0)
        sc.set_accepted_spheres([])

    def on_up_axis(self, value, old=None) -> None:
        if self.ctx.quiet:
            return
        self.ctx.up_chosen = True  # the next mesh keeps it
        self.ctx.scene.set_up_axis(value)
        self.ctx.scene.fit_camera()
        self.ctx.scene.render()

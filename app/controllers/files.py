"""The controller's file commands: export the simplified model, workspaces, screenshots.

Export calls the same ``houghcore.io.export`` functions as ``houghcore simplify`` (see
:func:`app.controllers.jobs.export_model`). Every file is written atomically (temporary file, then
rename) and none ever replaces the input mesh. Mixed into
:class:`app.controllers.controller.Controller`.
"""
from __future__ import annotations

import os
from dataclasses import replace

from app.controllers import jobs
from app.model import workspace as wsio


class FileCommands:
    def export(self, out, *, preview=None) -> list[str]:
        """Write the simplified model exactly as ``houghcore simplify`` does."""
        if self.loaded is None:
            raise ValueError("no mesh is open")
        prims = self.accepted_primitives()
        written = jobs.export_model(self.loaded.mesh, prims, self.export_params(prims), out, preview=preview)
        self.mark_saved()
        self.report("Wrote " + ", ".join(os.path.basename(p) for p in written))
        return written

    def export_params(self, prims):
        """The parameters recorded with an export, as the CLI records them for the same result:
        the kinds taken (else the kind shown) with a cap of as many of each as were taken
        (``houghcore simplify --kinds K --Ks N``)."""
        from houghcore.detectors.engine import all_kinds

        kinds = tuple(k for k in all_kinds() if any(p.kind == k for p in prims)) or (self.state.kind,)
        n = {k: sum(p.kind == k for p in prims) for k in all_kinds()}
        return replace(self.engine_params(), kinds=kinds, spheres=n.get("sphere", 0),
                       cylinders=n.get("cylinder", 0), planes=n.get("plane", 0))

    def accepted_primitives(self) -> list:
        """The primitives taken: the engine state's (the very objects the engine accepted) when
        it is computed, else rebuilt from the substitutions."""
        state = self.engine_state()
        if state is not None and len(state.primitives) == len(self.state.accepted):
            return list(state.primitives)
        return [s.primitive() for s in self.state.accepted]

    def save_table(self, path) -> None:
        """Table I of the current result as Markdown, CSV or JSON (by extension), as the CLI prints it."""
        from houghcore.assess.metrics import format_table
        from houghcore.io.atomic import atomic_write_text
        from houghcore.io.export import ensure_not_input

        if self.state.table is None:
            raise ValueError("no Table I yet: open a mesh first")
        ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
        fmt = {"md": "md", "markdown": "md", "csv": "csv", "json": "json"}.get(ext)
        if fmt is None:
            raise ValueError(f"Table I is written as .md, .csv or .json, got {path}")
        if self.loaded is not None and self.loaded.mesh.path:
            ensure_not_input(path, self.loaded.mesh.path)
        atomic_write_text(path, format_table([self.state.table], fmt))
        self.report(f"Wrote {os.path.basename(os.fspath(path))}")

    def workspace(self) -> wsio.Workspace:
        st = self.state
        params = replace(self.params, cell_size=self.fixed_cell).as_dict()
        return wsio.Workspace(
            mesh_path=self.loaded.mesh.path or "", sha256=self.loaded.sha256, cell_size=self.fixed_cell,
            parameters=params, accepted=st.accepted, rejected=st.rejected, peak_index=st.peak_index,
            layers=dict(st.layers), normals_length=st.normals_length, volume_threshold=st.volume_threshold,
            show_scalar_bar=st.show_scalar_bar, camera=self.scene.camera_state(), volume_mode=st.volume_mode,
            kind=st.kind, figure=dict(getattr(self, "figure", {}) or {}), up_axis=st.up_axis)

    def save_workspace(self, path) -> None:
        if self.loaded is None or not self.loaded.mesh.path:
            raise ValueError("a workspace needs a mesh opened from a file")
        from houghcore.io.export import ensure_not_input

        ensure_not_input(path, self.loaded.mesh.path)
        wsio.save(path, self.workspace())
        self.mark_saved()
        self.report(f"Saved workspace {os.path.basename(path)}")

    def load_workspace(self, path) -> None:
        """Open the workspace's mesh and restore its parameters, substitutions and camera."""
        ws = wsio.load(path)
        self.open(ws.mesh_path, restore=ws)

    def screenshot(self, path, *, scale: int = 1, transparent: bool = False, scalar_bar: bool = True,
                   legend: bool = False):
        """The 3-D view as PNG (x1..x4, optionally transparent) or SVG/PDF (by extension).

        ``scalar_bar``/``legend`` choose the colour bar and layer legend of this image only.
        The input mesh is never overwritten. Returns the image array.
        """
        protect = [self.loaded.mesh.path] if self.loaded is not None and self.loaded.mesh.path else []
        img = self.scene.screenshot(os.fspath(path), scale=int(scale), transparent=bool(transparent),
                                    scalar_bar=bool(scalar_bar), legend=bool(legend), protect=protect)
        self.report(f"Wrote {os.path.basename(os.fspath(path))}")
        return img

    def grab_window(self, window, path):
        """The whole window, panels included (``QWidget.grab``), as PNG."""
        from app.views.scene.screenshot import grab_window

        protect = [self.loaded.mesh.path] if self.loaded is not None and self.loaded.mesh.path else []
        plot = getattr(window, "plot", None)
        if plot is not None and hasattr(plot, "materialized") and not plot.materialized():
            from qtpy.QtWidgets import QApplication

            plot.materialize()                # the criterion plot as it looks, not its placeholder
            QApplication.processEvents()      # laid out and drawn before the grab
        self.scene.render()
        out = grab_window(window, os.fspath(path), protect=protect)
        self.report(f"Wrote {os.path.basename(os.fspath(path))}")
        return out

    def _apply_workspace_fields(self, ws: wsio.Workspace) -> None:
        st = self.state
        if ws.cell_size:                     # a fixed cube size (None: the engine's scales)
            st.cell_size = self.fixed_cell = float(ws.cell_size)
        st.accepted, st.rejected = tuple(ws.accepted), tuple(ws.rejected)
        st.peak_index = max(int(ws.peak_index), 0)
        if ws.layers:
            st.layers = {**st.layers, **{k: v for k, v in ws.layers.items() if k in st.layers}}
        for name in ("normals_length", "volume_threshold", "show_scalar_bar", "volume_mode", "up_axis"):
            if getattr(ws, name) is not None:
                setattr(st, name, type(getattr(st, name))(getattr(ws, name)))


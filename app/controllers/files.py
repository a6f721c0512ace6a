"""The controller's file commands: export the simplified model, workspaces, screenshots.

Export calls the same ``houghcore.io.export`` functions as ``houghcore simplify`` (see
:func:`app.controllers.jobs.export_model`). Every file is written atomically (temporary file, then
rename) and none ever replaces the input mesh. :class:`Files` is a collaborator of
:class:`app.controllers.controller.Controller`; it also knows whether the accepted
substitutions are saved (:meth:`Files.unsaved_edits`).
"""

from __future__ import annotations

import os
from dataclasses import replace

from app.controllers import jobs
from app.model import workspace as wsio
from app.model.state import KIND_CHOICES


class Files:
    """The file commands, over the shared context and the analysis (the engine state taken,
    its parameters and cube size); ``open`` opens a mesh (restoring a workspace)."""

    def __init__(self, ctx, analysis, open) -> None:
        self.ctx, self.analysis, self._open = ctx, analysis, open
        self.figure: dict = {}  # figure settings saved with a workspace (``--size`` ...)
        self._clean_accepted: tuple = ()  # the accepted substitutions last opened or saved
        ctx.opening.connect(self._on_opening)

    def _on_opening(self, opened) -> None:
        """A new mesh: the workspace's fields into the state; its substitutions count as saved
        unless they come from an autosave (in no file of the user's yet)."""
        if opened.workspace is not None:
            self.apply_workspace_fields(opened.workspace)
        if opened.recovered:
            self.mark_unsaved()
        else:
            self.mark_saved()

    def mark_saved(self) -> None:
        """The accepted substitutions are in the user's file now (opened, exported, saved)."""
        self._clean_accepted = tuple(self.ctx.state.accepted)

    def mark_unsaved(self) -> None:
        """The accepted substitutions are in no file of the user's (restored from an autosave)."""
        self._clean_accepted = ()

    def unsaved_edits(self) -> bool:
        """Accepted substitutions neither exported nor saved in a workspace since the open
        (the autosave does not count: it is not the user's file; work restored from one is
        unsaved until exported or saved)."""
        return self.ctx.loaded is not None and tuple(self.ctx.state.accepted) != self._clean_accepted

    def _protect(self) -> list:
        loaded = self.ctx.loaded
        return [loaded.mesh.path] if loaded is not None and loaded.mesh.path else []

    def export(self, out, *, preview=None) -> list[str]:
        """Write the simplified model exactly as ``houghcore simplify`` does."""
        if self.ctx.loaded is None:
            raise ValueError("no mesh is open")
        prims = self.accepted_primitives()
        written = jobs.export_model(self.ctx.loaded.mesh, prims, self.export_params(prims), out, preview=preview)
        self.mark_saved()
        self.ctx.report("Wrote " + ", ".join(os.path.basename(p) for p in written))
        return written

    def export_params(self, prims):
        """The parameters recorded with an export, as the CLI records them for the same result:
        the kinds taken (else the kind shown) with a cap of as many of each as were taken
        (``houghcore simplify --kinds K --Ks N``)."""
        from houghcore.parameters import all_kinds

        kinds = tuple(k for k in all_kinds() if any(p.kind == k for p in prims)) or (self.ctx.state.kind,)
        n = {k: sum(p.kind == k for p in prims) for k in all_kinds()}
        return replace(
            self.analysis.engine_params(),
            kinds=kinds,
            spheres=n.get("sphere", 0),
            cylinders=n.get("cylinder", 0),
            planes=n.get("plane", 0),
        )

    def accepted_primitives(self) -> list:
        """The primitives taken: the engine state's (the very objects the engine accepted) when
        it is computed, else rebuilt from the substitutions."""
        state = self.analysis.engine_state()
        if state is not None and len(state.primitives) == len(self.ctx.state.accepted):
            return list(state.primitives)
        return [s.primitive for s in self.ctx.state.accepted]

    def save_table(self, path) -> None:
        """Table I of the current result as Markdown, CSV or JSON (by extension), as the CLI prints it."""
        from houghcore.assess.metrics import format_table
        from houghcore.io.atomic import atomic_write_text
        from houghcore.io.export import ensure_not_input

        st, loaded = self.ctx.state, self.ctx.loaded
        if st.table is None:
            raise ValueError("no Table I yet: open a mesh first")
        ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
        fmt = {"md": "md", "markdown": "md", "csv": "csv", "json": "json"}.get(ext)
        if fmt is None:
            raise ValueError(f"Table I is written as .md, .csv or .json, got {path}")
        if loaded is not None and loaded.mesh.path:
            ensure_not_input(path, loaded.mesh.path)
        atomic_write_text(path, format_table([st.table], fmt))
        self.ctx.report(f"Wrote {os.path.basename(os.fspath(path))}")

    def workspace(self) -> wsio.Workspace:
        st, loaded, fixed = self.ctx.state, self.ctx.loaded, self.analysis.fixed_cell
        params = replace(self.analysis.params, cell_size=fixed).as_dict()
        return wsio.Workspace(
            mesh_path=loaded.mesh.path or "",
            sha256=loaded.sha256,
            cell_size=fixed,
            parameters=params,
            accepted=st.accepted,
            rejected=st.rejected,
            peak_index=st.peak_index,
            layers=dict(st.layers),
            normals_length=st.normals_length,
            volume_threshold=st.volume_threshold,
            show_scalar_bar=st.show_scalar_bar,
            camera=self.ctx.scene.camera_state(),
            volume_mode=st.volume_mode,
            kind=st.kind,
            figure=dict(self.figure or {}),
            up_axis=st.up_axis,
        )

    def save_workspace(self, path) -> None:
        loaded = self.ctx.loaded
        if loaded is None or not loaded.mesh.path:
            raise ValueError("a workspace needs a mesh opened from a file")
        from houghcore.io.export import ensure_not_input

        ensure_not_input(path, loaded.mesh.path)
        wsio.save(path, self.workspace())
        self.mark_saved()
        self.ctx.report(f"Saved workspace {os.path.basename(path)}")

    def load_workspace(self, path) -> None:
        """Open the workspace's mesh and restore its parameters, substitutions and camera."""
        ws = wsio.load(path)
        self._open(ws.mesh_path, restore=ws)

    def screenshot(
        self,
        path,
        *,
        scale: int = 1,
        transparent: bool = False,
        scalar_bar: bool = True,
        legend: bool = False,
        width: float | None = None,
        dpi: int = 300,
    ):
        """The 3-D view as PNG (x1..x4, optionally transparent) or SVG/PDF (by extension);
        ``width`` (inches): a figure of that physical size, text in points, at ``dpi``.

        ``scalar_bar``/``legend`` choose the colour bar and layer legend of this image only.
        The input mesh is never overwritten. Returns the image array.
        """
        img = self.ctx.scene.screenshot(
            os.fspath(path),
            scale=int(scale),
            transparent=bool(transparent),
            scalar_bar=bool(scalar_bar),
            legend=bool(legend),
            protect=self._protect(),
            **({"width": float(width), "dpi": int(dpi)} if width is not None else {}),
        )
        self.ctx.report(f"Wrote {os.path.basename(os.fspath(path))}")
        return img

    def grab_window(self, window, path):
        """The whole window, panels included (``QWidget.grab``), as PNG."""
        from app.views.scene.screenshot import grab_window

        plot = getattr(window, "plot", None)
        if plot is not None and hasattr(plot, "materialized") and not plot.materialized():
            from qtpy.QtWidgets import QApplication

            plot.materialize()  # the criterion plot as it looks, not its placeholder
            QApplication.processEvents()  # laid out and drawn before the grab
        self.ctx.scene.render()
        out = grab_window(window, os.fspath(path), protect=self._protect())
        self.ctx.report(f"Wrote {os.path.basename(os.fspath(path))}")
        return out

    def apply_workspace_fields(self, ws: wsio.Workspace) -> None:
        """The workspace's fields into the state (the controller's handlers kept quiet by the caller)."""
        st = self.ctx.state
        if ws.cell_size:  # a fixed cube size (None: the engine's scales)
            st.cell_size = self.analysis.fixed_cell = float(ws.cell_size)
        st.accepted, st.rejected = tuple(ws.accepted), tuple(ws.rejected)
        if ws.kind in KIND_CHOICES:  # the candidate list the workspace was saved on
            st.kind = ws.kind
        st.peak_index = max(int(ws.peak_index), 0)
        if ws.layers:
            st.layers = {**st.layers, **{k: v for k, v in ws.layers.items() if k in st.layers}}
        for name in ("normals_length", "volume_threshold", "show_scalar_bar", "volume_mode", "up_axis"):
            if getattr(ws, name) is not None:
                setattr(st, name, type(getattr(st, name))(getattr(ws, name)))

"""Workspace files: the mesh (path and sha256), parameters, substitutions, view and camera.

A workspace is a small JSON document. Loading it and re-running the analysis gives the same
result and view as when it was saved: the cube size, accepted and rejected substitutions
(sphere centre, radius, faces, peak cell), current peak, layer styles and camera. The mesh
is named by its absolute path and by its path relative to the workspace file (so a folder
can be moved); the sha256 tells whether it is still the same mesh.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from app.model.state import Substitution
from app.model.styles import LayerStyle

FORMAT = "hough-simplify-workspace"
VERSION = 2  # 2: a substitution is its kind, OBJ record and provenance (1: fields; still read)


class WorkspaceError(ValueError):
    """A workspace file that cannot be used; the message is one line."""


@dataclass(frozen=True)
class Workspace:
    mesh_path: str
    sha256: str = ""
    cell_size: float | None = None
    parameters: dict = field(default_factory=dict)
    accepted: tuple = ()
    rejected: tuple = ()
    peak_index: int = 0
    layers: dict = field(default_factory=dict)
    normals_length: float | None = None
    volume_threshold: float | None = None
    show_scalar_bar: bool | None = None
    camera: dict | None = None
    volume_mode: str | None = None  # figure settings: a figure is rebuilt from this file alone
    kind: str | None = None
    figure: dict = field(default_factory=dict)  # size [w, h], scale, legend, ... of figure mode
    up_axis: str | None = None  # "z" or "y": the mesh axis shown upwards


def _jsonable(x):
    """numpy scalars/arrays and tuples -> plain JSON values."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if hasattr(x, "tolist"):
        return _jsonable(x.tolist())
    return x


def to_dict(ws: Workspace, *, base: str | os.PathLike | None = None) -> dict:
    mesh = {"path": os.path.abspath(ws.mesh_path), "sha256": ws.sha256}
    if base is not None:
        try:
            mesh["relative"] = os.path.relpath(os.path.abspath(ws.mesh_path), os.path.abspath(base))
        except ValueError:  # another drive (Windows)
            pass
    return {
        "format": FORMAT,
        "version": VERSION,
        "mesh": mesh,
        "parameters": _jsonable({**ws.parameters, "cell_size": ws.cell_size}),
        "accepted": [s.as_dict() for s in ws.accepted],
        "rejected": [s.as_dict() for s in ws.rejected],
        "view": {
            "peak_index": ws.peak_index,
            "layers": {k: {"visible": v.visible, "color": v.color, "opacity": v.opacity} for k, v in ws.layers.items()},
            "normals_length": ws.normals_length,
            "volume_threshold": ws.volume_threshold,
            "show_scalar_bar": ws.show_scalar_bar,
            "volume_mode": ws.volume_mode,
            "kind": ws.kind,
            "figure": _jsonable(ws.figure),
            "up_axis": ws.up_axis,
        },
        "camera": _jsonable(ws.camera) if ws.camera is not None else None,
    }


def from_dict(d: dict, *, base: str | os.PathLike | None = None) -> Workspace:
    """Validate a parsed workspace; relative mesh paths resolve against ``base``."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise WorkspaceError(f"not a {FORMAT} file")
    if int(d.get("version", 0)) > VERSION:
        raise WorkspaceError(f"workspace version {d.get('version')} is newer than this viewer ({VERSION})")
    try:
        mesh = d["mesh"]
        path = str(mesh["path"])
        if not os.path.exists(path) and mesh.get("relative") and base is not None:
            candidate = os.path.normpath(os.path.join(os.path.abspath(base), mesh["relative"]))
            if os.path.exists(candidate):
                path = candidate
        params = dict(d.get("parameters") or {})
        cell = params.pop("cell_size", None)
        view = d.get("view") or {}
        layers = {
            str(k): LayerStyle(bool(v.get("visible", True)), v.get("color"), float(v.get("opacity", 1.0)))
            for k, v in (view.get("layers") or {}).items()
        }
        return Workspace(
            mesh_path=path,
            sha256=str(mesh.get("sha256", "")),
            cell_size=None if cell is None else float(cell),
            parameters=params,
            accepted=tuple(Substitution.from_dict(s) for s in d.get("accepted", [])),
            rejected=tuple(Substitution.from_dict(s) for s in d.get("rejected", [])),
            peak_index=int(view.get("peak_index", 0)),
            layers=layers,
            normals_length=view.get("normals_length"),
            volume_threshold=view.get("volume_threshold"),
            show_scalar_bar=view.get("show_scalar_bar"),
            camera=d.get("camera"),
            volume_mode=_volume_mode(view.get("volume_mode")),
            kind=view.get("kind"),
            figure=dict(view.get("figure") or {}),
            up_axis=_up_axis(view.get("up_axis")),
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, WorkspaceError):
            raise
        raise WorkspaceError(f"malformed workspace ({type(exc).__name__}: {exc})") from None


def _up_axis(axis):
    from app.model.state import UP_AXES

    if axis is not None and axis not in UP_AXES:
        raise ValueError(f"up_axis must be one of {UP_AXES}, got {axis!r}")
    return axis


def _volume_mode(mode):
    from app.model.state import VOLUME_MODES

    if mode is not None and mode not in VOLUME_MODES:
        raise ValueError(f"volume_mode must be one of {VOLUME_MODES}, got {mode!r}")
    return mode


def save(path, ws: Workspace) -> None:
    """Write atomically (``houghcore.io.atomic.atomic_write_text``)."""
    from houghcore.io.atomic import atomic_write_text

    base = Path(path).resolve().parent
    atomic_write_text(path, json.dumps(to_dict(ws, base=base), indent=1) + "\n")


def load(path) -> Workspace:
    p = Path(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise WorkspaceError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WorkspaceError(f"{path}: cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise WorkspaceError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    try:
        return from_dict(d, base=p.resolve().parent)
    except WorkspaceError as exc:
        raise WorkspaceError(f"{path}: {exc}") from None


def check_faces(ws: Workspace, n_faces: int) -> None:
    """Raise WorkspaceError when a substitution names a face the mesh does not have."""
    for kind, subs in (("accepted", ws.accepted), ("rejected", ws.rejected)):
        for k, s in enumerate(subs):
            if s.faces and (min(s.faces) < 0 or max(s.faces) >= n_faces):
                raise WorkspaceError(
                    f"{kind} substitution {k + 1} refers to face {max(s.faces)}, but the mesh has {n_faces} faces"
                )


def parameters(ws: Workspace, base):
    """``base`` (a ``houghcore.parameters.Parameters``) with the workspace's detection knobs.

    The grid is always made from the cube size alone, as the viewer makes it.
    """
    from houghcore.parameters import OPTIONS, options_record

    p = dict(ws.parameters)
    known = {f for f in base.__dataclass_fields__} - {"cell_size", "resolution", "origin", "shape", *OPTIONS}
    kw = {k: p[k] for k in known if k in p}
    try:
        kw |= {name: options_record(name, p[name]) for name in OPTIONS if isinstance(p.get(name), dict)}
        return replace(base, **kw)
    except (TypeError, ValueError) as exc:
        raise WorkspaceError(f"malformed parameters ({exc})") from None

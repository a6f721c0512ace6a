"""The camera of the 3-D view: presets, the fit to the mesh, and its JSON-ready state.

Presets name the side the camera looks FROM (see :mod:`app.views.scene.view`'s Notes).
"""

from __future__ import annotations

import numpy as np

PRESETS = ("isometric", "+x", "-x", "+y", "-y", "+z", "-z")
UP_AXES = ("z", "y")
_ISO = {"z": ((1, 1, 1), (0, 0, 1)), "y": ((1, 1, 1), (0, 1, 0))}
_VIEW_Y = {
    "+x": ((1, 0, 0), (0, 1, 0)),
    "-x": ((-1, 0, 0), (0, 1, 0)),
    "+z": ((0, 0, 1), (0, 1, 0)),
    "-z": ((0, 0, -1), (0, 1, 0)),
    "+y": ((0, 1, 0), (0, 0, -1)),
    "-y": ((0, -1, 0), (0, 0, 1)),
}
_VIEW = {
    "+x": ((1, 0, 0), (0, 0, 1)),
    "-x": ((-1, 0, 0), (0, 0, 1)),
    "+y": ((0, 1, 0), (0, 0, 1)),
    "-y": ((0, -1, 0), (0, 0, 1)),
    "+z": ((0, 0, 1), (0, 1, 0)),
    "-z": ((0, 0, -1), (0, 1, 0)),
}


MARGIN = 1.06  # the fitted box's widest corner this far inside the view's edge


def aspect(plotter) -> float:
    """Width over height, in pixels, of the 3-D scene's viewport (the colour bars' margin out)."""
    w, h = plotter.render_window.GetSize()
    x0, y0, x1, y1 = plotter.renderer.GetViewport()
    return max((x1 - x0) * w, 1.0) / max((y1 - y0) * h, 1.0)


def fit(plotter, bounds, up: str) -> None:
    """The isometric view of the ``up`` axis, fitted to ``bounds`` alone: every corner of the
    box inside the viewport's width and height as they are now (VTK's ``ResetCamera`` fits
    the bounding sphere to the height alone, so a plate overflowed a narrow view)."""
    b = np.asarray(bounds, float)
    center = np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2])
    cam = plotter.renderer.camera
    direction, view_up = _ISO[up]
    cam.focal_point = tuple(center)
    cam.position = tuple(center + np.asarray(direction, float))
    cam.up = view_up
    plotter.renderer.ResetCamera(*bounds)  # the clipping range and a first distance
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    u = np.asarray(view_up, float) - np.dot(view_up, d) * d  # the screen's up
    u /= np.linalg.norm(u)
    r = np.cross(u, d)
    corners = np.array([[x, y, z] for x in b[0:2] for y in b[2:4] for z in b[4:6]]) - center
    xs, ys, zs = np.abs(corners @ r), np.abs(corners @ u), corners @ d
    ar = aspect(plotter)
    if cam.parallel_projection:
        cam.parallel_scale = float(MARGIN * max(ys.max(), xs.max() / ar, 1e-12))
    else:
        ty = np.tan(np.radians(cam.view_angle) / 2)
        dist = float(max((zs + MARGIN * np.maximum(ys / ty, xs / (ty * ar))).max(), 1e-12))
        cam.position = tuple(center + dist * d)
    plotter.renderer.ResetCameraClippingRange()


def preset(plotter, name: str, up: str) -> None:
    """View from ``name`` in :data:`PRESETS`, fitted to the scene."""
    if name not in PRESETS:
        raise ValueError(f"camera preset must be one of {PRESETS}, got {name!r}")
    if name == "isometric" and up == "z":
        plotter.view_isometric(render=False)
        return
    axis, view_up = _ISO[up] if name == "isometric" else (_VIEW if up == "z" else _VIEW_Y)[name]
    cam = plotter.renderer.camera
    focal = np.asarray(cam.focal_point)
    cam.position = tuple(focal + np.asarray(axis, dtype=np.float64))
    cam.up = view_up
    plotter.renderer.reset_camera(render=False)


def state(plotter) -> dict:
    """JSON-ready camera: position, focal_point, view_up, view_angle, parallel_*."""
    cam = plotter.renderer.camera
    return {
        "position": [float(x) for x in cam.position],
        "focal_point": [float(x) for x in cam.focal_point],
        "view_up": [float(x) for x in cam.up],
        "view_angle": float(cam.view_angle),
        "parallel_projection": bool(cam.parallel_projection),
        "parallel_scale": float(cam.parallel_scale),
    }


def restore(plotter, saved: dict) -> None:
    """Apply a dict from :func:`state`."""
    cam = plotter.renderer.camera
    cam.position = tuple(saved["position"])
    cam.focal_point = tuple(saved["focal_point"])
    cam.up = tuple(saved["view_up"])
    cam.view_angle = float(saved.get("view_angle", 30.0))
    cam.parallel_projection = bool(saved.get("parallel_projection", False))
    cam.parallel_scale = float(saved.get("parallel_scale", 1.0))
    plotter.renderer.reset_camera_clipping_range()


class AutoFit:
    """The camera's last automatic :func:`fit` and the viewport's aspect then: fitted again
    (:meth:`refit`) when the aspect changed, as long as the camera is still the fitted one."""

    def __init__(self, plotter) -> None:
        self.plotter = plotter
        self.fitted: tuple | None = None  # (camera state, aspect)

    def fit(self, bounds, up: str) -> None:
        fit(self.plotter, bounds, up)
        self.fitted = (state(self.plotter), aspect(self.plotter))

    def forget(self) -> None:
        """A camera chosen (a preset, a workspace's, the user's): never refitted."""
        self.fitted = None

    def refit(self, bounds, up: str) -> bool:
        """Fit again if the viewport's shape changed and the camera was not moved; True if so."""
        if self.fitted is None:
            return False
        was_state, was_aspect = self.fitted
        if state(self.plotter) != was_state:
            self.fitted = None  # the user's camera from now on
            return False
        if abs(aspect(self.plotter) - was_aspect) < 1e-3:
            return False
        self.fit(bounds, up)
        return True


class ResizeWatch:
    """Calls ``refit`` (then renders) once a resize of ``widget`` has reached VTK."""

    def __init__(self, widget, refit) -> None:
        from qtpy.QtCore import QEvent, QObject, QTimer

        class _Filter(QObject):
            def eventFilter(self, obj, event):
                if event.type() == QEvent.Type.Resize:
                    QTimer.singleShot(0, self.after)
                return False

            def after(self):
                if refit():
                    widget.render()

        self.filter = _Filter(widget)
        widget.installEventFilter(self.filter)

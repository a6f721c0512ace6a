"""Small option dialogs for the file commands: screenshot and model export.

Each returns plain options (a dataclass) or None when cancelled; the main window hands
them to the controller. No state is touched here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from qtpy.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLineEdit,
    QPushButton,
    QWidget,
)

MESH_FILTER = "Meshes (*.obj *.ply *.stl *.off *.glb *.gltf);;Workspaces (*.json);;All files (*)"
IMAGE_FILTER = "PNG image (*.png);;SVG (*.svg);;PDF (*.pdf)"
PLOT_FILTER = "PNG image (*.png);;SVG (*.svg);;PDF (*.pdf)"
WORKSPACE_FILTER = "Workspace (*.json)"


@dataclass(frozen=True)
class ScreenshotOptions:
    path: str
    scale: int = 1
    transparent: bool = False
    scalar_bar: bool = True
    legend: bool = False
    width: float | None = None  # inches: a figure of that physical size (None: the window's pixels)


#: The screenshot dialog's figure sizes: (label, inches or None), a journal's column and page.
FIGURE_WIDTHS = (("the window's pixels", None), ("3.5 in (a column), 300 dpi", 3.5), ("7 in (a page), 300 dpi", 7.0))


@dataclass(frozen=True)
class ExportOptions:
    path: str
    preview: str | None = None


class _PathRow(QWidget):
    def __init__(self, path: str, title: str, file_filter: str, parent=None) -> None:
        super().__init__(parent)
        self.title, self.filter = title, file_filter
        self.edit = QLineEdit(path, self)
        browse = QPushButton("…", self)
        browse.setFixedWidth(32)
        browse.clicked.connect(self._browse)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.edit, 1)
        lay.addWidget(browse)

    def _browse(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, self.title, self.edit.text(), self.filter)
        if path:
            self.edit.setText(path)


class ScreenshotDialog(QDialog):
    def __init__(self, default_path: str, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Screenshot of the 3-D view")
        self.setMinimumWidth(self.fontMetrics().horizontalAdvance(self.windowTitle()) + 160)  # its title whole
        self.path = _PathRow(default_path, "Save screenshot", IMAGE_FILTER, self)
        self.scale = QComboBox(self)
        self.scale.addItems(["x1", "x2", "x3", "x4"])
        self.figure_size = QComboBox(self)
        self.figure_size.addItems([label for label, _ in FIGURE_WIDTHS])
        self.figure_size.setToolTip("a figure of that physical width: text in points, the image at 300 dpi")
        self.transparent = QCheckBox("transparent background (PNG)", self)
        self.scalar_bar = QCheckBox("vote colour bar", self)
        self.scalar_bar.setChecked(True)
        self.legend = QCheckBox("legend of the visible layers", self)
        form = QFormLayout(self)
        form.addRow("file", self.path)
        form.addRow("figure size", self.figure_size)
        form.addRow("scale", self.scale)
        form.addRow(self.transparent)
        form.addRow(self.scalar_bar)
        form.addRow(self.legend)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def options(self) -> ScreenshotOptions:
        return ScreenshotOptions(
            self.path.edit.text(),
            self.scale.currentIndex() + 1,
            self.transparent.isChecked(),
            self.scalar_bar.isChecked(),
            self.legend.isChecked(),
            FIGURE_WIDTHS[max(self.figure_size.currentIndex(), 0)][1],
        )

    def restore(self, settings) -> None:
        """The options chosen last time (QSettings "screenshot/*")."""
        self.scale.setCurrentIndex(min(max(_int(settings.value("screenshot/scale", 1)) - 1, 0), 3))
        self.transparent.setChecked(_bool(settings.value("screenshot/transparent", False)))
        self.scalar_bar.setChecked(_bool(settings.value("screenshot/scalar_bar", True)))
        self.legend.setChecked(_bool(settings.value("screenshot/legend", False)))
        self.figure_size.setCurrentIndex(
            min(max(_int(settings.value("screenshot/width_index", 0)), 0), len(FIGURE_WIDTHS) - 1)
        )

    def remember(self, settings) -> None:
        o = self.options()
        for key in ("scale", "transparent", "scalar_bar", "legend"):
            settings.setValue(f"screenshot/{key}", getattr(o, key))
        settings.setValue("screenshot/width_index", self.figure_size.currentIndex())

    @classmethod
    def ask(cls, default_path: str, parent=None, *, settings=None) -> ScreenshotOptions | None:
        dlg = cls(default_path, parent)
        return _ask(dlg, settings)


class ExportDialog(QDialog):
    def __init__(self, default_path: str, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export the simplified model")
        self.path = _PathRow(default_path, "Export simplified OBJ", "OBJ (*.obj)", self)
        self.preview = QCheckBox("also write a preview with the primitives tessellated (.glb)", self)
        form = QFormLayout(self)
        form.addRow("OBJ", self.path)
        form.addRow(self.preview)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def options(self) -> ExportOptions:
        path = self.path.edit.text()
        preview = str(Path(path).with_suffix(".preview.glb")) if self.preview.isChecked() and path else None
        return ExportOptions(path, preview)

    def restore(self, settings) -> None:
        self.preview.setChecked(_bool(settings.value("export/preview", False)))

    def remember(self, settings) -> None:
        settings.setValue("export/preview", self.preview.isChecked())

    @classmethod
    def ask(cls, default_path: str, parent=None, *, settings=None) -> ExportOptions | None:
        dlg = cls(default_path, parent)
        return _ask(dlg, settings)


def _ask(dlg, settings):
    """Run an options dialog: the last options first, remembered when accepted."""
    if settings is not None:
        dlg.restore(settings)
    if dlg.exec() != QDialog.DialogCode.Accepted or not dlg.options().path:
        return None
    if settings is not None:
        dlg.remember(settings)
    return dlg.options()


def _bool(v) -> bool:
    return v if isinstance(v, bool) else str(v).lower() in ("1", "true", "yes")


def _int(v) -> int:
    try:
        return int(v)
    except (TypeError, ValueError):
        return 1

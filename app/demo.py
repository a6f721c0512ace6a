"""The built-in demo mesh: ``resources/demo.obj``, the toy figure of ``houghcore.synthetic``.

The file is generated from :func:`houghcore.synthetic.demo_figure` with
:func:`houghcore.io.export.write_obj` when it is missing (``python resources/make_demo.py``
regenerates it), so the demo opens like any mesh file: by path, with a sha256.
"""

from __future__ import annotations

from pathlib import Path

RESOURCES = Path(__file__).resolve().parents[1] / "resources"
DEMO = RESOURCES / "demo.obj"
NUMBER_FORMAT = "%.6f"


def make_demo(path=DEMO) -> Path:
    """Write the demo figure to ``path`` (atomically) and return the path."""
    from houghcore.io.export import write_obj
    from houghcore.synthetic import demo_figure

    scene = demo_figure()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_obj(
        path,
        scene.vertices,
        scene.faces,
        number_format=NUMBER_FORMAT,
        header_lines=["hough-simplify demo: houghcore.synthetic.demo_figure()"],
    )
    return path


def demo_path() -> Path:
    """``resources/demo.obj``, generated first if absent."""
    return DEMO if DEMO.is_file() else make_demo(DEMO)

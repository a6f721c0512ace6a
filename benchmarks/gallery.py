"""Rebuild the paper's Figures 2 to 5 from the cow at print size with the viewer's figure mode.

    python benchmarks/gallery.py [OUT_DIR [FIGURE ...]]   (default docs/gallery, every figure;
                                                           needs a DISPLAY, e.g. Xvfb)

Each figure is built twice, by physical size (``--width``, text in points, :data:`DPI`):
a column wide (3.5 in, into ``OUT_DIR/3.5in/``) and a page wide (7 in, ``OUT_DIR/7in/``), as
PNG, PDF and SVG. The first ``python -m app`` run of a figure computes it and writes its PNG
and its workspace (``figN.workspace.json``, beside it); the PDF and the SVG are rebuilt from
that workspace alone, as anyone can (``python -m app --workspace figN.workspace.json
--screenshot figN.pdf``): the workspace keeps the width, the dpi and the figure flags.

The window's size goes with the width (:data:`WIDTHS`), so a screen pixel prints as the
same length at both widths: the 3-D image's lines and points (normals, cube edges) are as
thick in points in the page-wide figure as in the column-wide one.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
COW = REPO.parent / "shared" / "models" / "cow.obj"
DPI = 300
#: printed width -> window size: the scene (four fifths of the window's width) at ~146 pixels an inch
WIDTHS = {"3.5in": "640x400", "7in": "1280x800"}
FORMATS = ("png", "pdf", "svg")

#: name -> figure-mode flags (the mesh is the cow; -z: its left side, where Fig. 5's cylinder is)
FIGURES = {
    "fig2_normals": ["--layers", "mesh,normals", "--camera=-z", "--no-highlight"],
    # the accumulating cubes at 32 cubes along the cow (at the default 48 a cube prints under
    # 1 pt wide at 3.5 in), over a third of the largest vote, seen from above the head so
    # the cubes inside it do not hide one another; the see-through mesh is cut away over them,
    # so each shows the colour its bar gives its votes
    "fig3_accumulator": [
        "--resolution",
        "32",
        "--layers",
        "mesh,volume",
        "--volume-mode",
        "glyphs",
        "--threshold",
        "0.3",
        "--camera",
        "isometric",
        "--no-highlight",
    ],
    "fig4_sphere": ["--kind", "sphere", "--peak", "1", "--accept", "--layers", "mesh,accepted", "--camera=-z"],
    # the first cylinder is the neck's left side: seen from +z (the old gallery) it was hidden;
    # the next candidate (a ring at the horn a few pixels wide) is left out
    "fig5_cylinders": [
        "--kind",
        "cylinder",
        "--peak",
        "1",
        "--accept",
        "--layers",
        "mesh,accepted",
        "--camera=-z",
        "--no-highlight",
    ],
}


def _app(*args, env) -> None:
    subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=REPO, env=env, check=True)


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    out = Path(args[0] if args else REPO / "docs" / "gallery")
    names = args[1:] or list(FIGURES)
    unknown = set(names) - set(FIGURES)
    if unknown:
        sys.exit(f"gallery: no figure {', '.join(sorted(unknown))}; figures are {', '.join(FIGURES)}")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for name in names:
        flags = FIGURES[name]
        for width, size in WIDTHS.items():
            folder = out / width
            folder.mkdir(parents=True, exist_ok=True)
            ws = folder / f"{name}.workspace.json"
            t = time.perf_counter()
            figure = ["--legend", "--width", width, "--dpi", DPI]
            _app(
                COW,
                *flags,
                "--size",
                size,
                *figure,
                "--screenshot",
                folder / f"{name}.png",
                "--save-workspace",
                ws,
                env=env,
            )
            for ext in FORMATS[1:]:  # from the workspace alone: the same figure
                _app("--workspace", ws, "--screenshot", folder / f"{name}.{ext}", env=env)
            print(f"{width}/{name}: {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Rebuild the paper's Figures 2 to 5 from the cow with the viewer's figure mode.

    python benchmarks/gallery.py [OUT_DIR]      (default docs/gallery)

Each figure is one ``python -m app`` run with the figure flags; its workspace
(``figN.workspace.json``) is written too, and rebuilds the figure alone
(``python -m app --workspace figN.workspace.json --screenshot figN.png``).
PNG, PDF and SVG of each figure are written into OUT_DIR.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
COW = REPO.parent / "shared" / "models" / "cow.obj"
SIZE = "640x400"

#: name -> figure-mode flags (the mesh is the cow)
FIGURES = {
    "fig2_normals": ["--layers", "mesh,normals", "--camera", "+z"],
    "fig3_accumulator": [
        "--layers",
        "mesh,volume,peak_cell",
        "--volume-mode",
        "glyphs",
        "--threshold",
        "0.3",
        "--opacity",
        "mesh=0.25",
        "--camera",
        "+z",
    ],
    "fig4_sphere": ["--kind", "sphere", "--peak", "1", "--accept", "--layers", "mesh,accepted", "--camera", "+z"],
    "fig5_cylinders": [
        "--kind",
        "cylinder",
        "--peak",
        "1",
        "--accept",
        "--layers",
        "mesh,accepted,candidate",
        "--camera",
        "+z",
    ],
}


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:] or [REPO / "docs" / "gallery"])[0])
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for name, flags in FIGURES.items():
        ws = out / f"{name}.workspace.json"
        t = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "app",
                str(COW),
                *flags,
                "--size",
                SIZE,
                "--legend",
                "--screenshot",
                str(out / f"{name}.png"),
                "--save-workspace",
                str(ws),
            ],
            cwd=REPO,
            env=env,
            check=True,
        )
        for ext in ("pdf", "svg"):  # from the workspace alone: the same figure
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "app",
                    "--workspace",
                    str(ws),
                    "--legend",
                    "--scale",
                    "2",
                    "--screenshot",
                    str(out / f"{name}.{ext}"),
                ],
                cwd=REPO,
                env=env,
                check=True,
            )
        print(f"{name}: {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

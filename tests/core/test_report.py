"""houghcore report: report.md with the table and the four figures as real PNGs."""
import numpy as np

from houghcore import synthetic as syn
from houghcore.export import write_obj
from houghcore.pipeline import Parameters
from houghcore.report import FIGURES, write_report


def test_report_writes_markdown_and_images(tmp_path):
    from matplotlib.image import imread

    s = syn.combine(syn.icosphere((0, 0, 0), 1.0, 2), syn.open_cylinder((3, 0, 0), 0.5, 2.0, sections=24, rings=4))
    mesh = tmp_path / "toy.obj"
    write_obj(mesh, s.vertices, s.faces)
    md = write_report([mesh], tmp_path / "out", Parameters(resolution=24), size=(320, 240))
    text = md.read_text()
    assert "| toy |" in text and "Decimation Hausdorff (% diag)" in text
    for key in FIGURES:
        png = tmp_path / "out" / f"toy.{key}.png"
        assert f"]({png.name})" in text
        img = imread(png)
        assert img.shape[:2] == (240, 320)
        assert (img[..., :3] < 0.95).any(axis=-1).mean() > 0.01      # something drawn on white

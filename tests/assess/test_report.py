"""houghcore report: report.md with the table and the four figures as real PNGs."""

import pytest

from houghcore import synthetic as syn
from houghcore.assess.report import FIGURES, write_report
from houghcore.io.export import write_obj
from houghcore.parameters import Parameters


@pytest.mark.slow  # heavy: about 1.5 s or more on an idle core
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
        assert (img[..., :3] < 0.95).any(axis=-1).mean() > 0.01  # something drawn on white


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
def test_cli_report_over_many_files_skips_a_bad_one(tmp_path, capsys):
    from houghcore.cli.main import main

    s = syn.combine(syn.icosphere((0, 0, 0), 1.0, 2))
    good = [tmp_path / "a.obj", tmp_path / "sub" / "a.obj"]
    good[1].parent.mkdir()
    for p in good:
        write_obj(p, s.vertices, s.faces)
    bad = tmp_path / "bad.obj"
    bad.write_bytes(b"v 0 0 nan\nf 1 2 3\n")
    out = tmp_path / "rep"
    assert (
        main(["report", str(good[0]), str(bad), str(good[1]), "-o", str(out), "--resolution", "16", "--jobs", "1"]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.obj" in err[0] and "skipped" in err[0]
    text = (out / "report.md").read_text()
    assert text.count("| a |") == 2 and "bad" not in text
    assert (out / "a.spheres.png").stat().st_size > 0 and (out / "a_2.spheres.png").stat().st_size > 0
    assert "](a_2.normals.png)" in text


def test_cli_report_into_a_file_is_one_line(tmp_path, capsys):
    from houghcore.cli.main import main

    s = syn.combine(syn.icosphere((0, 0, 0), 1.0, 2))
    mesh = tmp_path / "a.obj"
    write_obj(mesh, s.vertices, s.faces)
    blocker = tmp_path / "rep"
    blocker.write_text("keep me")
    assert main(["report", str(mesh), "-o", str(blocker)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rep" in err[0]
    assert blocker.read_text() == "keep me"

"""The public API: the notebook snippet of the README as written, lazy loading, the doctests."""

from __future__ import annotations

import doctest
import subprocess
import sys

import pytest
import trimesh

import houghcore
from houghcore import api, synthetic
from houghcore.closest import point_to_mesh_distance
from houghcore.io import load
from houghcore.synthetic import _csg, brep


def _can_stl(path):
    can = synthetic.weld(synthetic.combine(*synthetic.closed_cylinder(radius=0.5, height=2.0)))
    trimesh.Trimesh(can.vertices, can.faces, process=False).export(path)
    return can


def test_the_readme_snippet_runs_as_written(tmp_path, monkeypatch):
    _can_stl(tmp_path / "part.stl")
    monkeypatch.chdir(tmp_path)
    import houghcore as hc

    mesh = hc.load_mesh("part.stl")
    result = hc.detect(mesh, kinds="all", max_error=1e-3)
    model = hc.simplify(mesh, result)
    hc.write_simplified(model, "part.simplified.obj")

    kinds = sorted(p.kind for p in result.primitives)
    assert kinds == ["cylinder", "plane", "plane"]  # the wall and the two caps
    assert len(model.faces) == 0 and model.primitives == result.primitives
    text = (tmp_path / "part.simplified.obj").read_text()
    assert text.count("#cylinder") == 1 and text.count("#plane") == 2
    assert (tmp_path / "part.simplified.primitives.json").is_file()
    # the file alone rebuilds the can: within the budget of every input vertex
    rebuilt = hc.rebuild("part.simplified.obj")
    d = point_to_mesh_distance(mesh.vertices, rebuilt.vertices, rebuilt.faces)
    assert d.max() <= 1e-3 * mesh.diagonal


def test_table_counts_the_model_as_the_cli_does(tmp_path):
    can = _can_stl(tmp_path / "part.stl")
    mesh = houghcore.load_mesh(tmp_path / "part.stl")
    row = houghcore.table(houghcore.simplify(mesh, houghcore.detect(mesh, kinds="all")))
    assert (row.before.faces, row.after.faces) == (len(can.faces), 0)
    assert row.before.vertices == len(can.vertices)  # the soup welded back to the can's vertices


def test_primitives_chosen_by_hand_simplify_too():
    ball = synthetic.icosphere(radius=2.0, subdivisions=3)
    mesh = houghcore.from_arrays(ball.vertices, ball.faces)
    found = houghcore.detect(mesh)
    assert houghcore.simplify(mesh, list(found.primitives)).primitives == found.primitives
    assert len(houghcore.simplify(mesh, []).faces) == mesh.n_faces


def test_import_loads_the_api_only_on_first_use():
    code = (
        "import sys, houghcore\nbefore = 'houghcore.api' in sys.modules or 'numba' in sys.modules\n"
        "houghcore.detect\nprint(before, 'houghcore.api' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["False", "True"], out.stderr


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'detekt'"):
        houghcore.detekt  # noqa: B018


@pytest.mark.slow  # heavy: about 5 s or more on an idle core
@pytest.mark.parametrize("module", [houghcore, api, load, synthetic, _csg, brep], ids=lambda m: m.__name__)
def test_the_docstring_examples_hold(module):
    failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert attempted > 0 and failed == 0

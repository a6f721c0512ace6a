"""The error columns: decimation gets the simplified model's geometry bytes, not its texture's."""

import numpy as np

from houghcore import synthetic as syn
from houghcore.assess.assessment import geometry_bytes, with_error
from houghcore.detectors.engine import run
from houghcore.io.export import simplified_obj_text
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters
from houghcore.pipeline import simplify, table_row


def _scene():
    s = syn.combine(syn.icosphere((0, 0, 0), 1.0, 3), syn.box((2.5, 0, 0), (1.5, 1.5, 1.5), 3))
    return s.vertices, s.faces


def test_without_texture_the_target_is_the_after_size():
    v, f = _scene()
    mesh = from_arrays(v, f, number_format="%.6f")
    simp = simplify(mesh, run(mesh, Parameters()).primitives)
    assert (
        geometry_bytes(mesh, simp) == len(simplified_obj_text(mesh, simp).encode()) == table_row(mesh, simp).after.bytes
    )


def test_texture_coordinates_are_not_given_to_the_baseline():
    v, f = _scene()
    uv = np.random.default_rng(0).random((len(v), 2))
    plain = from_arrays(v, f, number_format="%.6f")
    textured = from_arrays(v, f, number_format="%.6f", texcoords=uv, face_texcoords=f)
    spheres = run(plain, Parameters()).primitives
    sp, st = simplify(plain, spheres), simplify(textured, spheres)
    assert table_row(textured, st).after.bytes > table_row(plain, sp).after.bytes  # the vt lines
    assert geometry_bytes(textured, st) == geometry_bytes(plain, sp)
    rp = with_error(plain, sp, table_row(plain, sp), samples=4000)
    rt = with_error(textured, st, table_row(textured, st), samples=4000)
    assert rt.baseline_hausdorff_pct == rp.baseline_hausdorff_pct > 0

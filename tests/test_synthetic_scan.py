"""The benchmark's scan-like scene: about the requested size, and its sphere is where it says."""

import numpy as np
import pytest

from houghcore import synthetic as S
from houghcore.detectors.engine import run
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters


@pytest.mark.parametrize("n", [5_000, 60_000])
def test_scan_has_about_the_requested_faces(n):
    scene = S.scan(n, noise=0)
    assert abs(len(scene.faces) - n) <= 0.01 * n
    assert [p.kind for p in scene.parts] == ["terrain", "sphere", "box"]


def test_the_scan_sphere_is_found_under_its_noise():
    scene = S.scan(60_000)
    mesh = from_arrays(scene.vertices, scene.faces)
    # the budget (5 % of the diagonal) is wider than the scan's noise: the sphere step is tested
    fit = run(mesh, Parameters(resolution=128, kinds=("sphere",), spheres=1, max_error=0.05)).primitives[0]
    assert np.linalg.norm(fit.center - (0, 0, 2.5)) <= 0.01 * 1.5
    assert abs(fit.radius - 1.5) <= 0.01 * 1.5
    truth = scene.faces_of(1)
    assert np.isin(fit.faces, truth).mean() >= 0.98 and np.isin(truth, fit.faces).mean() >= 0.9

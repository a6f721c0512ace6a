"""Shared fixtures, and one warm-up of the compiled kernels before any test; GUI tests get Xvfb
from tests/app/conftest.py."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_MODELS = REPO.parent / "shared" / "models"


def pytest_sessionstart(session) -> None:
    """Compile every kernel the engine runs once, here, or load it from numba's on-disk cache
    (``cache=True`` on every kernel; tests/test_layering.py checks it). Every later process
    of the run (the CLI and batch subprocesses, the viewer's worker threads) then loads them
    instead of compiling, and no test's timeout includes a compilation (a clean clone spends
    about 40 s here, a warm one about 3 s)."""
    from houghcore import synthetic as S
    from houghcore.api import detect, from_arrays
    from houghcore.assess.error import warmup as warm_error
    from houghcore.vote.dense import warmup as warm_votes

    warm_votes()
    warm_error()
    parts = (
        S.icosphere(radius=1.0, subdivisions=3),
        *S.closed_cylinder((3, 0, 0), 0.5, 2.0),
        S.cone((0, 3, 0), 30.0, 0.5, 2.0),
        S.torus((3, 3, 0), 1.0, 0.3),
        S.box((6, 0, 0), (1, 1, 1), 2),
    )
    scene = S.combine(*parts)
    detect(from_arrays(scene.vertices, scene.faces), kinds="all", objective="coverage")


@pytest.fixture
def shared_models() -> Path:
    """../shared/models, or skip when this checkout has no shared folder beside it."""
    if not (SHARED_MODELS / "cow.obj").is_file():
        pytest.skip(f"real meshes not available at {SHARED_MODELS}")
    return SHARED_MODELS

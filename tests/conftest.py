"""Shared fixtures; GUI tests get Xvfb from tests/app/conftest.py."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_MODELS = REPO.parent / "shared" / "models"


@pytest.fixture
def shared_models() -> Path:
    """../shared/models, or skip when this checkout has no shared folder beside it."""
    if not (SHARED_MODELS / "cow.obj").is_file():
        pytest.skip(f"real meshes not available at {SHARED_MODELS}")
    return SHARED_MODELS

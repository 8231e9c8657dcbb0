"""Shared test helpers: where the real-data fixtures are."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_FIXTURES = REPO.parent / "shared" / "fixtures"


@pytest.fixture
def shared_fixtures() -> Path:
    """`../shared/fixtures` (real files from public datasets); skips where it is absent."""
    if not SHARED_FIXTURES.is_dir():
        pytest.skip(f"{SHARED_FIXTURES} not present (it is in CI; a user's clone may lack it)")
    return SHARED_FIXTURES

"""Fixtures of the dataset tests: small LabelMe datasets written on the fly."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.labelme_folder import LabelMeFolder


@pytest.fixture
def labelme_folder(tmp_path: Path) -> LabelMeFolder:
    return LabelMeFolder(tmp_path / "labelme")


@pytest.fixture
def labelme_fixtures(shared_fixtures: Path) -> Path:
    return shared_fixtures / "labelme"

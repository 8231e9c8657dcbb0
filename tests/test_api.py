"""Every import docs/api.md lists works."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

API = Path(__file__).resolve().parents[1] / "docs" / "api.md"
IMPORTS = re.findall(r"^\| `(from semgrasp[\w.]* import [\w, ]+)`", API.read_text(), re.M)


def test_the_api_page_lists_imports():
    assert len(IMPORTS) >= 15


@pytest.mark.parametrize("statement", IMPORTS)
def test_every_listed_import_works(statement):
    module, names = re.fullmatch(r"from ([\w.]+) import ([\w, ]+)", statement).groups()
    imported = importlib.import_module(module)
    for name in names.split(","):
        assert hasattr(imported, name.strip()), f"{module} has no {name.strip()}"

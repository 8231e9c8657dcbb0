"""Every import docs/api.md lists works, and every old module name is the new module."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

import semgrasp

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


@pytest.mark.parametrize(("old", "new"), sorted(semgrasp.MOVED.items()))
def test_an_old_module_name_is_the_new_module(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_an_old_name_gives_the_same_objects():
    from semgrasp.geometry import grasp_iou
    from semgrasp.grasps.geometry import grasp_iou as moved
    from semgrasp.pipelines.task_grasp import GraspNet as Net
    from semgrasp.task_grasp_pipeline import GraspNet

    assert grasp_iou is moved and GraspNet is Net
    assert importlib.import_module("semgrasp.pipelines.task_grasp").__name__ == (
        "semgrasp.pipelines.task_grasp"
    )

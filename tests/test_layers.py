"""The layer contracts of pyproject.toml hold, imports inside functions counted
(`scripts/check_layers.py`, import-linter), and a layer that imports upwards is caught."""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(
    shutil.which("lint-imports", path=str(Path(sys.executable).parent)) is None,
    reason="import-linter is not installed (the dev extra: make setup installs it)",
)


def _checker():
    spec = importlib.util.spec_from_file_location(
        "check_layers", REPO / "scripts" / "check_layers.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_layer_contract_is_kept(tmp_path):
    checker = _checker()
    result = checker.lint(checker.package_tree(tmp_path))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 kept, 0 broken" in result.stdout


@pytest.mark.parametrize(
    ("module", "line", "contract"),
    [
        # a function-level import counts: the ground floor reaching up to the simulator
        ("semgrasp/core/errors.py", "def _up():\n    import semgrasp.sim.robot\n", "one layer"),
        ("semgrasp/sim/robot.py", "from semgrasp.models import build_model\n", "simulator"),
    ],
)
def test_an_import_against_the_layers_is_caught(tmp_path, module, line, contract):
    checker = _checker()
    tree = checker.package_tree(tmp_path)
    path = tree / module
    path.write_text(path.read_text() + "\n\n" + line)
    result = checker.lint(tree)
    assert result.returncode == 1
    broken = result.stdout.split("Broken contracts")[1]
    assert contract in broken, result.stdout


def test_a_folder_imported_by_its_own_name_says_what_to_import(monkeypatch):
    monkeypatch.syspath_prepend(str(REPO))
    for folder, package in (("datasets", "semgrasp.datasets"), ("eval", "semgrasp.eval")):
        with pytest.raises(ImportError, match=f"is the folder of {package}: import {package}"):
            importlib.import_module(folder)


def test_only_the_commands_print():
    """Below `semgrasp.commands` (and cli, demo, doctor) nothing writes to the terminal: the
    engine reports epochs through its `on_epoch` callback. The render probe is a script run in
    a child process whose stdout is its answer."""
    import ast

    allowed = {"sim/render_probe.py"}
    found = []
    for folder in (
        "toolkit/core",
        "toolkit/grasps",
        "toolkit/training",
        "toolkit/pipelines",
        "datasets",
        "models",
        "eval",
        "sim",
    ):
        for path in sorted((REPO / folder).rglob("*.py")):
            name = path.relative_to(REPO).as_posix()
            if name in allowed:
                continue
            for node in ast.walk(ast.parse(path.read_text(), name)):
                if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                    found.append(f"{name}:{node.lineno}")
    assert not found

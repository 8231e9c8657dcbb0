"""Both `pip install -e .` (what `make setup` does) and `pip install .` must give one namespace."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PARTS = {
    "semgrasp": "toolkit",
    "semgrasp.datasets": "datasets",
    "semgrasp.models": "models",
    "semgrasp.eval": "eval",
    "semgrasp.sim": "sim",
    "semgrasp.commands": "toolkit/commands",
    "semgrasp.core": "toolkit/core",
    "semgrasp.grasps": "toolkit/grasps",
    "semgrasp.training": "toolkit/training",
    "semgrasp.pipelines": "toolkit/pipelines",
}


def test_editable_install_maps_the_folders():
    import importlib

    for name, folder in PARTS.items():
        module = importlib.import_module(name)
        assert Path(module.__file__).resolve().parent == REPO / folder, name


def test_no_top_level_datasets_models_eval_installed():
    import importlib.util

    for name in ("models", "eval"):
        assert importlib.util.find_spec(name) is None, f"a top-level {name!r} package is installed"
    spec = importlib.util.find_spec("datasets")
    assert spec is None or REPO not in Path(spec.origin or "/").parents


@pytest.mark.slow
def test_regular_install_has_every_part(tmp_path):
    target = tmp_path / "site"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(REPO),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert build.returncode == 0, build.stderr
    names = ", ".join(sorted(PARTS))
    check = (
        f"import importlib, pathlib\n"
        f"for name in '{names}'.split(', '):\n"
        f"    module = importlib.import_module(name)\n"
        f"    print(name, pathlib.Path(module.__file__).resolve())\n"
    )
    # PYTHONPATH comes before site-packages, and the editable install's finder is consulted
    # after the path: every part must come from the regular install in `target`.
    result = subprocess.run(
        [sys.executable, "-c", check],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(target)},
    )
    assert result.returncode == 0, result.stderr
    for line in result.stdout.splitlines():
        name, where = line.split(" ", 1)
        assert Path(where).is_relative_to(target), line
    # Data files travel with the code: the object catalogue and the training recipes.
    assert (target / "semgrasp" / "datasets" / "catalogue.yaml").is_file()
    assert sorted(p.name for p in (target / "semgrasp" / "training" / "recipes").glob("*.yaml"))
    entry_points = next(target.glob("semgrasp-*.dist-info")) / "entry_points.txt"
    assert "semgrasp = semgrasp.cli:main" in entry_points.read_text()

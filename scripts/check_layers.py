"""Check semgrasp's layer contracts (pyproject.toml, ``[tool.importlinter]``) with import-linter.

The ``semgrasp`` namespace is spread over five folders (``package-dir``); import-linter reads
one package folder, so the package's ``.py`` files are first copied into one tree (``toolkit/``
as ``semgrasp/``, ``datasets/`` as ``semgrasp/datasets/``, …), then ``lint-imports`` runs on it.

    python scripts/check_layers.py            # exit 0 when every contract is kept
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FOLDERS = {
    "toolkit": "semgrasp",
    "datasets": "semgrasp/datasets",
    "models": "semgrasp/models",
    "eval": "semgrasp/eval",
    "sim": "semgrasp/sim",
}


def package_tree(destination: Path, repo: Path = REPO) -> Path:
    """Copy the package's ``.py`` files of `repo` into `destination` as one ``semgrasp/``
    tree; returns `destination`."""
    for folder, target in FOLDERS.items():
        for source in (repo / folder).rglob("*.py"):
            if "__pycache__" in source.parts:
                continue
            path = destination / target / source.relative_to(repo / folder)
            path.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, path)
    return destination


def lint(tree: Path, config: Path = REPO / "pyproject.toml") -> subprocess.CompletedProcess:
    """``lint-imports`` on the package tree `tree` (its output captured)."""
    command = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if command is None:
        raise SystemExit("lint-imports not found: pip install import-linter (the dev extra)")
    environment = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [command, str(config), "--no-cache"],
        cwd=tree,
        env=environment,
        capture_output=True,
        text=True,
    )


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="semgrasp-layers-") as scratch:
        result = lint(package_tree(Path(scratch)))
    sys.stdout.write(result.stdout)
    sys.stderr.write(result.stderr)
    return result.returncode


if __name__ == "__main__":
    raise SystemExit(main())

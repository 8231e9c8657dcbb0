"""semgrasp: dataset and evaluation toolkit for task-oriented robotic grasping.

The core namespace imports nothing heavy (no torch, no SAPIEN) so that the command line
starts fast and `semgrasp --help` works even when an optional part is broken.
"""

import importlib
import importlib.util
import sys

if __name__ != "semgrasp":  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp: import semgrasp instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

from semgrasp.core.errors import DataError, SemgraspError

__version__ = "0.1.0"

__all__ = ["DataError", "SemgraspError", "__version__"]

# Modules of the root package before it was split into layers (docs/development.md), under
# their new names. The old name imports the same module object, for code written against
# 0.1.0 (docs/api.md); semgrasp itself never uses them (tests/test_layers.py).
MOVED = {
    **{
        f"semgrasp.{m}": f"semgrasp.core.{m}"
        for m in (
            "atomic",
            "config",
            "csv_safe",
            "errors",
            "image_io",
            "locks",
            "ownership",
            "paths",
            "records",
            "vulkan",
        )
    },
    **{
        f"semgrasp.{m}": f"semgrasp.grasps.{m}" for m in ("geometry", "grasp_anchors", "grasp_maps")
    },
    **{
        f"semgrasp.{m}": f"semgrasp.training.{m}"
        for m in (
            "detection_task",
            "distributed",
            "engine",
            "grasp_task",
            "segmentation_task",
        )
    },
    "semgrasp.checkpoint": "semgrasp.models.checkpoint",
    "semgrasp.task_grasp_pipeline": "semgrasp.pipelines.task_grasp",
    "semgrasp.yolo_gg_pipeline": "semgrasp.pipelines.yolo_gg",
    "semgrasp.zoo_scoring": "semgrasp.pipelines.zoo_scoring",
}


class _MovedModules:
    """Finds an old name of `MOVED` and puts the module of its new name in its place (a
    meta-path finder and loader by protocol: importing importlib.abc for its base classes
    would cost every command ~15 ms of start-up)."""

    def find_spec(self, name, path=None, target=None):
        return importlib.util.spec_from_loader(name, self) if name in MOVED else None

    def create_module(self, spec):
        return None  # the default module object; exec_module replaces it

    def exec_module(self, module):
        # the import system returns what sys.modules holds under the name once this returns
        sys.modules[module.__name__] = importlib.import_module(MOVED[module.__name__])


sys.meta_path.append(_MovedModules())

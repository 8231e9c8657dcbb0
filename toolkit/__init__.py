"""semgrasp: dataset and evaluation toolkit for task-oriented robotic grasping.

The core namespace imports nothing heavy (no torch, no SAPIEN) so that the command line
starts fast and `semgrasp --help` works even when an optional part is broken.
"""

if __name__ != "semgrasp":  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp: import semgrasp instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

from semgrasp.core.errors import DataError, SemgraspError

__version__ = "0.1.0"

__all__ = ["DataError", "SemgraspError", "__version__"]

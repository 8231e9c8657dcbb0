"""semgrasp: dataset and evaluation toolkit for task-oriented robotic grasping.

The core namespace imports nothing heavy (no torch, no SAPIEN) so that the command line
starts fast and `semgrasp --help` works even when an optional part is broken.
"""

from semgrasp.errors import DataError, SemgraspError

__version__ = "0.1.0"

__all__ = ["DataError", "SemgraspError", "__version__"]

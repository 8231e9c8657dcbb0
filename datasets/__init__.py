"""semgrasp.datasets: the data model, one reader/writer per format, splits, augmentation."""

if (
    __name__ != "semgrasp.datasets"
):  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp.datasets: import semgrasp.datasets instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

# The data model, imported on first use (PEP 562) so that importing a light submodule such as
# `semgrasp.datasets.formats` (the registry, read by `--help`) does not import numpy.
_SAMPLE_NAMES = ("Sample", "Instance", "DataWarning", "as_grasps", "empty_grasps")


def __getattr__(name: str):
    if name in _SAMPLE_NAMES:
        from semgrasp.datasets import sample

        return getattr(sample, name)
    raise AttributeError(f"module 'semgrasp.datasets' has no attribute {name!r}")

"""semgrasp.eval: segmentation, grasp and detection metrics, benchmarks, reports, CI scoring."""

if __name__ != "semgrasp.eval":  # the folder imported by its own name (from the repository root)
    raise ImportError(
        f"{__name__!r} is the folder of semgrasp.eval: import semgrasp.eval instead "
        "(`pip install -e .` or `make setup` makes it importable)"
    )

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # for type checkers and editors; at run time see __getattr__
    from semgrasp.eval.record_frame import load_records as load_records
    from semgrasp.eval.rectangle_metric import RectangleMetric as RectangleMetric
    from semgrasp.eval.segmentation_metric import SegmentationMetric as SegmentationMetric

# Exported lazily (PEP 562), so importing semgrasp.eval needs no numpy: the package imports
# without site-packages (tests/test_packaging.py) and `semgrasp --help` stays light.
_EXPORTS = {
    "load_records": "semgrasp.eval.record_frame",
    "RectangleMetric": "semgrasp.eval.rectangle_metric",
    "SegmentationMetric": "semgrasp.eval.segmentation_metric",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

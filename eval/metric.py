"""The one metric protocol: every metric of semgrasp (`SegmentationMetric`, `RectangleMetric`,
`DetectionMetric`, `TaskGraspMetric`) has these methods, and the training engine consumes them
directly (no adapter).

Like pycocotools' COCOeval: ``update(...)`` accumulates (its arguments are the metric's own:
label maps, grasps, boxes), ``compute()`` returns the results (arrays and per-item tables
included), ``summary()`` the JSON-ready numbers a record or a metrics line holds. ``reset()``
forgets everything; ``merge(other)`` adds another metric's results (of the same settings) to
this one; ``state_dict()`` is numeric state that **adds up across processes** — summing the
states of metrics that saw disjoint items and loading the sum with ``load_state_dict`` gives
the summary of all the items (what the engine does under DistributedDataParallel). Per-item
tables (which image was correct) are not in that state: after a load they hold only this
process's items.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Metric(Protocol):
    def update(self, *args: Any, **kwargs: Any) -> Any: ...

    def compute(self) -> dict[str, Any]: ...

    def summary(self) -> dict[str, Any]: ...

    def reset(self) -> None: ...

    def merge(self, other: Any) -> None: ...

    def state_dict(self) -> dict[str, np.ndarray]: ...

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None: ...

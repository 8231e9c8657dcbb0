"""Task-oriented grasp scoring in clutter: does the method grasp the object it was asked for?

For each image and each target class present in it with grasp labels, every method predicts
one grasp (``.predict(rgb, depth, target)``-style, a `semgrasp.pipelines.task_grasp.GraspResult`).
A prediction counts only if it matches (rectangle metric: angle < 30°, IoU > 0.25, top-1) a
ground-truth rectangle of an instance **of the target class**; a grasp on another object, or no
grasp, is wrong. `TaskGraspMetric` accumulates per method (``update`` / ``compute`` /
``record``); `task_queries` lists the (image, target) pairs of a sample.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.core.parallel import LOCAL, Backend, parallel_map, worker_state
from semgrasp.datasets.sample import Sample, as_grasps

Method = Callable[[np.ndarray, np.ndarray, str, "GroundTruth"], Any]


@dataclass(frozen=True)
class GroundTruth:
    """What is true of one (image, target) query, for the methods that are given it (the
    ground-truth rows: perfect segmentation or detection; the simulator's oracle): `mask` the
    target class's H×W bool pixels, `box` (x, y, w, h pixels) of its largest object, or None,
    `background` the support surface's H×W bool pixels (None: unknown), `scene` whatever else
    the source knows (the simulator's `semgrasp.sim.robot.Observation`)."""

    mask: np.ndarray | None = None
    box: tuple[float, float, float, float] | None = None
    background: np.ndarray | None = None
    scene: Any = None


def task_queries(sample: Sample) -> list[tuple[str, np.ndarray, np.ndarray, tuple[float, ...]]]:
    """``(target class, its ground-truth grasps (N, 5), its H×W mask, the box (x, y, w, h) of
    its largest instance)`` for each class present in `sample` with grasp labels."""
    queries = []
    for class_id in sorted({inst.class_id for inst in sample.instances}):
        members = [inst for inst in sample.instances if inst.class_id == class_id]
        grasps = np.concatenate([as_grasps(inst.grasps) for inst in members])
        if not len(grasps):
            continue
        mask = np.logical_or.reduce([inst.mask for inst in members])
        largest = max(members, key=lambda inst: int(inst.mask.sum()))
        queries.append((sample.class_names[class_id], grasps, mask, largest.mask_bbox()))
    return queries


class TaskGraspMetric:
    """Target-object accuracy per method (module docstring), with absent-grasp reasons."""

    def __init__(self) -> None:
        from semgrasp.eval.rectangle_metric import RectangleMetric

        self._metric = RectangleMetric
        self.reset()

    def reset(self) -> None:
        self.metrics: dict[str, Any] = {}
        self.no_grasp: dict[str, int] = {}
        self.times: dict[str, list[float]] = {}  # seconds per query (its median is no total)

    def update(self, method: str, result: Any, gt: np.ndarray, *, image_id: Any) -> bool:
        metric = self.metrics.setdefault(method, self._metric())
        self.no_grasp.setdefault(method, 0)
        if result.grasp is None:
            self.no_grasp[method] += 1
            pred, scores = np.zeros((0, 5)), None
        else:
            pred, scores = np.asarray(result.grasp)[None], None
        self.times.setdefault(method, []).append(float(result.times.get("total", 0.0)))
        return bool(metric.update(pred, scores, gt, image_id=image_id))

    def compute(self) -> dict[str, dict[str, Any]]:
        """{method: accuracy, n, correct, no_grasp (queries without a grasp), median_ms}."""
        out = {}
        for method, metric in self.metrics.items():
            result = metric.compute()
            out[method] = {
                "accuracy": result["accuracy"],
                "n": result["n"],
                "correct": result["correct"],
                "no_grasp": self.no_grasp[method],
                "median_ms": (
                    float(np.median(self.times[method]) * 1000.0) if self.times[method] else None
                ),
                "per_query": {str(k): v for k, v in result["per_image"].items()},
            }
        return out

    def summary(self) -> dict[str, dict[str, Any]]:
        """`compute()` without the per-query tables."""
        return {
            method: {k: v for k, v in result.items() if k != "per_query"}
            for method, result in self.compute().items()
        }

    def merge(self, other: TaskGraspMetric) -> None:
        """Add `other`'s queries (of other images) to this metric, method by method."""
        for method, metric in other.metrics.items():
            self.metrics.setdefault(method, self._metric()).merge(metric)
            self.no_grasp[method] = self.no_grasp.get(method, 0) + other.no_grasp[method]
            self.times.setdefault(method, []).extend(other.times[method])

    def state_dict(self) -> dict[str, np.ndarray]:
        """Per method (keys ``<method>/<total>``) the rectangle metric's totals and the
        queries without a grasp: additive across processes that scored the same methods."""
        state = {}
        for method, metric in self.metrics.items():
            state |= {f"{method}/{k}": v for k, v in metric.state_dict().items()}
            state[f"{method}/no_grasp"] = np.array([self.no_grasp[method]], np.float64)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        for key, value in state.items():
            method, _, total = key.rpartition("/")
            metric = self.metrics.setdefault(method, self._metric())
            self.times.setdefault(method, [])
            if total == "no_grasp":
                self.no_grasp[method] = int(np.asarray(value).reshape(-1)[0])
            else:
                metric.totals[total] = float(np.asarray(value).reshape(-1)[0])

    def record(self, **fields: Any) -> dict[str, Any]:
        from semgrasp.core.records import make_record

        return make_record("eval.task_grasp", **fields, methods=self.compute())


def evaluate_task_grasp(
    source: Sequence[Sample],
    methods: Mapping[str, Method] | Callable[[], Mapping[str, Method]],
    *,
    workers: int | str = 1,
    backend: Backend = LOCAL,
) -> TaskGraspMetric:
    """Score every method on every (image, target) query of `source`.

    A method is called as ``method(rgb, depth, target, truth)`` (`semgrasp.pipelines.methods`;
    `truth` a `GroundTruth` that only the ground-truth rows read) and returns a `GraspResult`.
    `methods` maps row names to methods, or is a function of no arguments that builds that
    mapping: what `workers` > 1 processes (spawned, or Ray actors of `backend`) need, each
    building its own models once (it and `source` must pickle). The images are scored in
    order and the metric is the same for any worker count.
    """
    metric = TaskGraspMetric()
    state = {"source": source, "methods": methods}
    for updates in parallel_map(
        _score_image,
        list(range(len(source))),
        workers=workers,
        state=state,
        spawn=True,
        backend=backend,
    ):
        for name, result, grasps, image_id in updates:
            metric.update(name, result, grasps, image_id=image_id)
    return metric


def _score_image(index: int) -> list[tuple[str, Any, np.ndarray, str]]:
    """``(method, result, ground-truth grasps, query id)`` of every query of image `index`."""
    state = worker_state()
    if callable(state["methods"]):
        state["methods"] = state["methods"]()  # this worker's models, built once
    sample = state["source"][index]
    sample.load_image()
    background = None if sample.semantic is None else sample.semantic == 0
    updates = []
    for target, grasps, mask, box in task_queries(sample):
        truth = GroundTruth(mask=mask, box=box, background=background)
        for name, method in state["methods"].items():
            result = method(sample.image, sample.depth, target, truth)
            updates.append((name, result, grasps, f"{sample.stem}:{target}"))
    return updates

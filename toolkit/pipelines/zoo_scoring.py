"""Scoring a zoo model on benchmark data, the numbers its manifest records are checked against.

`score_model(checkpoint, data, split)` measures one checkpoint on one split of a clutter folder
(`semgrasp synth --benchmark`), by task:

* ``segmentation``: ``miou``, ``mpa``, ``aacc`` (main paper equations 16–17, `SegmentationMetric`)
  at the checkpoint's input size;
* ``grasp``: the rectangle metric's ``accuracy`` (top-1, 30°, IoU > 0.25) and
  ``opening_error_mean`` of `semgrasp.eval.grasp_eval.evaluate_grasp_net` — one item per image
  for whole-image networks, one per object (its true mask) for mask-guided ones;
* ``detection``: COCO ``map`` / ``map50`` and ``precision`` / ``recall`` at score ≥ 0.5.

`rescore(entry, data, split, key)` compares those with ``entry.records[key]``: equal within
`TOLERANCE` (absolute, per number) or one item of the record's ``n`` (1 / n), whichever is
larger, and counts (``n``) within one item or 5 %. The records are measured from the shipped
file on the same regenerated images, but those images are regenerated on the machine at hand:
PhysX settles the clutter and lavapipe renders it with the CPU's own instruction set, so on
another CPU an object can come to rest a little differently and one query or detection can
change (measured 2026-12-19 on an AMD EPYC with AVX2: 41 queries of clutter-v1/test[:4] where
the records hold 42, and SSDlite's precision 7/9 where they hold 7/10). Wrong or damaged
weights miss by far more.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

TOLERANCE = 0.02
HEADLINE = {
    "segmentation": ("miou", "mpa", "aacc"),
    "grasp": ("accuracy", "opening_error_mean"),
    "detection": ("map", "map50", "precision", "recall"),
}


def score_model(
    checkpoint: str | os.PathLike[str], data: str | os.PathLike[str], split: str
) -> dict[str, Any]:
    """The headline numbers (`HEADLINE`) of `checkpoint` on `split` of `data`, plus ``n``."""
    from semgrasp.core.errors import SemgraspError
    from semgrasp.models.checkpoint import load_checkpoint

    task = load_checkpoint(checkpoint).get("task")
    scorers = {"segmentation": _segmentation, "grasp": _grasp, "detection": _detection}
    if task not in scorers:
        raise SemgraspError(f"{checkpoint}: no scorer for task {task!r}")
    return scorers[task](checkpoint, data, split)


def _segmentation(checkpoint, data, split) -> dict[str, Any]:
    from semgrasp.datasets.segmentation_dataset import VOCSource
    from semgrasp.pipelines.task_grasp import load_segmenter
    from semgrasp.training.segmentation_task import score_segmenter

    segmenter, classes = load_segmenter(checkpoint)
    source = VOCSource(data, split)
    summary = score_segmenter(segmenter, source, classes).summary()
    return {key: summary[key] for key in HEADLINE["segmentation"]} | {"n": len(source)}


def _grasp(checkpoint, data, split) -> dict[str, Any]:
    from semgrasp.datasets.grasp_dataset import ClutterSource
    from semgrasp.eval.grasp_eval import evaluate_grasp_net
    from semgrasp.pipelines.task_grasp import GraspNet

    result = evaluate_grasp_net(GraspNet.from_checkpoint(checkpoint), ClutterSource(data, split))
    return {key: result[key] for key in HEADLINE["grasp"]} | {"n": result["n"]}


def _detection(checkpoint, data, split) -> dict[str, Any]:
    from semgrasp.datasets.grasp_dataset import ClutterSource
    from semgrasp.models.detector import Detector
    from semgrasp.training.detection_task import score_detector

    source = ClutterSource(data, split)
    metric, _ = score_detector(Detector.from_checkpoint(checkpoint), source, score_threshold=0.5)
    result = metric.compute()
    return {key: result[key] for key in HEADLINE["detection"]} | {"n": len(source)}


COUNT_SLACK = 0.05  # counts may differ by one item or this share (module docstring)


def differences(measured: dict[str, Any], recorded: dict[str, Any]) -> list[str]:
    """The numbers of `recorded` that `measured` (both `jsonable`) misses by more than
    `TOLERANCE` or one item in ``n`` (whichever is larger); counts (``n``) may differ by one
    item or `COUNT_SLACK`; missing values (None) must be equal."""
    problems = []
    count = recorded.get("n")
    slack = max(TOLERANCE, 1 / count) if count else TOLERANCE
    for key, want in recorded.items():
        got = measured.get(key)
        if want is None or got is None:
            if got != want:
                problems.append(f"{key} {got} ≠ recorded {want}")
        elif key == "n":
            allowed = max(1, round(COUNT_SLACK * want))
            if abs(int(got) - int(want)) > allowed:
                problems.append(f"{key} {got} ≠ recorded {want} (± {allowed})")
        elif abs(float(got) - float(want)) > slack:
            problems.append(f"{key} {got} ≠ recorded {want} (± {slack:.3g})")
    return problems


def jsonable(values: dict[str, Any]) -> dict[str, Any]:
    """NaN → None and numpy numbers → Python ones, for the manifest."""
    out = {}
    for key, value in values.items():
        if isinstance(value, (float, np.floating)):
            value = None if math.isnan(float(value)) else round(float(value), 6)
        elif isinstance(value, np.integer):
            value = int(value)
        out[key] = value
    return out

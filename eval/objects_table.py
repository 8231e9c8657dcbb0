"""YOLO–GG's Table 4: recognition accuracy, recognition time and grasp accuracy against the
number of objects in the image.

Images are grouped by their number of annotated objects. Per group: ``recognition_accuracy``
is `semgrasp.eval.detection_metric.DetectionMetric`'s TP / (TP + FP + FN) at the confidence
threshold (IoU ≥ 0.5, right class: every misdetection and omission counts against it),
``recognition_ms`` the detector's median time per image (batch 1), and ``grasp_accuracy``
the task-oriented accuracy of one method's queries on those images (`semgrasp.eval.
task_grasp`: a grasp matching a rectangle of the target class).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from semgrasp.core.class_match import ClassOrderNote


def objects_table(
    source: Sequence[Any],
    detector: Any,
    per_query: Mapping[str, bool],
    *,
    score_threshold: float = 0.5,
) -> list[dict[str, Any]]:
    """Rows, by increasing object count (module docstring). `per_query` maps the task-grasp
    query ids ``"<stem>:<target>"`` to correct / not, for the method scored."""
    from semgrasp.datasets.class_matching import match_source
    from semgrasp.datasets.sample import sample_boxes
    from semgrasp.eval.detection_metric import DetectionMetric

    with warnings.catch_warnings():  # the command noted a class order when it loaded the model
        warnings.simplefilter("ignore", ClassOrderNote)
        source = match_source(
            source, detector.classes, classes_from="the detector", source_from="the data"
        )
    groups: dict[int, list[tuple[Any, np.ndarray, np.ndarray, Any]]] = {}
    for index in range(len(source)):
        sample = source[index]
        detections = detector(sample.load_image())
        boxes, labels = sample_boxes(sample)
        groups.setdefault(len(labels), []).append((sample.stem, boxes, labels, detections))
    rows = []
    for count in sorted(groups):
        members = groups[count]
        metric = DetectionMetric(len(members), detector.classes, score_threshold=score_threshold)
        for k, (_, boxes, labels, found) in enumerate(members):
            metric.update(k, found.boxes, found.scores, found.labels, boxes, labels)
        result = metric.compute()
        stems = {stem for stem, *_ in members}
        grasps = [ok for key, ok in per_query.items() if key.rsplit(":", 1)[0] in stems]
        rows.append(
            {
                "objects": count,
                "images": len(members),
                "recognition_accuracy": result["recognition_accuracy"],
                "misdetections": result["misdetections"],
                "omissions": result["omissions"],
                "recognition_ms": float(np.median([f.seconds for *_, f in members]) * 1000.0),
                "grasp_accuracy": float(np.mean(grasps)) if grasps else float("nan"),
                "grasp_queries": len(grasps),
            }
        )
    return rows

"""Box-detection scores: COCO mAP through pycocotools' COCOeval, and YOLO–GG's error counts.

`DetectionMetric(num_images, class_names)` accumulates, per image index, the detections
(``x, y, w, h`` pixels in the COCO convention, score, class id) and the ground-truth boxes;
``compute()`` returns:

* ``map`` (AP@[.5:.95]), ``map50``, ``map75`` and ``ap50_per_class``: pycocotools' COCOeval
  (``iouType="bbox"``, up to 100 detections per image), exactly as COCO scores detectors;
* at the confidence threshold `score_threshold` (detections scoring at least it) and IoU
  ≥ `iou_threshold`: each detection, strongest first, is matched to the unmatched
  ground-truth box of its class it overlaps most; ``tp`` the matched ones, ``precision`` =
  TP / (TP + FP), ``recall`` = TP / (TP + FN) (YOLO–GG's equations); ``misdetections`` the
  unmatched detections — ``wrong_class`` where an unmatched object of another class lies
  under it (IoU ≥ the threshold), ``false_box`` otherwise — and ``omissions`` the objects no
  detection matched (YOLO–GG's Table 1); ``recognition_accuracy`` = TP / (TP + FP + FN).

Classes absent from the ground truth of the split are left out of the mean (COCOeval's rule).
The state is dense arrays indexed by image, so states of disjoint image shards add up
(the engine's all-reduce under torchrun).
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Sequence
from typing import Any

import numpy as np


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, M) IoU of (N, 4) and (M, 4) ``x, y, w, h`` boxes."""
    a, b = np.asarray(a, np.float64).reshape(-1, 4), np.asarray(b, np.float64).reshape(-1, 4)
    x0 = np.maximum(a[:, None, 0], b[None, :, 0])
    y0 = np.maximum(a[:, None, 1], b[None, :, 1])
    x1 = np.minimum(a[:, None, 0] + a[:, None, 2], b[None, :, 0] + b[None, :, 2])
    y1 = np.minimum(a[:, None, 1] + a[:, None, 3], b[None, :, 1] + b[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    union = (a[:, 2] * a[:, 3])[:, None] + (b[:, 2] * b[:, 3])[None, :] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def match_counts(
    boxes: np.ndarray,
    scores: np.ndarray,
    labels: np.ndarray,
    gt_boxes: np.ndarray,
    gt_labels: np.ndarray,
    *,
    score_threshold: float,
    iou_threshold: float = 0.5,
) -> dict[str, int]:
    """One image's ``tp``, ``wrong_class``, ``false_box`` and ``omissions`` (module docstring)."""
    keep = np.flatnonzero(np.asarray(scores) >= score_threshold)
    keep = keep[np.argsort(-np.asarray(scores)[keep], kind="stable")]
    boxes, labels = np.asarray(boxes).reshape(-1, 4)[keep], np.asarray(labels)[keep]
    gt_labels = np.asarray(gt_labels)
    iou = box_iou(boxes, gt_boxes)
    matched = np.zeros(len(gt_labels), bool)
    counts = {"tp": 0, "wrong_class": 0, "false_box": 0, "omissions": 0}
    unmatched = []
    for k in range(len(boxes)):
        candidates = np.where((gt_labels == labels[k]) & ~matched, iou[k], -1.0)
        best = int(np.argmax(candidates)) if len(candidates) else -1
        if best >= 0 and candidates[best] >= iou_threshold:
            matched[best] = True
            counts["tp"] += 1
        else:
            unmatched.append(k)
    for k in unmatched:
        other = (gt_labels != labels[k]) & ~matched & (iou[k] >= iou_threshold)
        counts["wrong_class" if other.any() else "false_box"] += 1
    counts["omissions"] = int((~matched).sum())
    return counts


class DetectionMetric:
    """COCO mAP and YOLO–GG's counts over a split (module docstring).

    `class_names[0]` is the background; ids 1..N are the classes. At most `max_detections`
    detections (the strongest) per image *and class* — COCOeval's ``maxDets``, which it applies
    per image and category — and `max_objects` ground-truth boxes are kept per image.
    """

    def __init__(
        self,
        num_images: int,
        class_names: Sequence[str],
        *,
        score_threshold: float = 0.5,
        iou_threshold: float = 0.5,
        max_detections: int = 100,
        max_objects: int = 100,
    ) -> None:
        self.class_names = list(class_names)
        self.score_threshold = float(score_threshold)
        self.iou_threshold = float(iou_threshold)
        # columns: x, y, w, h, score, class id (0 = empty slot) / x, y, w, h, class id
        self.max_detections = int(max_detections)
        slots = self.max_detections * max(len(self.class_names) - 1, 1)
        self.detections = np.zeros((num_images, slots, 6))
        self.objects = np.zeros((num_images, max_objects, 5))
        self.seen = np.zeros(num_images, np.int64)

    def reset(self) -> None:
        self.detections[:] = 0.0
        self.objects[:] = 0.0
        self.seen[:] = 0

    def merge(self, other: DetectionMetric) -> None:
        """Take `other`'s images (each image is scored by one metric: another process's share
        of the split, the same number of images and slots)."""
        if other.detections.shape != self.detections.shape:
            raise ValueError("cannot merge detection metrics of different sizes")
        taken = other.seen > 0
        self.detections[taken] = other.detections[taken]
        self.objects[taken] = other.objects[taken]
        self.seen[taken] = 1

    def update(
        self,
        image: int,
        boxes: np.ndarray,
        scores: np.ndarray,
        labels: np.ndarray,
        gt_boxes: np.ndarray,
        gt_labels: np.ndarray,
    ) -> None:
        """Record image `image`'s detections and ground truth (boxes ``x, y, w, h`` pixels)."""
        boxes, gt_boxes = np.asarray(boxes).reshape(-1, 4), np.asarray(gt_boxes).reshape(-1, 4)
        scores, labels, gt_labels = np.asarray(scores), np.asarray(labels), np.asarray(gt_labels)
        if len(gt_labels) > self.objects.shape[1]:
            raise ValueError(f"image {image}: more than {self.objects.shape[1]} objects")
        if np.any(labels < 1) or np.any(gt_labels < 1):
            raise ValueError(f"image {image}: class ids must be ≥ 1 (0 is the background)")
        order = np.argsort(-scores, kind="stable")
        rank = np.zeros(len(order), np.int64)  # each detection's rank within its class
        for label in np.unique(labels):
            members = order[labels[order] == label]
            rank[members] = np.arange(len(members))
        order = order[rank[order] < self.max_detections][: self.detections.shape[1]]
        self.detections[image] = 0.0
        self.objects[image] = 0.0
        self.detections[image, : len(order)] = np.column_stack(
            [boxes[order], scores[order], labels[order]]
        )
        self.objects[image, : len(gt_labels)] = np.column_stack([gt_boxes, gt_labels])
        self.seen[image] = 1

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"detections": self.detections, "objects": self.objects, "seen": self.seen}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.detections = np.asarray(state["detections"], np.float64)
        self.objects = np.asarray(state["objects"], np.float64)
        self.seen = np.asarray(state["seen"], np.int64)

    def _image_rows(self, image: int) -> tuple[np.ndarray, np.ndarray]:
        detections = self.detections[image]
        objects = self.objects[image]
        return detections[detections[:, 5] > 0], objects[objects[:, 4] > 0]

    def coco_scores(self) -> dict[str, Any]:
        """COCOeval's AP@[.5:.95], AP@.5, AP@.75 and per-class AP@.5 (NaN without objects)."""
        from pycocotools.coco import COCO
        from pycocotools.cocoeval import COCOeval

        images = [int(i) for i in np.flatnonzero(self.seen)]
        annotations, results = [], []
        for image in images:
            detections, objects = self._image_rows(image)
            for x, y, w, h, label in objects:
                annotations.append(
                    {
                        "id": len(annotations) + 1,
                        "image_id": image,
                        "category_id": int(label),
                        "bbox": [x, y, w, h],
                        "area": w * h,
                        "iscrowd": 0,
                    }
                )
            for x, y, w, h, score, label in detections:
                results.append(
                    {
                        "image_id": image,
                        "category_id": int(label),
                        "bbox": [x, y, w, h],
                        "score": score,
                    }
                )
        empty = {"map": float("nan"), "map50": float("nan"), "map75": float("nan")}
        if not annotations:
            return {**empty, "ap50_per_class": {}}
        if not results:
            return {"map": 0.0, "map50": 0.0, "map75": 0.0, "ap50_per_class": {}}
        quiet = io.StringIO()
        with contextlib.redirect_stdout(quiet):
            truth = COCO()
            truth.dataset = {
                "images": [{"id": image} for image in images],
                "annotations": annotations,
                "categories": [
                    {"id": k, "name": name} for k, name in enumerate(self.class_names) if k > 0
                ],
            }
            truth.createIndex()
            evaluation = COCOeval(truth, truth.loadRes(results), iouType="bbox")
            evaluation.evaluate()
            evaluation.accumulate()
            evaluation.summarize()
        # precision: [iou thresholds, recall points, classes, area ranges, max dets]
        precision = evaluation.eval["precision"][0, :, :, 0, -1]
        per_class = {}
        for column, class_id in enumerate(evaluation.params.catIds):
            values = precision[:, column]
            if (values > -1).any():
                per_class[self.class_names[class_id]] = float(values[values > -1].mean())
        stats = evaluation.stats
        return {
            "map": float(stats[0]),
            "map50": float(stats[1]),
            "map75": float(stats[2]),
            "ap50_per_class": per_class,
        }

    def threshold_counts(self) -> dict[str, int]:
        """TP, misdetections (wrong class, false box) and omissions summed over the images."""
        total = {"tp": 0, "wrong_class": 0, "false_box": 0, "omissions": 0, "objects": 0}
        for image in np.flatnonzero(self.seen):
            detections, objects = self._image_rows(int(image))
            counts = match_counts(
                detections[:, :4],
                detections[:, 4],
                detections[:, 5].astype(np.int64),
                objects[:, :4],
                objects[:, 4].astype(np.int64),
                score_threshold=self.score_threshold,
                iou_threshold=self.iou_threshold,
            )
            for key, value in counts.items():
                total[key] += value
            total["objects"] += len(objects)
        return total

    def compute(self) -> dict[str, Any]:
        counts = self.threshold_counts()
        tp, fn = counts["tp"], counts["omissions"]
        fp = counts["wrong_class"] + counts["false_box"]
        nan = float("nan")
        return {
            **self.coco_scores(),
            "precision": tp / (tp + fp) if tp + fp else nan,
            "recall": tp / (tp + fn) if tp + fn else nan,
            "recognition_accuracy": tp / (tp + fp + fn) if tp + fp + fn else nan,
            "tp": tp,
            "misdetections": fp,
            "wrong_class": counts["wrong_class"],
            "false_box": counts["false_box"],
            "omissions": fn,
            "objects": counts["objects"],
            "images": int(self.seen.sum()),
            "score_threshold": self.score_threshold,
            "iou_threshold": self.iou_threshold,
        }

    def summary(self) -> dict[str, Any]:
        return self.compute()

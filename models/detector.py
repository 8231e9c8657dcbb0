"""SSDlite320-MobileNetV3 box detectors, trained from scratch, and their inference wrapper.

`build_ssdlite(num_classes, size=320, width_mult=1.0, min_ratio=0.2)` is torchvision's
``ssdlite320_mobilenet_v3_large(weights=None, weights_backbone=None)`` — the SSD of the main
paper's SSD-GRCNN baseline, and the one-stage detector that plays YOLOv3's part in YOLO–GG
(torchvision ships no YOLO; docs/detection.md says why this stand-in). Two options make it fit
small images on a CPU: `size` (the square the input is resized to; torchvision's 320 by
default) and `width_mult` (the MobileNetV3 channel multiplier). `min_ratio` is the smallest
default box as a fraction of the input side (torchvision: 0.2), lowered for small objects.
`num_classes` counts the background (label 0), as in torchvision.

`Detector` runs a trained model on H×W×3 uint8 RGB images and returns `Detections` in image
pixels: boxes ``(x, y, w, h)`` in the COCO convention (top-left corner, docs/conventions.md),
class ids indexing `Detector.classes` (``classes[0]`` is ``_background_``), scores in [0, 1].
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from semgrasp.core.clock import device_clock


def build_ssdlite(
    num_classes: int,
    *,
    size: int = 320,
    width_mult: float = 1.0,
    min_ratio: float = 0.2,
    max_ratio: float = 0.95,
    score_thresh: float = 0.001,
    nms_thresh: float = 0.55,
    detections_per_img: int = 100,
    bn_momentum: float = 0.03,
) -> nn.Module:
    """torchvision's SSDlite320-MobileNetV3-Large with random weights (module docstring).

    `bn_momentum`: the batch-norm running-statistics momentum (torchvision's 0.03 suits long
    runs; short runs from scratch need more, or the statistics lag the weights)."""
    from functools import partial

    from torchvision.models.detection import ssdlite320_mobilenet_v3_large
    from torchvision.models.detection.anchor_utils import DefaultBoxGenerator
    from torchvision.models.detection.transform import GeneralizedRCNNTransform

    if num_classes < 2:
        raise ValueError("a detector needs the background and at least one class")
    if size < 96:
        raise ValueError(f"size {size}: SSDlite's six feature maps need an input of ≥ 96 px")
    model = ssdlite320_mobilenet_v3_large(
        weights=None,
        weights_backbone=None,
        num_classes=num_classes,
        norm_layer=partial(nn.BatchNorm2d, eps=0.001, momentum=bn_momentum),
        width_mult=width_mult,
        score_thresh=score_thresh,
        nms_thresh=nms_thresh,
        detections_per_img=detections_per_img,
        topk_candidates=max(300, detections_per_img),
    )
    transform = model.transform
    model.transform = GeneralizedRCNNTransform(
        size,
        size,
        transform.image_mean,
        transform.image_std,
        size_divisible=1,
        fixed_size=(size, size),
    )
    # same aspect ratios (so the head keeps its anchors per location), smaller boxes
    model.anchor_generator = DefaultBoxGenerator(
        [[2, 3] for _ in range(6)], min_ratio=min_ratio, max_ratio=max_ratio
    )
    return model


def image_tensor(rgb: np.ndarray, size: int) -> tuple[torch.Tensor, tuple[float, float]]:
    """H×W×3 uint8 → 3×size×size float in [0, 1] and the (x, y) scale image → tensor."""
    import cv2

    height, width = rgb.shape[:2]
    resized = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_LINEAR)
    tensor = torch.from_numpy(np.ascontiguousarray(resized)).permute(2, 0, 1).float() / 255.0
    return tensor, (size / width, size / height)


def boxes_to_image(boxes_xyxy: np.ndarray, scale: tuple[float, float]) -> np.ndarray:
    """(K, 4) ``x0, y0, x1, y1`` in network pixels → (K, 4) ``x, y, w, h`` in image pixels."""
    boxes = np.asarray(boxes_xyxy, np.float64).reshape(-1, 4)
    sx, sy = scale
    x0, y0, x1, y1 = boxes[:, 0] / sx, boxes[:, 1] / sy, boxes[:, 2] / sx, boxes[:, 3] / sy
    return np.column_stack([x0, y0, x1 - x0, y1 - y0])


@dataclass
class Detections:
    """One image's detections, strongest first: `boxes` (K, 4) ``x, y, w, h`` image pixels,
    `labels` (K,) class ids, `scores` (K,), `seconds` the detector's time for the image."""

    boxes: np.ndarray
    labels: np.ndarray
    scores: np.ndarray
    seconds: float = 0.0


class Detector:
    """A trained detector with its classes and input size (module docstring)."""

    def __init__(
        self, model: nn.Module, classes: list[str], size: int, device: Any = "cpu"
    ) -> None:
        self.device = torch.device(device)
        self.model = model.eval().to(self.device)
        self.classes = list(classes)
        self.size = int(size)

    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike[str], device: Any = "cpu") -> Detector:
        """Load a ``semgrasp train det`` checkpoint (weights-only)."""
        from semgrasp.core.errors import DataError
        from semgrasp.models.checkpoint import model_from_checkpoint

        model, checkpoint = model_from_checkpoint(path, map_location=device)
        if checkpoint.get("task") != "detection":
            raise DataError(path, "task", "not a detector checkpoint (semgrasp train det)")
        return cls(model, checkpoint["classes"], int(checkpoint["input_size"]), device)

    def __call__(self, rgb: np.ndarray) -> Detections:
        """Every detection the model keeps for H×W×3 uint8 `rgb` (no score threshold here)."""
        started = device_clock(self.device)
        tensor, scale = image_tensor(rgb, self.size)
        with torch.inference_mode():
            output = self.model([tensor.to(self.device)])[0]
        boxes = boxes_to_image(output["boxes"].cpu().numpy(), scale)
        labels = output["labels"].cpu().numpy().astype(np.int64)
        scores = output["scores"].float().cpu().numpy().astype(np.float64)
        order = np.argsort(-scores, kind="stable")
        seconds = device_clock(self.device) - started
        return Detections(boxes[order], labels[order], scores[order], seconds)

    def class_id(self, name: str) -> int:
        from semgrasp.core.errors import SemgraspError

        if name not in self.classes[1:]:
            raise SemgraspError(
                f"target {name!r} is not a class of the detector ({', '.join(self.classes[1:])})"
            )
        return self.classes.index(name)

    def best_box(
        self, rgb: np.ndarray, target: str, *, min_score: float = 0.0
    ) -> tuple[float, float, float, float] | None:
        """The highest-scoring box of class `target` (``x, y, w, h`` image pixels), or None
        when there is none scoring above `min_score`."""
        return target_box(self(rgb), self.class_id(target), min_score)


def target_box(
    detections: Detections, class_id: int, min_score: float = 0.0
) -> tuple[float, float, float, float] | None:
    """The strongest box of `class_id` in `detections` scoring above `min_score`, or None."""
    keep = np.flatnonzero((detections.labels == class_id) & (detections.scores > min_score))
    if not len(keep):
        return None
    return tuple(float(v) for v in detections.boxes[keep[0]])

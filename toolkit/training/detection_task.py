"""Box detection (SSDlite) as a task of the training engine (`semgrasp.training.engine.Task`).

Config layout (recipe ``semgrasp/recipes/detection-quick.yaml``; every key may be set with
``key=value`` overrides):

    model: {name: ssdlite, options: {size, width_mult, min_ratio, …}}
    data:  {root, train_split, val_split, hflip, vflip, max_pixels}
    train: see semgrasp.training.engine.TRAIN_DEFAULTS (monitor: map50)

Data: our clutter folders (``semgrasp synth``: COCO ``annotations.json``, split lists in
``ImageSets/Segmentation``) through `semgrasp.datasets.grasp_dataset.ClutterSource`, or
in-memory `Sample` lists; an instance's box is its COCO ``bbox`` (else its mask's). Each item
is resized to the model's square input (so batches stack), boxes scaled with it and
NaN-free zero-padded to `MAX_BOXES` with a count; training flips left-right / up-down at
random. Loss: the sum of torchvision's SSD losses (box regression + classification).
Validation: `semgrasp.eval.detection_metric.DetectionMetric` (COCO mAP@.5 monitored), with
the detections mapped back to image pixels.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.sample import sample_boxes
from semgrasp.training.engine import TRAIN_DEFAULTS

MAX_BOXES = 100  # ground-truth boxes per item a batch can carry
PREVIEW_SCORE = 0.5  # detections drawn in the TensorBoard previews (the metric's threshold)
BOX_COLOUR = (255, 40, 40)

DETECTION_DEFAULTS: dict[str, Any] = {
    "name": None,
    "model": {"name": "ssdlite", "options": {}},
    "data": {
        "root": None,
        "train_split": "train",
        "val_split": "val",
        "hflip": True,
        "vflip": True,
        "max_pixels": None,
    },
    "train": {**TRAIN_DEFAULTS, "monitor": "map50"},
}


def detection_config(
    recipe: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    *,
    saved: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """`DETECTION_DEFAULTS` ← recipe (``detection-<name>.yaml`` or a path; or a run's `saved`
    config) ← overrides (`semgrasp.core.config.task_config`)."""
    from semgrasp.core.config import task_config
    from semgrasp.training.engine import RECIPES

    return task_config(
        DETECTION_DEFAULTS,
        task="detection",
        recipes=RECIPES,
        recipe=recipe,
        overrides=overrides,
        saved=saved,
    )


def score_detector(
    detector: Any,
    source: Any,
    *,
    score_threshold: float = 0.5,
    model_from: str = "the detector",
    data_from: str = "the data",
):
    """``(DetectionMetric, seconds per image)`` of `detector` (a `Detector`) over every image
    of `source` (a `ClutterSource`), after one untimed warm-up image, in the detector's class
    ids: the data's classes are matched by name (`semgrasp.datasets.class_matching`)."""
    from semgrasp.datasets.class_matching import match_source
    from semgrasp.eval.detection_metric import DetectionMetric

    source = match_source(source, detector.classes, classes_from=model_from, source_from=data_from)
    metric = DetectionMetric(len(source), detector.classes, score_threshold=score_threshold)
    detector(source[0].load_image())  # warm-up, not timed
    seconds = []
    for index in range(len(source)):
        sample = source[index]
        detections = detector(sample.load_image())
        seconds.append(detections.seconds)
        gt_boxes, gt_labels = sample_boxes(sample)
        metric.update(
            index, detections.boxes, detections.scores, detections.labels, gt_boxes, gt_labels
        )
    return metric, seconds


def draw_boxes(
    image: np.ndarray, boxes: np.ndarray, labels: np.ndarray, class_names: Sequence[str]
) -> np.ndarray:
    """A copy of RGB `image` with (K, 4) ``x0, y0, x1, y1`` `boxes` and their class names."""
    import cv2

    canvas = np.ascontiguousarray(image.copy())
    for (x0, y0, x1, y1), label in zip(np.asarray(boxes).reshape(-1, 4), labels, strict=True):
        start, end = (round(float(x0)), round(float(y0))), (round(float(x1)), round(float(y1)))
        cv2.rectangle(canvas, start, end, BOX_COLOUR, 1, cv2.LINE_AA)
        name = class_names[int(label)] if 0 <= int(label) < len(class_names) else str(label)
        cv2.putText(
            canvas,
            name,
            (start[0], max(start[1] - 2, 8)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.3,
            BOX_COLOUR,
            1,
            cv2.LINE_AA,
        )
    return canvas


class DetectionDataset:
    """Items of a sample source for the detector (module docstring): ``image`` 3×S×S float,
    ``boxes`` MAX_BOXES×4 (``x0, y0, x1, y1`` network pixels), ``labels``, ``count``,
    ``scale`` (x, y: image → network), ``index``."""

    def __init__(
        self, source: Sequence[Any], size: int, *, hflip: bool = False, vflip: bool = False
    ) -> None:
        self.source, self.size = source, int(size)
        self.hflip, self.vflip = bool(hflip), bool(vflip)

    def __len__(self) -> int:
        return len(self.source)

    def __getitem__(self, index: int) -> dict[str, Any]:
        from semgrasp.core.errors import DataError
        from semgrasp.models.detector import image_tensor

        sample = self.source[index]
        rgb = sample.load_image()
        boxes, labels = sample_boxes(sample)
        if len(labels) > MAX_BOXES:
            raise DataError(sample.source, "instances", f"more than {MAX_BOXES} boxes")
        image, (sx, sy) = image_tensor(rgb, self.size)
        x0, y0 = boxes[:, 0], boxes[:, 1]
        xyxy = np.column_stack([x0 * sx, y0 * sy, (x0 + boxes[:, 2]) * sx, (y0 + boxes[:, 3]) * sy])
        # the engine seeds torch's generator per epoch, so flips replay on resume
        if self.hflip and torch.rand(()) < 0.5:
            image = image.flip(2)
            xyxy[:, [0, 2]] = self.size - xyxy[:, [2, 0]]
        if self.vflip and torch.rand(()) < 0.5:
            image = image.flip(1)
            xyxy[:, [1, 3]] = self.size - xyxy[:, [3, 1]]
        padded_boxes = torch.zeros(MAX_BOXES, 4)
        padded_labels = torch.zeros(MAX_BOXES, dtype=torch.int64)
        padded_boxes[: len(labels)] = torch.from_numpy(xyxy).float()
        padded_labels[: len(labels)] = torch.from_numpy(labels)
        return {
            "image": image,
            "boxes": padded_boxes,
            "labels": padded_labels,
            "count": len(labels),
            "scale": torch.tensor([sx, sy], dtype=torch.float64),
            "index": index,
        }


class DetectionTargets:
    """A batch's targets for torchvision (``as_torchvision``) and for the metric."""

    def __init__(self, batch: Mapping[str, Any], device: torch.device) -> None:
        self.boxes, self.labels = batch["boxes"], batch["labels"]
        self.counts, self.scales, self.indices = batch["count"], batch["scale"], batch["index"]
        self.device = device

    def __len__(self) -> int:
        return int(self.boxes.shape[0])

    def as_torchvision(self) -> list[dict[str, torch.Tensor]]:
        return [
            {
                "boxes": self.boxes[k, : int(self.counts[k])].to(self.device),
                "labels": self.labels[k, : int(self.counts[k])].to(self.device),
            }
            for k in range(len(self))
        ]

    def ground_truth(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Item `k`'s boxes (``x, y, w, h`` image pixels) and class ids."""
        from semgrasp.models.detector import boxes_to_image

        count = int(self.counts[k])
        scale = tuple(float(v) for v in self.scales[k])
        return (
            boxes_to_image(self.boxes[k, :count].numpy(), scale),
            self.labels[k, :count].numpy(),
        )


class DetectionTask:
    """The engine's `Task` for box detectors."""

    name = "detection"

    def __init__(
        self,
        config: Mapping[str, Any],
        *,
        train_source: Sequence[Any] | None = None,
        val_source: Sequence[Any] | None = None,
        class_names: Sequence[str] | None = None,
    ) -> None:
        self.config = config
        data = config["data"]
        if train_source is None:
            from semgrasp.training.grasp_task import (
                grasp_sources,  # the same clutter folders and lists
            )

            train_source, val_source = grasp_sources({**data, "format": "clutter"})
            class_names = train_source.class_names()
        if class_names is None:
            raise SemgraspError("class_names: needed with in-memory sources")
        self.train_source, self.val_source = train_source, val_source
        self.class_names = list(class_names)

    def model_options(self) -> dict[str, Any]:
        from semgrasp.models import model_info

        info = model_info(self.config["model"]["name"])
        return {**info.defaults, **self.config["model"]["options"]}

    @property
    def size(self) -> int:
        return int(self.model_options()["size"])

    def build_model(self, num_classes: int | None = None) -> nn.Module:
        from semgrasp.models import build_model

        return build_model(
            self.config["model"]["name"],
            num_classes=len(self.class_names) if num_classes is None else num_classes,
            **self.model_options(),
        )

    def train_dataset(self) -> DetectionDataset:
        data = self.config["data"]
        return DetectionDataset(
            self.train_source, self.size, hflip=data["hflip"], vflip=data["vflip"]
        )

    def val_dataset(self) -> DetectionDataset | None:
        return None if self.val_source is None else DetectionDataset(self.val_source, self.size)

    def forward(self, model: nn.Module, batch: Any, device: torch.device) -> tuple[Any, Any]:
        images = list(batch["image"].to(device, non_blocking=True))
        targets = DetectionTargets(batch, device)
        if model.training:
            return model(images, targets.as_torchvision()), targets
        return model(images), targets

    def loss(self, outputs: Mapping[str, torch.Tensor], targets: DetectionTargets):
        return sum(value.float() for value in outputs.values())

    def new_metric(self):
        from semgrasp.eval.detection_metric import DetectionMetric

        return DetectionMetric(len(self.val_source or ()), self.class_names)

    def update_metric(self, metric, outputs: list[dict[str, torch.Tensor]], targets):
        from semgrasp.models.detector import boxes_to_image

        for k, output in enumerate(outputs):
            scale = tuple(float(v) for v in targets.scales[k])
            gt_boxes, gt_labels = targets.ground_truth(k)
            metric.update(
                int(targets.indices[k]),
                boxes_to_image(output["boxes"].detach().float().cpu().numpy(), scale),
                output["scores"].detach().float().cpu().numpy(),
                output["labels"].cpu().numpy(),
                gt_boxes,
                gt_labels,
            )

    def preview(
        self, model: nn.Module, batch: Any, device: torch.device
    ) -> list[tuple[str, np.ndarray]]:
        """Per item of `batch` (validation items, the network's square input): the image with
        its ground-truth boxes | with the detections scoring at least `PREVIEW_SCORE`."""
        outputs, targets = self.forward(model, batch, device)
        images = batch["image"].float().numpy().transpose(0, 2, 3, 1)
        images = np.clip(images * 255.0, 0, 255).round().astype(np.uint8)
        pictures = []
        for k, image in enumerate(images):
            count = int(targets.counts[k])
            truth = draw_boxes(
                image,
                targets.boxes[k, :count].numpy(),
                targets.labels[k, :count].numpy(),
                self.class_names,
            )
            keep = outputs[k]["scores"].detach().float().cpu().numpy() >= PREVIEW_SCORE
            found = draw_boxes(
                image,
                outputs[k]["boxes"].detach().float().cpu().numpy()[keep],
                outputs[k]["labels"].cpu().numpy()[keep],
                self.class_names,
            )
            pictures.append((str(k), np.concatenate([truth, found], axis=1)))
        return pictures

    def checkpoint_fields(self) -> dict[str, Any]:
        return {
            "task": self.name,
            "builder": self.config["model"]["name"],
            "model_options": self.model_options(),
            "classes": self.class_names,
            "input_size": self.size,
        }

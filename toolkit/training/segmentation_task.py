"""Semantic segmentation as a task of the training engine (`semgrasp.training.engine.Task`).

Config layout (recipes in ``semgrasp/recipes/segmentation-*.yaml``; every key may be set with
``key=value`` overrides):

    model: {name: <registered model>, options: {<builder options>}}
    data:  {root, train_split, val_split, size (px), scale_range, hflip, max_pixels}
    train: see semgrasp.training.engine.TRAIN_DEFAULTS (phases, optimizer, schedule, seed, amp, ...)

Data come from a VOC folder through `semgrasp.datasets.voc`, or from in-memory `Sample`
lists (tests, notebooks). Loss: cross-entropy with 255 ignored. Metric: MIoU / MPA / aAcc.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from semgrasp.core.config import task_config
from semgrasp.core.errors import SemgraspError
from semgrasp.training.engine import RECIPES, TRAIN_DEFAULTS

SEGMENTATION_DEFAULTS: dict[str, Any] = {
    "name": None,
    "model": {"name": "improved_deeplabv3plus", "options": {}},
    "data": {
        "root": None,
        "train_split": "train",
        "val_split": "val",
        "size": 512,
        "scale_range": [0.5, 2.0],
        "hflip": True,
        "max_pixels": None,
    },
    "train": {**TRAIN_DEFAULTS, "monitor": "miou"},
}


def segmentation_config(
    recipe: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    *,
    saved: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """`SEGMENTATION_DEFAULTS` ← recipe (``segmentation-<name>.yaml`` or a path; or a run's
    `saved` config) ← overrides (`semgrasp.core.config.task_config`)."""
    return task_config(
        SEGMENTATION_DEFAULTS,
        task="segmentation",
        recipes=RECIPES,
        recipe=recipe,
        overrides=overrides,
        saved=saved,
    )


def score_segmenter(
    segmenter: Any,
    source: Any,
    classes: list[str],
    *,
    max_pixels=None,
    on_prediction: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
    model_from: str = "the segmenter",
    data_from: str = "the data",
):
    """The `SegmentationMetric` of `segmenter` (a `Segmenter` predicting `classes`) over every
    image of `source` (a `VOCSource`), each scored at its label's own size, in `classes`' ids:
    the data's classes are matched by name (`semgrasp.datasets.class_matching.match_source`;
    `model_from` / `data_from` name the two in its messages); `on_prediction(index, image,
    label map)` sees every prediction, in the data's own ids (``eval seg
    --save-predictions``: the files then match the data's label maps)."""
    from semgrasp.core.class_match import ClassMatch
    from semgrasp.datasets.class_matching import match_source
    from semgrasp.datasets.segmentation_dataset import SegmentationDataset
    from semgrasp.eval.segmentation_metric import SegmentationMetric

    source = match_source(source, classes, classes_from=model_from, source_from=data_from)
    back = getattr(source, "match", ClassMatch((), ())).inverse()  # model ids → the data's
    # The dataset only supplies the raw arrays here: scoring is at the label's own size.
    dataset = SegmentationDataset(source, size=segmenter.size, train=False, max_pixels=max_pixels)
    metric = SegmentationMetric(len(classes), class_names=classes)
    for index in range(len(dataset)):
        image, label = dataset.sample_arrays(index)
        predicted = segmenter(image)
        metric.update(predicted, label)
        if on_prediction is not None:
            on_prediction(index, image, back.ids(predicted))
    return metric


class SegmentationTask:
    """The engine's `Task` for semantic segmentation."""

    name = "segmentation"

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
            from semgrasp.datasets.segmentation_dataset import VOCSource

            if not data.get("root"):
                raise SemgraspError("data.root: name the VOC folder to train on (--data)")
            train_source = VOCSource(
                data["root"], data["train_split"], max_pixels=data["max_pixels"]
            )
            if val_source is None and data.get("val_split"):
                val_source = VOCSource(
                    data["root"], data["val_split"], max_pixels=data["max_pixels"]
                )
            class_names = class_names or train_source.class_names()
        if not class_names or len(class_names) < 2:
            raise SemgraspError("segmentation needs at least two classes (background and one)")
        self.class_names = list(class_names)
        self.train_source, self.val_source = train_source, val_source
        self.loss_fn = nn.CrossEntropyLoss(ignore_index=255)

    def _dataset(self, source: Sequence[Any], train: bool):
        from semgrasp.datasets.segmentation_dataset import SegmentationDataset

        data = self.config["data"]
        return SegmentationDataset(
            source,
            size=int(data["size"]),
            train=train,
            seed=int(self.config["train"]["seed"]),
            scale_range=tuple(data["scale_range"]),
            hflip=bool(data["hflip"]),
            max_pixels=data["max_pixels"],
        )

    def build_model(self, num_classes: int | None = None) -> nn.Module:
        from semgrasp.models import build_model

        model = self.config["model"]
        count = len(self.class_names) if num_classes is None else num_classes
        return build_model(model["name"], num_classes=count, **model["options"])

    def train_dataset(self):
        return self._dataset(self.train_source, train=True)

    def val_dataset(self):
        return None if self.val_source is None else self._dataset(self.val_source, train=False)

    def forward(self, model: nn.Module, batch: Any, device: torch.device) -> tuple[Any, Any]:
        images, labels = batch
        images = images.to(device, non_blocking=True)
        return model(images), labels.to(device, non_blocking=True)

    def loss(self, outputs: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
        return self.loss_fn(outputs.float(), targets)

    def new_metric(self):
        from semgrasp.eval.segmentation_metric import SegmentationMetric

        return SegmentationMetric(len(self.class_names), class_names=self.class_names)

    def update_metric(self, metric: Any, outputs: torch.Tensor, targets: torch.Tensor) -> None:
        metric.update(outputs.argmax(1), targets)

    def preview(
        self, model: nn.Module, batch: Any, device: torch.device
    ) -> list[tuple[str, np.ndarray]]:
        """Per item of `batch` (validation items, the network's view): image | ground-truth
        class map | predicted class map, in VOC colours (the padding's 255 in its void colour)."""
        from semgrasp.core.preprocessing import IMAGENET_MEAN, IMAGENET_STD
        from semgrasp.datasets.voc import voc_colormap

        outputs, targets = self.forward(model, batch, device)
        predicted = outputs.float().argmax(1).cpu().numpy()
        truth = targets.cpu().numpy()
        images = batch[0].float().numpy().transpose(0, 2, 3, 1) * IMAGENET_STD + IMAGENET_MEAN
        images = np.clip(images * 255.0, 0, 255).round().astype(np.uint8)
        colours = voc_colormap()
        return [
            (
                str(k),
                np.concatenate(
                    [
                        image,
                        colours[np.clip(truth[k], 0, 255)],
                        colours[np.clip(predicted[k], 0, 255)],
                    ],
                    axis=1,
                ),
            )
            for k, image in enumerate(images)
        ]

    def checkpoint_fields(self) -> dict[str, Any]:
        return {
            "task": self.name,
            "builder": self.config["model"]["name"],
            "model_options": dict(self.config["model"]["options"]),
            "classes": self.class_names,
            "input_size": int(self.config["data"]["size"]),
        }

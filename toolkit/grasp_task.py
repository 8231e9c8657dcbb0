"""Grasp-map networks (GR-ConvNet, GG-CNN) as a task of the training engine.

Config layout (recipes in ``semgrasp/recipes/grasp-*.yaml``; every key may be set with
``key=value`` overrides):

    model: {name: grconvnet | ggcnn | ggcnn2, options: {<builder options>}}
           (``input_channels`` follows ``data.inputs``)
    data:  {format: clutter | cornell, root, train_split, val_split (clutter: ImageSets
            names), split_file, fold (cornell: a ``semgrasp split`` JSON and the fold to use),
            size, inputs, mask_mode, crop_size, depth_scale, legacy_gt_crop, rotation_deg,
            zoom, translate, max_pixels}
    loss:  auto | smooth_l1 | mse   (auto: smooth L1 for GR-ConvNet, MSE for GG-CNN)
    train: see semgrasp.engine.TRAIN_DEFAULTS

Targets and views: `semgrasp.datasets.grasp_dataset`. The loss is the sum over the four maps
(quality, cos 2θ, sin 2θ, width) of the mean per-pixel loss. The validation metric is the
rectangle metric (top-1, 30°, IoU > 0.25) with predictions mapped back to image pixels and
scored against every ground-truth rectangle of the item.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from semgrasp.engine import TRAIN_DEFAULTS
from semgrasp.errors import SemgraspError

GRASP_DEFAULTS: dict[str, Any] = {
    "name": None,
    "model": {"name": "grconvnet", "options": {}},
    "data": {
        "format": "clutter",
        "root": None,
        "train_split": "train",
        "val_split": "val",
        "split_file": None,
        "fold": 0,
        "size": 224,
        "inputs": "rgbd",
        "mask_mode": "none",
        "crop_size": None,
        "depth_scale": 0.1,
        "legacy_gt_crop": False,
        "rotation_deg": 0.0,
        "zoom": [1.0, 1.0],
        "translate": 0.0,
        "max_pixels": None,
    },
    "loss": "auto",
    "train": {**TRAIN_DEFAULTS, "monitor": "accuracy"},
}
DEFAULT_LOSS = {"ggcnn": "mse", "ggcnn2": "mse"}  # GR-ConvNet and anything else: smooth_l1


def grasp_config(
    recipe: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    *,
    saved: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Defaults ← recipe (``grasp-<name>.yaml`` or a path; or a run's `saved` config) ←
    overrides. Unknown keys are refused (builder options under ``model.options`` excepted)."""
    from semgrasp.config import apply_overrides, read_yaml
    from semgrasp.segmentation_task import _merge_checked, recipe_path

    config = copy.deepcopy(GRASP_DEFAULTS)
    source = (
        saved
        if saved is not None
        else (None if recipe is None else recipe_path(str(recipe), "grasp"))
    )
    if source is not None:
        config = _merge_checked(config, read_yaml(source), str(source))
    for text in overrides:
        config = _merge_checked(config, apply_overrides({}, [text]), "override")
    return config


def view_settings(data: Mapping[str, Any], *, train: bool):
    """The `ViewSettings` of a config's ``data`` section (augmentation only when `train`)."""
    from semgrasp.datasets.grasp_dataset import ViewSettings

    augment = {}
    if train:
        augment = {
            "rotation_deg": float(data["rotation_deg"]),
            "zoom": tuple(float(z) for z in data["zoom"]),
            "translate": float(data["translate"]),
        }
    return ViewSettings(
        size=int(data["size"]),
        inputs=str(data["inputs"]),
        mask_mode=str(data["mask_mode"]),
        crop_size=None if data["crop_size"] is None else int(data["crop_size"]),
        depth_scale=float(data["depth_scale"]),
        legacy_gt_crop=bool(data["legacy_gt_crop"]),
        **augment,
    )


def grasp_sources(data: Mapping[str, Any]) -> tuple[Sequence[Any], Sequence[Any] | None]:
    """(train, val) sample sources named by a config's ``data`` section."""
    from semgrasp.datasets.grasp_dataset import ClutterSource, CornellSource

    if not data.get("root"):
        raise SemgraspError("data.root: name the grasp data folder (--data)")
    if data["format"] == "clutter":
        val = ClutterSource(data["root"], data["val_split"], max_pixels=data["max_pixels"])
        train = ClutterSource(data["root"], data["train_split"], max_pixels=data["max_pixels"])
        return train, (val if data.get("val_split") else None)
    if data["format"] == "cornell":
        if not data.get("split_file"):
            raise SemgraspError(
                "data.split_file: Cornell training needs a split file (semgrasp split … -o FILE)"
            )
        from semgrasp.datasets.splits import read_split

        folds = read_split(data["split_file"])
        fold = int(data["fold"])
        if not 0 <= fold < len(folds):
            raise SemgraspError(f"data.fold: {fold} is not a fold of {data['split_file']}")
        train_stems, val_stems = folds[fold]
        options = {"max_pixels": data["max_pixels"]}
        return CornellSource(data["root"], train_stems, **options), CornellSource(
            data["root"], val_stems, **options
        )
    raise SemgraspError(f"data.format: {data['format']!r} is not clutter or cornell")


def decode_outputs(
    outputs: torch.Tensor, matrices: torch.Tensor | np.ndarray, *, top_k: int = 1
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Decode N×4×S×S network maps into, per item, ``(grasps (K, 5) in image pixels, scores)``
    through `semgrasp.grasp_maps.decode_grasps` and each item's image → network `matrices`."""
    from semgrasp.datasets.grasp_dataset import grasps_to_image
    from semgrasp.grasp_maps import DEFAULT_WIDTH_SCALE, decode_grasps

    maps = outputs.detach().float().cpu().numpy()
    matrices = np.asarray(matrices.cpu() if torch.is_tensor(matrices) else matrices, np.float64)
    results = []
    for item, matrix in zip(maps, matrices, strict=True):
        grasps, scores = decode_grasps(*item, width_scale=DEFAULT_WIDTH_SCALE, top_k=top_k)
        results.append((grasps_to_image(grasps, matrix), scores))
    return results


class GraspTargets:
    """A batch's targets: maps (N×4×S×S), ground truth (N×MAX×5, NaN-padded), matrices."""

    def __init__(self, batch: Mapping[str, Any], device: torch.device) -> None:
        self.maps = batch["maps"].to(device, non_blocking=True)
        self.grasps = batch["grasps"]
        self.counts = batch["count"]
        self.matrices = batch["matrix"]
        self.indices = batch["index"]

    def __len__(self) -> int:
        return int(self.maps.shape[0])

    def ground_truth(self, k: int) -> np.ndarray:
        return self.grasps[k, : int(self.counts[k])].numpy()


class GraspAccuracy:
    """The engine's validation metric: rectangle-metric accuracy (top-1) with additive state."""

    def __init__(self, *, legacy_gt_crop: bool = False) -> None:
        from semgrasp.eval.rectangle_metric import RectangleMetric

        self.metric = RectangleMetric()
        self.legacy_gt_crop = bool(legacy_gt_crop)
        self.correct = 0
        self.count = 0

    def update(self, predictions: list[tuple[np.ndarray, np.ndarray]], targets: GraspTargets):
        for k, (grasps, scores) in enumerate(predictions):
            result = self.metric.update(grasps, scores, targets.ground_truth(k))
            if result is not None:
                self.correct += int(result)
                self.count += 1

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"correct": np.array([self.correct]), "count": np.array([self.count])}

    def load_state_dict(self, state: Mapping[str, np.ndarray]) -> None:
        self.correct, self.count = int(state["correct"][0]), int(state["count"][0])

    def summary(self) -> dict[str, Any]:
        return {
            "accuracy": self.correct / self.count if self.count else float("nan"),
            "correct": self.correct,
            "n": self.count,
            "legacy_gt_crop": self.legacy_gt_crop,  # True: crops centred on the labels
        }


class GraspTask:
    """The engine's `Task` for grasp-map networks."""

    name = "grasp"

    def __init__(
        self,
        config: Mapping[str, Any],
        *,
        train_source: Sequence[Any] | None = None,
        val_source: Sequence[Any] | None = None,
    ) -> None:
        from semgrasp.datasets.grasp_dataset import check_inputs

        self.config = config
        data = config["data"]
        self.input_channels = check_inputs(str(data["inputs"]), str(data["mask_mode"]))
        if train_source is None:
            train_source, val_source = grasp_sources(data)
        self.train_source, self.val_source = train_source, val_source
        loss = config.get("loss", "auto")
        if loss == "auto":
            loss = DEFAULT_LOSS.get(config["model"]["name"], "smooth_l1")
        if loss not in ("smooth_l1", "mse"):
            raise SemgraspError(f"loss: {loss!r} is not auto, smooth_l1 or mse")
        self.loss_name = loss

    def model_options(self) -> dict[str, Any]:
        return {**self.config["model"]["options"], "input_channels": self.input_channels}

    def build_model(self) -> nn.Module:
        from semgrasp.models import build_model

        return build_model(self.config["model"]["name"], **self.model_options())

    def _dataset(self, source: Sequence[Any], train: bool):
        from semgrasp.datasets.grasp_dataset import GraspDataset

        view = view_settings(self.config["data"], train=train)
        return GraspDataset(source, view, train=train, seed=int(self.config["train"]["seed"]))

    def train_dataset(self):
        return self._dataset(self.train_source, train=True)

    def val_dataset(self):
        return None if self.val_source is None else self._dataset(self.val_source, train=False)

    def forward(self, model: nn.Module, batch: Any, device: torch.device) -> tuple[Any, Any]:
        inputs = batch["input"].to(device, non_blocking=True)
        return model(inputs), GraspTargets(batch, device)

    def loss(self, outputs: torch.Tensor, targets: GraspTargets) -> torch.Tensor:
        loss_fn = F.smooth_l1_loss if self.loss_name == "smooth_l1" else F.mse_loss
        outputs = outputs.float()
        return sum(loss_fn(outputs[:, k], targets.maps[:, k]) for k in range(4))

    def new_metric(self) -> GraspAccuracy:
        return GraspAccuracy(legacy_gt_crop=bool(self.config["data"]["legacy_gt_crop"]))

    def update_metric(self, metric: GraspAccuracy, outputs: torch.Tensor, targets: GraspTargets):
        metric.update(decode_outputs(outputs, targets.matrices), targets)

    def checkpoint_fields(self) -> dict[str, Any]:
        data = self.config["data"]
        return {
            "task": self.name,
            "builder": self.config["model"]["name"],
            "model_options": self.model_options(),
            "classes": [],
            "input_size": int(data["size"]),
            "grasp_view": {
                key: data[key]
                for key in (
                    "size",
                    "inputs",
                    "mask_mode",
                    "crop_size",
                    "depth_scale",
                    "legacy_gt_crop",
                )
            },
        }

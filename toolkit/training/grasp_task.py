"""Grasp-map networks (GR-ConvNet, GG-CNN) as a task of the training engine.

Config layout (recipes in ``semgrasp/recipes/grasp-*.yaml``; every key may be set with
``key=value`` overrides):

    model: {name: grconvnet | ggcnn | ggcnn2 | rem | rem_multitask,
            options: {<builder options>}} (``input_channels`` follows ``data.inputs``)
    data:  {format: clutter | cornell, root, train_split, val_split (clutter: ImageSets
            names), split_file, fold (a ``semgrasp split`` JSON and the fold to use: needed
            for Cornell; for clutter it replaces train_split / val_split),
            size, inputs, mask_mode, crop_size, depth_scale, legacy_gt_crop, rotation_deg,
            zoom, translate, max_pixels}
           width_scale (network pixels of opening per unit of the width map: targets
           ``opening / width_scale``, decoded ``× width_scale``; stored in the checkpoint),
           centre_on_mask (mask modes: the crop_size window centred on the target's mask)}
    loss:  auto | smooth_l1 | mse   (auto: smooth L1 for GR-ConvNet, MSE for GG-CNN, the
           anchor loss for REM)
    quality_positive_weight: the weight of the quality map's positive pixels (grasp centres)
           in its loss, the others 1: positives are a few per cent of the pixels, and at 1
           a network can sit at the all-zero map for hundreds of steps (docs/zoo.md)
    width_loss_pixels: all | grasp — the width map's loss over every pixel (GR-ConvNet's) or
           only over the grasp pixels (quality target > 0): trained everywhere, the width
           regresses towards the 0 around the small drawn rectangles and decodes too narrow
    train: see semgrasp.training.engine.TRAIN_DEFAULTS

Targets and views: `semgrasp.datasets.grasp_dataset`. The loss is the sum over the four maps
(quality, cos 2θ, sin 2θ, width) of the mean per-pixel loss. The validation metric is the
rectangle metric (top-1, 30°, IoU > 0.25) with predictions mapped back to image pixels and
scored against every ground-truth rectangle of the item.

Anchor-grid detectors (a registered ``grasp_output`` of ``anchors`` / ``class_anchors``:
REM) train on `semgrasp.grasps.grasp_anchors` targets instead: ``anchor_sizes: auto`` becomes
``model.options.anchors`` sizes from the training grasps (`anchor_sizes_from_grasps`, in view
pixels of the unaugmented view), the multi-task variant's classes are the training data's
class names, and the loss is `anchor_loss` of the final plus `anchor_loss` of the intermediate
head (weight `INTERMEDIATE_WEIGHT`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from semgrasp.core.errors import SemgraspError
from semgrasp.training.engine import TRAIN_DEFAULTS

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
        "width_scale": 150.0,
        "centre_on_mask": False,
    },
    "loss": "auto",
    "quality_positive_weight": 1.0,
    "width_loss_pixels": "all",
    "train": {**TRAIN_DEFAULTS, "monitor": "accuracy"},
}
DEFAULT_LOSS = {"ggcnn": "mse", "ggcnn2": "mse"}  # GR-ConvNet and anything else: smooth_l1
ANCHOR_OUTPUTS = ("anchors", "class_anchors")
INTERMEDIATE_WEIGHT = 1.0  # REM's intermediate head: supervised like the final one


def grasp_config(
    recipe: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    *,
    saved: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """`GRASP_DEFAULTS` ← recipe (``grasp-<name>.yaml`` or a path; or a run's `saved` config)
    ← overrides (`semgrasp.core.config.task_config`)."""
    from semgrasp.core.config import task_config
    from semgrasp.training.engine import RECIPES

    return task_config(
        GRASP_DEFAULTS,
        task="grasp",
        recipes=RECIPES,
        recipe=recipe,
        overrides=overrides,
        saved=saved,
    )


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
        width_scale=float(data["width_scale"]),
        centre_on_mask=bool(data["centre_on_mask"]),
        **augment,
    )


def grasp_sources(data: Mapping[str, Any]) -> tuple[Sequence[Any], Sequence[Any] | None]:
    """(train, val) sample sources named by a config's ``data`` section."""
    from semgrasp.datasets.grasp_dataset import ClutterSource, CornellSource

    if not data.get("root"):
        raise SemgraspError("data.root: name the grasp data folder (--data)")
    if data["format"] not in ("clutter", "cornell"):
        raise SemgraspError(f"data.format: {data['format']!r} is not clutter or cornell")
    options = {"max_pixels": data["max_pixels"]}
    if data["format"] == "clutter" and not data.get("split_file"):
        val = ClutterSource(data["root"], data["val_split"], **options)
        train = ClutterSource(data["root"], data["train_split"], **options)
        return train, (val if data.get("val_split") else None)
    if not data.get("split_file"):
        raise SemgraspError(
            "data.split_file: Cornell training needs a split file (semgrasp split … --out FILE)"
        )
    from semgrasp.datasets.splits import read_split

    folds = read_split(data["split_file"])
    fold = int(data["fold"])
    if not 0 <= fold < len(folds):
        raise SemgraspError(f"data.fold: {fold} is not a fold of {data['split_file']}")
    train_stems, val_stems = folds[fold]
    source = ClutterSource if data["format"] == "clutter" else CornellSource
    return source(data["root"], train_stems, **options), source(data["root"], val_stems, **options)


def training_view_grasps(source: Sequence[Any], data: Mapping[str, Any]) -> np.ndarray:
    """(N, 5) every grasp of `source` in the pixels of its unaugmented network view."""
    from semgrasp.grasps.geometry import transform_grasps

    view = view_settings(data, train=False)
    parts = [np.zeros((0, 5))]
    for index in range(len(source)):
        sample = source[index]
        parts.append(transform_grasps(sample.all_grasps(), view.matrix(sample.size)))
    return np.concatenate(parts)


def view_pictures(inputs: torch.Tensor, names: str) -> list[np.ndarray]:
    """H×W×3 uint8 pictures of N×C×S×S network inputs (`network_input`'s channels for
    `names`): the RGB channels, or the depth channel in grey when there are none."""
    values = inputs.detach().float().cpu().numpy()
    has_depth = names in ("depth", "rgbd", "rgbd-mask")
    if "rgb" in names:
        first = 1 if has_depth else 0
        rgb = (values[:, first : first + 3].transpose(0, 2, 3, 1) + 0.5) * 255.0
    else:
        rgb = np.repeat((values[:, 0, :, :, None] + 1.0) * 127.5, 3, axis=3)
    return list(np.clip(rgb, 0, 255).round().astype(np.uint8))


class GraspTargets:
    """A batch's targets: the codec's (``targets``, on the device), ground truth (N×MAX×5,
    NaN-padded, image pixels), matrices (image → view)."""

    def __init__(self, batch: Mapping[str, Any], device: torch.device) -> None:
        def moved(value: Any) -> Any:
            if isinstance(value, Mapping):
                return {key: moved(item) for key, item in value.items()}
            return value.to(device, non_blocking=True)

        self.targets = moved(batch["targets"])
        self.grasps = batch["grasps"]
        self.counts = batch["count"]
        self.matrices = batch["matrix"]
        self.indices = batch["index"]

    def __len__(self) -> int:
        return int(self.matrices.shape[0])

    def ground_truth(self, k: int) -> np.ndarray:
        return self.grasps[k, : int(self.counts[k])].numpy()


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
        from semgrasp.models import model_info

        name = config["model"]["name"]
        self.grasp_output = model_info(name).grasp_output
        self.options = {**config["model"]["options"], "input_channels": self.input_channels}
        self.class_names: list[str] = []  # a multi-task detector's classes, else none
        self.anchor_grid = None
        loss = config.get("loss", "auto")
        if self.grasp_output in ANCHOR_OUTPUTS:
            if loss != "auto":
                raise SemgraspError(f"loss: {name} trains with its anchor loss (loss: auto)")
            self._resolve_anchors(model_info(name).defaults)
            loss = "anchor"
        elif loss == "auto":
            loss = DEFAULT_LOSS.get(name, "smooth_l1")
        if loss not in ("smooth_l1", "mse", "anchor"):
            raise SemgraspError(f"loss: {loss!r} is not auto, smooth_l1 or mse")
        if config.get("width_loss_pixels", "all") not in ("all", "grasp"):
            raise SemgraspError("width_loss_pixels: all or grasp")
        self.loss_name = loss
        from semgrasp.grasps.codecs import AnchorCodec, MapsCodec

        if self.anchor_grid is not None:
            self.codec = AnchorCodec(self.anchor_grid, intermediate_weight=INTERMEDIATE_WEIGHT)
        else:
            self.codec = MapsCodec(
                float(config["data"]["width_scale"]),
                loss=loss,
                quality_positive_weight=float(config["quality_positive_weight"]),
                width_loss_pixels=str(config.get("width_loss_pixels", "all")),
            )

    def _resolve_anchors(self, defaults: Mapping[str, Any]) -> None:
        """Anchor sizes ("auto": from the training grasps) and, for the multi-task variant,
        the classes; then the `AnchorGrid` the data are encoded on."""
        from semgrasp.datasets.class_matching import source_classes
        from semgrasp.grasps.grasp_anchors import anchor_sizes_from_grasps, grid_from_options

        if self.config["data"]["mask_mode"] != "none":
            raise SemgraspError("data.mask_mode: anchor detectors take whole images (none)")
        options = {**defaults, **self.options}
        if options.get("anchor_sizes") == "auto":
            self.options["anchor_sizes"] = anchor_sizes_from_grasps(
                training_view_grasps(self.train_source, self.config["data"]),
                int(options["anchors"]),
            )
        if self.grasp_output == "class_anchors":
            self.class_names = source_classes(self.train_source)
        self.anchor_grid = grid_from_options({**options, **self.options}, len(self.class_names))

    def model_options(self) -> dict[str, Any]:
        return dict(self.options)

    def build_model(self, num_classes: int | None = None) -> nn.Module:
        from semgrasp.models import build_model

        count = len(self.class_names) if num_classes is None else num_classes
        classes = {"num_classes": count} if self.class_names else {}
        return build_model(self.config["model"]["name"], **classes, **self.model_options())

    def _dataset(self, source: Sequence[Any], train: bool):
        from semgrasp.datasets.grasp_dataset import GraspDataset

        view = view_settings(self.config["data"], train=train)
        return GraspDataset(
            source,
            view,
            train=train,
            seed=int(self.config["train"]["seed"]),
            codec=self.codec,
        )

    def train_dataset(self):
        return self._dataset(self.train_source, train=True)

    def val_dataset(self):
        return None if self.val_source is None else self._dataset(self.val_source, train=False)

    def forward(self, model: nn.Module, batch: Any, device: torch.device) -> tuple[Any, Any]:
        inputs = batch["input"].to(device, non_blocking=True)
        return model(inputs), GraspTargets(batch, device)

    def loss(self, outputs: torch.Tensor, targets: GraspTargets) -> torch.Tensor:
        return self.codec.loss(outputs, targets.targets)

    def new_metric(self):
        """The rectangle metric (top-1); its summary says whether the crops were centred on
        the labels (``legacy_gt_crop``)."""
        from semgrasp.eval.rectangle_metric import RectangleMetric

        return RectangleMetric(
            context={"legacy_gt_crop": bool(self.config["data"]["legacy_gt_crop"])}
        )

    def update_metric(self, metric: Any, outputs: torch.Tensor, targets: GraspTargets) -> None:
        from semgrasp.datasets.grasp_dataset import decode_outputs

        predictions = decode_outputs(self.codec, outputs, targets.matrices)
        for k, (grasps, scores) in enumerate(predictions):
            metric.update(grasps, scores, targets.ground_truth(k))

    def preview(
        self, model: nn.Module, batch: Any, device: torch.device
    ) -> list[tuple[str, np.ndarray]]:
        """Per item of `batch` (validation items, in the network's view): the view with its
        ground-truth grasps | the view with the top predicted grasp | the predicted quality
        map (grasp-map networks; anchor detectors have none)."""
        import cv2

        from semgrasp.datasets.grasp_dataset import decode_outputs
        from semgrasp.datasets.visualise import draw_grasps
        from semgrasp.grasps.geometry import transform_grasps

        outputs, targets = self.forward(model, batch, device)
        identity = np.repeat(np.eye(3)[None], len(targets), axis=0)  # grasps in view pixels
        predicted = decode_outputs(self.codec, outputs, identity)
        views = view_pictures(batch["input"], str(self.config["data"]["inputs"]))
        pictures = []
        for k, view in enumerate(views):
            truth = transform_grasps(targets.ground_truth(k), targets.matrices[k].numpy())
            panels = [draw_grasps(view, truth), draw_grasps(view, predicted[k][0])]
            maps = self.codec.maps(outputs[k : k + 1])
            if maps:
                quality = np.clip(maps["quality"], 0.0, 1.0)
                heat = cv2.applyColorMap(np.round(quality * 255).astype(np.uint8), cv2.COLORMAP_JET)
                panels.append(cv2.cvtColor(heat, cv2.COLOR_BGR2RGB))
            pictures.append((str(k), np.concatenate(panels, axis=1)))
        return pictures

    def checkpoint_fields(self) -> dict[str, Any]:
        data = self.config["data"]
        return {
            "task": self.name,
            "builder": self.config["model"]["name"],
            "model_options": self.model_options(),
            "classes": list(self.class_names),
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
                    "width_scale",
                    "centre_on_mask",
                )
            },
        }

"""Grasp-network output codecs: the one place that knows an output layout.

A grasp network's raw output is one of a few kinds (`semgrasp.models.registry.ModelInfo`'s
``grasp_output``): ``maps`` (N×4×S×S quality, cos 2θ, sin 2θ, width: GR-ConvNet, GG-CNN) or
``anchors`` / ``class_anchors`` (an anchor-grid detector, REM: `semgrasp.grasps.grasp_anchors`).
A codec turns ground-truth grasps into that kind's training targets (`targets`), raw outputs
into grasps (`decode`) and outputs and targets into the loss (`loss`); the grasp dataset, the
grasp task (training, validation) and the pipelines (inference) all go through it and never
look at the layout. All grasps are in the network view's pixels, ``(cx, cy, theta, opening,
jaw)`` with theta in radians, [-π/2, π/2).

A new output kind is a new codec class with these four members, its name in `CODECS`, and a
model registered with ``grasp_output=<name>`` whose module sets ``grasp_output`` on the network.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from semgrasp.grasps.grasp_maps import DEFAULT_WIDTH_SCALE

Decoded = list[tuple[np.ndarray, np.ndarray]]  # per item: grasps (K, 5) view pixels, scores (K,)


class GraspCodec(Protocol):
    kind: str

    @classmethod
    def for_model(cls, model: Any, width_scale: float) -> GraspCodec:
        """The codec of a built network of this kind (`width_scale`: its view's)."""
        ...

    whole_images: bool  # True: trains on every grasp of an image (no per-object items)

    def targets(self, grasps: np.ndarray, classes: np.ndarray, size: int) -> dict[str, Any]:
        """An item's training targets (numpy arrays, nested dicts allowed) for the (M, 5)
        `grasps` wholly inside a `size`² view, of object classes `classes` (M,)."""
        ...

    def decode(
        self,
        outputs: Any,
        *,
        top_k: int = 1,
        keep: Sequence[np.ndarray | None] | None = None,
        target_class: int | None = None,
    ) -> Decoded:
        """Per item of a batch of raw `outputs`, its best `top_k` grasps and scores; `keep`
        (per item, S×S bool or None): grasps on those pixels only; `target_class`: grasps of
        that object class only (a multi-task detector; ignored by kinds without classes)."""
        ...

    def loss(self, outputs: Any, targets: Mapping[str, Any]) -> Any:
        """The training loss (a scalar tensor) of raw `outputs` against batched `targets`."""
        ...

    def maps(self, outputs: Any) -> dict[str, np.ndarray]:
        """The first item's maps for figures (``quality``, ``angle`` radians, ``width`` view
        pixels); empty for kinds without maps."""
        ...


class MapsCodec:
    """Dense grasp maps (`semgrasp.grasps.grasp_maps`). `width_scale`: width channel ×
    this = opening in pixels; `loss`: ``smooth_l1`` or ``mse`` per channel; the quality loss
    weighs grasp pixels `quality_positive_weight` times; `width_loss_pixels` ``all`` or
    ``grasp`` (only where the quality target is on)."""

    kind = "maps"
    whole_images = False

    def __init__(
        self,
        width_scale: float = DEFAULT_WIDTH_SCALE,
        *,
        loss: str = "smooth_l1",
        quality_positive_weight: float = 1.0,
        width_loss_pixels: str = "all",
    ) -> None:
        self.width_scale = float(width_scale)
        self.loss_name = loss
        self.quality_positive_weight = float(quality_positive_weight)
        self.width_loss_pixels = width_loss_pixels

    @classmethod
    def for_model(cls, model: Any, width_scale: float) -> MapsCodec:
        return cls(width_scale)

    def targets(self, grasps: np.ndarray, classes: np.ndarray, size: int) -> dict[str, Any]:
        from semgrasp.grasps.grasp_maps import GRASP_MAP_NAMES, grasp_maps

        maps = grasp_maps(grasps, (size, size), width_scale=self.width_scale)
        return {"maps": np.stack([maps[name] for name in GRASP_MAP_NAMES])}

    def decode(self, outputs, *, top_k=1, keep=None, target_class=None) -> Decoded:
        from semgrasp.grasps.grasp_maps import decode_grasps

        decoded = []
        for k, (quality, cos, sin, width) in enumerate(outputs.detach().float().cpu().numpy()):
            if keep is not None and keep[k] is not None:
                quality = np.where(keep[k], quality, 0.0).astype(np.float32)
            decoded.append(
                decode_grasps(quality, cos, sin, width, width_scale=self.width_scale, top_k=top_k)
            )
        return decoded

    def loss(self, outputs, targets):
        import torch.nn.functional as F

        loss_fn = F.smooth_l1_loss if self.loss_name == "smooth_l1" else F.mse_loss
        outputs, maps = outputs.float(), targets["maps"]
        quality = maps[:, 0]
        weight = 1.0 + (self.quality_positive_weight - 1.0) * quality
        quality_loss = (loss_fn(outputs[:, 0], quality, reduction="none") * weight).mean()
        angle_loss = sum(loss_fn(outputs[:, k], maps[:, k]) for k in (1, 2))
        if self.width_loss_pixels == "grasp":
            width = loss_fn(outputs[:, 3], maps[:, 3], reduction="none")
            width_loss = (width * quality).sum() / quality.sum().clamp(min=1.0)
        else:
            width_loss = loss_fn(outputs[:, 3], maps[:, 3])
        return quality_loss + angle_loss + width_loss

    def maps(self, outputs) -> dict[str, np.ndarray]:
        quality, cos, sin, width = outputs[0].detach().float().cpu().numpy()
        return {
            "quality": quality,
            "angle": np.arctan2(sin, cos) / 2,
            "width": width * self.width_scale,
        }


class AnchorCodec:
    """An anchor-grid detector's output (`semgrasp.grasps.grasp_anchors`: N×2×A×channels×G×G,
    the final head, then the intermediate one, supervised alike with weight
    `intermediate_weight`). Targets: the grasps wholly inside the view, with their classes."""

    kind = "anchors"
    whole_images = True

    def __init__(self, grid: Any, *, intermediate_weight: float = 1.0) -> None:
        self.grid = grid
        self.intermediate_weight = float(intermediate_weight)

    @classmethod
    def for_model(cls, model: Any, width_scale: float) -> AnchorCodec:
        return cls(model.anchor_grid)

    def targets(self, grasps: np.ndarray, classes: np.ndarray, size: int) -> dict[str, Any]:
        from semgrasp.grasps.grasp_anchors import encode_grasps

        return {"anchors": encode_grasps(self.grid, grasps, classes, size)}

    def decode(self, outputs, *, top_k=1, keep=None, target_class=None) -> Decoded:
        from semgrasp.grasps.grasp_anchors import decode_fields, grasps_from_fields

        return [
            grasps_from_fields(
                self.grid,
                fields,
                top_k=top_k,
                target_class=target_class if self.grid.num_classes else None,
                keep=None if keep is None else keep[k],
            )
            for k, fields in enumerate(decode_fields(self.grid, outputs[:, 0]))
        ]

    def loss(self, outputs, targets):
        from semgrasp.grasps.grasp_anchors import anchor_loss

        final = anchor_loss(self.grid, outputs[:, 0], targets["anchors"])
        middle = anchor_loss(self.grid, outputs[:, 1], targets["anchors"])
        return final + self.intermediate_weight * middle

    def maps(self, outputs) -> dict[str, np.ndarray]:
        return {}


CODECS: dict[str, type] = {"maps": MapsCodec, "anchors": AnchorCodec, "class_anchors": AnchorCodec}


def codec_of(model: Any, width_scale: float = DEFAULT_WIDTH_SCALE) -> GraspCodec:
    """The codec of a built network: its ``grasp_output`` kind (``maps`` when it sets none),
    with its anchor grid for an anchor detector and `width_scale` for maps."""
    return CODECS[getattr(model, "grasp_output", "maps")].for_model(model, width_scale)

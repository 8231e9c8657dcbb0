"""The task-oriented grasp structure: segment the target, remove the rest, grasp the target.

`TaskGraspPipeline(segmenter, grasp_net, mask_mode)` takes an RGB-D image and a target class
name and returns a `GraspResult`: the best grasp of the target as a (5,) array in image pixels
(``(cx, cy, theta, opening, jaw)``, docs/conventions.md), its quality, the target's mask and
the seconds spent in each stage. Variants, all called the same way (``.predict(rgb, depth,
target)``):

* ``mask_mode="blank"`` — the main paper's structure (section III-C, Fig. 6): pixels outside
  the target's mask are replaced by a neutral grey, depth outside it by the support plane
  estimated from the scene;
* ``mask_mode="channel"`` — the mask as an extra input channel (a network trained with it);
* ``mask_mode="none"`` — GR-ConvNet alone on the whole image (no segmenter needed);
* ``predict(..., box=(x, y, w, h))`` or `BoxCropPipeline` — GR-ConvNet on the crop of the
  target's box (the SSD-GRCNN baseline); a ground-truth mask can be passed as ``mask=`` for
  the oracle bound.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from semgrasp.core.clock import device_clock
from semgrasp.core.errors import SemgraspError
from semgrasp.grasps.codecs import codec_of


@dataclass
class GraspResult:
    """What a pipeline returns for one image and target.

    `grasp`: (5,) float64 ``(cx, cy, theta, opening, jaw)`` in pixels of the input image
    (theta in radians, [-π/2, π/2)), or None when no grasp was found — `reason` then says why
    (target absent, no quality peak…). `quality`: the smoothed quality at the grasp (0–1, 0.0
    with no grasp). `mask`: the H×W bool pixels kept (the target's mask, the box, or both;
    None for ``mask_mode="none"`` without a box). `grasps` / `qualities`: every decoded grasp
    (K, 5, image pixels) and score, strongest first. `times`: seconds per stage
    (``segmentation``, ``masking``, ``grasp_net``, ``decoding``, ``total``). `maps`: the
    network's maps in its own S×S view (``quality`` as decoded, ``angle`` radians, ``width``
    pixels of the view) and ``matrix``, the 3×3 image → view transform, for figures.
    """

    grasp: np.ndarray | None
    quality: float
    mask: np.ndarray | None
    times: dict[str, float]
    reason: str | None = None
    grasps: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    qualities: np.ndarray = field(default_factory=lambda: np.zeros(0))
    maps: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def found(self) -> bool:
        return self.grasp is not None


STAGES = ("segmentation", "masking", "grasp_net", "decoding", "total")


class GraspNet:
    """A trained grasp network with the view it was trained with.

    `view` is a `semgrasp.datasets.grasp_dataset.ViewSettings` (no augmentation at inference);
    `top_k` grasps are decoded per call, by `codec` (`semgrasp.grasps.codecs`: the model's
    output kind); `classes`: the class names of a multi-task detector (index = class id), else
    empty.
    """

    def __init__(
        self,
        model: Any,
        view: Any,
        device: Any = "cpu",
        *,
        top_k: int = 1,
        classes: Sequence[str] = (),
    ) -> None:
        import torch

        self.device = torch.device(device)
        self.model = model.eval().to(self.device)
        self.view = view
        self.top_k = int(top_k)
        self.codec = codec_of(model, view.width_scale)
        self.classes = list(classes)

    def decode(self, outputs: Any, matrices: Any, top_k: int | None = None, **options: Any):
        """Per item, (grasps (K, 5) image pixels, scores) of a forward pass's `outputs`
        (`semgrasp.datasets.grasp_dataset.decode_outputs`; `matrices`: image → view, N×3×3;
        `options`: the codec's ``keep`` and ``target_class``)."""
        from semgrasp.datasets.grasp_dataset import decode_outputs

        k = self.top_k if top_k is None else top_k
        return decode_outputs(self.codec, outputs, matrices, top_k=k, **options)

    def target_class(self, target: str | None) -> int | None:
        """The class id of `target` for a network that predicts object classes (the multi-task
        REM), else None; a target it does not know is an error."""
        if not self.classes or target is None:
            return None
        if target not in self.classes[1:]:
            raise SemgraspError(
                f"target {target!r} is not a class of the grasp detector "
                f"({', '.join(self.classes[1:])})"
            )
        return self.classes.index(target)

    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike[str], device: Any = "cpu", **options: Any):
        """Load a ``semgrasp train grasp`` checkpoint (weights-only) and its view settings."""
        from semgrasp.core.errors import DataError
        from semgrasp.datasets.grasp_dataset import ViewSettings
        from semgrasp.models.checkpoint import model_from_checkpoint

        model, checkpoint = model_from_checkpoint(path, map_location=device)
        if checkpoint.get("task") != "grasp" or "grasp_view" not in checkpoint:
            raise DataError(path, "task", "not a grasp-network checkpoint (semgrasp train grasp)")
        view = ViewSettings(**checkpoint["grasp_view"])
        return cls(model, view, device, classes=checkpoint.get("classes") or (), **options)

    @property
    def legacy_gt_crop(self) -> bool:
        return bool(self.view.legacy_gt_crop)


def load_segmenter(
    path: str | os.PathLike[str],
    device: Any = "cpu",
    *,
    size: int | None = None,
    option: str = "the segmenter",
) -> tuple[Any, list[str]]:
    """A ``semgrasp train seg`` checkpoint as ``(Segmenter, class names)``, the segmenter at
    `size` pixels (default: its training size); another task's checkpoint is refused, the
    message saying `option` (e.g. ``"--seg"``) needs a segmentation one."""
    from semgrasp.models.checkpoint import model_from_checkpoint
    from semgrasp.models.segmenter import Segmenter

    model, checkpoint = model_from_checkpoint(
        path, map_location=device, task="segmentation", option=option
    )
    segmenter = Segmenter.from_model(model, int(size or checkpoint["input_size"]), device)
    return segmenter, list(checkpoint["classes"])


class TaskGraspPipeline:
    """RGB-D + target class → the best grasp of the target (module docstring).

    `segmenter`: a callable H×W×3 uint8 → H×W uint8 label map (`semgrasp.models.segmenter.
    Segmenter`), with `class_names` its classes (index = label value); None is allowed for
    ``mask_mode="none"`` and when every call passes ``mask=``. `grasp_net`: a `GraspNet`.
    `restrict_to_mask`: decode peaks only on the pixels kept (the target's mask, or the box),
    so the grasp lies on the target. `min_mask_pixels`: fewer segmented pixels than that count
    as "target absent". `mask_dilation`: grow a *predicted* mask by this many pixels (a disc)
    before it is used, so a mask that stops short of the object's edge does not cut it; 0 (the
    paper's structure) uses the mask as segmented; given masks (``mask=``) are never grown.
    """

    def __init__(
        self,
        segmenter: Callable[[np.ndarray], np.ndarray] | None,
        grasp_net: GraspNet,
        mask_mode: str = "blank",
        *,
        class_names: Sequence[str] | None = None,
        restrict_to_mask: bool = True,
        min_mask_pixels: int = 10,
        box_margin: float = 0.1,
        mask_dilation: int = 0,
    ) -> None:
        from semgrasp.datasets.grasp_dataset import MASK_MODES

        if mask_mode not in MASK_MODES:
            raise SemgraspError(f"mask_mode {mask_mode!r} is not one of {', '.join(MASK_MODES)}")
        wants_mask = grasp_net.view.inputs == "rgbd-mask"
        if wants_mask != (mask_mode == "channel"):
            needed = "rgbd-mask" if mask_mode == "channel" else "no mask channel"
            raise SemgraspError(
                f"the grasp network takes {grasp_net.view.inputs!r} inputs; mask_mode "
                f"{mask_mode!r} needs {needed}"
            )
        if class_names and grasp_net.classes:  # a segmenter beside a multi-task network
            from semgrasp.core.class_match import match_classes

            match_classes(
                grasp_net.classes,
                class_names,
                expected_from="the grasp network",
                found_from="the segmenter",
            )
        self.segmenter = segmenter
        self.grasp_net = grasp_net
        self.mask_mode = mask_mode
        self.class_names = list(class_names) if class_names is not None else None
        self.restrict_to_mask = restrict_to_mask
        self.min_mask_pixels = int(min_mask_pixels)
        self.box_margin = float(box_margin)
        if int(mask_dilation) < 0:
            raise SemgraspError(f"mask_dilation must be ≥ 0 pixels, got {mask_dilation}")
        self.mask_dilation = int(mask_dilation)

    @classmethod
    def from_checkpoints(
        cls,
        segmentation_checkpoint: str | os.PathLike[str] | None,
        grasp_checkpoint: str | os.PathLike[str],
        mask_mode: str = "blank",
        *,
        device: Any = "cpu",
        segmenter_option: str = "the segmenter",
        **options: Any,
    ) -> TaskGraspPipeline:
        """Both models from ``semgrasp train seg`` / ``train grasp`` checkpoints
        (`segmenter_option`: the option that named the first, for `load_segmenter`'s message)."""
        segmenter, classes = None, None
        if segmentation_checkpoint is not None:
            segmenter, classes = load_segmenter(
                segmentation_checkpoint, device, option=segmenter_option
            )
        grasp_net = GraspNet.from_checkpoint(grasp_checkpoint, device)
        return cls(segmenter, grasp_net, mask_mode, class_names=classes, **options)

    # ----------------------------------------------------------------------------------------
    def target_mask(self, labels: np.ndarray, target: str) -> np.ndarray:
        if self.class_names is None:
            raise SemgraspError("the pipeline has no class names (give class_names=)")
        if target not in self.class_names[1:]:
            raise SemgraspError(
                f"target {target!r} is not a class of the segmenter "
                f"({', '.join(self.class_names[1:])})"
            )
        return labels == self.class_names.index(target)

    def predict(
        self,
        rgb: np.ndarray,
        depth: np.ndarray | None,
        target: str | None = None,
        *,
        box: tuple[float, float, float, float] | None = None,
        mask: np.ndarray | None = None,
        background: np.ndarray | None = None,
        gt_grasps: np.ndarray | None = None,
    ) -> GraspResult:
        """The best grasp of `target` in H×W×3 uint8 `rgb` with H×W float32 `depth` (metres).

        `box` (x, y, w, h pixels): grasp inside that box only (the box-crop baseline: pixels
        outside the box, grown by `box_margin` of its size each side, are removed like those
        outside a mask). `mask`: use this H×W bool mask instead of segmenting (the oracle).
        `background`: H×W bool pixels known to be the support surface (default: the
        segmenter's background, else everything outside the mask). `gt_grasps`: used only by a
        network trained with the legacy ground-truth crop.
        """
        from semgrasp.datasets.grasp_dataset import blank_outside, prepare_view
        from semgrasp.datasets.sample import Sample

        times = dict.fromkeys(STAGES, 0.0)
        device = self.grasp_net.device
        start = device_clock(device)
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise SemgraspError(f"rgb must be H×W×3 uint8, got {rgb.shape} {rgb.dtype}")
        if depth is not None and np.shape(depth) != rgb.shape[:2]:
            raise SemgraspError(f"depth {np.shape(depth)} does not match rgb {rgb.shape[:2]}")
        keep = None
        if mask is not None:
            keep = np.asarray(mask, bool)
        elif self.mask_mode != "none":
            if self.segmenter is None:
                raise SemgraspError(f"mask_mode {self.mask_mode!r} needs a segmenter or mask=")
            if target is None:
                raise SemgraspError("a target class is needed to segment")
            labels = self.segmenter(rgb)
            keep = self.target_mask(labels, target)
            if background is None:
                background = labels == 0
            if self.mask_dilation and keep.any():
                keep = _dilate(keep, self.mask_dilation)
                background = background & ~keep
        segmented = device_clock(device)
        times["segmentation"] = segmented - start
        if keep is not None and keep.sum() < self.min_mask_pixels:
            times["total"] = segmented - start
            return GraspResult(
                None,
                0.0,
                keep,
                times,
                reason=f"target {target!r} not found: {int(keep.sum())} pixels of it segmented "
                f"(fewer than {self.min_mask_pixels})",
            )
        if box is not None:
            keep = _box_mask(rgb.shape[:2], box, self.box_margin) & (True if keep is None else keep)
        image, scene_depth = rgb, depth
        if keep is not None and (self.mask_mode == "blank" or box is not None):
            image, scene_depth = blank_outside(
                rgb, depth, keep, ~keep if background is None else background
            )
        view = self.grasp_net.view
        sample = Sample(stem="input", image=image, depth=scene_depth)
        matrix = view.matrix(rgb.shape[:2], gt_grasps, mask=keep)
        inputs, moved = prepare_view(
            sample, matrix, view.size, view.inputs, mask=keep, depth_scale=view.depth_scale
        )
        view_keep = moved.instances[0].mask if (keep is not None and moved.instances) else None
        masked = device_clock(device)
        times["masking"] = masked - segmented
        result = self._grasp(inputs, matrix, view_keep, times, masked, target)
        result.mask = keep
        times["total"] = device_clock(device) - start
        return result

    def _grasp(
        self,
        inputs: np.ndarray,
        matrix: np.ndarray,
        view_keep: np.ndarray | None,
        times: dict[str, float],
        started: float,
        target: str | None = None,
    ) -> GraspResult:
        """The network on the prepared view: its best grasps on the kept pixels
        (`restrict_to_mask`) and, for a network that predicts object classes, of the target's
        class."""
        import torch

        net = self.grasp_net
        with torch.inference_mode():
            outputs = net.model(torch.from_numpy(inputs)[None].to(net.device)).float()
        forwarded = device_clock(net.device)
        times["grasp_net"] = forwarded - started
        target_class = net.target_class(target)
        keep = view_keep if self.restrict_to_mask else None
        ((grasps, scores),) = net.decode(
            outputs, matrix[None], keep=[keep], target_class=target_class
        )
        times["decoding"] = device_clock(net.device) - forwarded
        maps = {**net.codec.maps(outputs), "matrix": matrix}
        if keep is not None and "quality" in maps:  # the quality the grasps were chosen from
            maps["quality"] = np.where(keep, maps["quality"], 0.0).astype(np.float32)
        if not len(grasps):
            of = f" of class {target!r}" if target_class is not None else ""
            reason = f"no grasp: the network found none{of} on the target"
            return GraspResult(None, 0.0, None, times, reason=reason, maps=maps)
        return GraspResult(
            grasps[0], float(scores[0]), None, times, grasps=grasps, qualities=scores, maps=maps
        )


def _dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """`mask` grown by a disc of `radius` pixels."""
    import cv2

    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def _box_mask(
    shape: tuple[int, int], box: tuple[float, float, float, float], margin: float
) -> np.ndarray:
    """H×W bool of the pixels inside box (x, y, w, h) grown by `margin` × its size each side."""
    x, y, w, h = (float(v) for v in box)
    x0, x1 = x - margin * w, x + w + margin * w
    y0, y1 = y - margin * h, y + h + margin * h
    cols = np.arange(shape[1])
    rows = np.arange(shape[0])
    return ((rows >= y0 - 0.5) & (rows <= y1 - 0.5))[:, None] & (
        (cols >= x0 - 0.5) & (cols <= x1 - 0.5)
    )[None, :]


class BoxCropPipeline:
    """GR-ConvNet on the target's box (the SSD-GRCNN baseline), called like the pipeline.

    `boxes(rgb, depth, target)` returns the target's (x, y, w, h) box in pixels or None (a
    detector, or ground truth); ``predict(rgb, depth, target)`` then runs
    ``TaskGraspPipeline(None, grasp_net, "none").predict(..., box=box)``.
    """

    def __init__(
        self,
        grasp_net: GraspNet,
        boxes: Callable[[np.ndarray, np.ndarray | None, str], Any],
        **options: Any,
    ) -> None:
        self.pipeline = TaskGraspPipeline(None, grasp_net, "none", **options)
        self.boxes = boxes

    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, target: str) -> GraspResult:
        started = time.perf_counter()
        box = self.boxes(rgb, depth, target)
        found = time.perf_counter()
        if box is None:
            times = dict.fromkeys(STAGES, 0.0)
            times["segmentation"] = times["total"] = found - started
            return GraspResult(None, 0.0, None, times, reason=f"no box for target {target!r}")
        result = self.pipeline.predict(rgb, depth, target, box=box)
        result.times["segmentation"] = found - started  # the detector's time
        result.times["total"] += found - started
        return result

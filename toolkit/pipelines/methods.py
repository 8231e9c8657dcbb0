"""The one registry of task-oriented grasping methods: offline scoring (`semgrasp eval
task-grasp`) and simulated trials (`semgrasp sim grasp`) build the same names with the same code.

A method is a callable ``(rgb, depth, target, truth) -> GraspResult``: H×W×3 uint8 `rgb`, H×W
float32 `depth` (metres), the target class name, and a `semgrasp.eval.task_grasp.GroundTruth`
(the target's true mask, box and the support surface's pixels) that only the ground-truth
methods read. The result is a `semgrasp.pipelines.task_grasp.GraspResult` (grasp in image pixels
``(cx, cy, theta, opening, jaw)``, or None with a reason).

Registered here (the simulator adds its ``oracle``, `semgrasp.sim.grasp_methods`):

=================  ==========================================================================
``grcnn``          GR-ConvNet alone on the whole image
``mask-grcnn``     segmenter → target mask → GR-ConvNet (the main paper's structure; the mask
                   blanks the rest, or is an input channel for a network trained with it)
``box-grcnn``      GR-ConvNet on the box of the segmenter's target mask
``gt-mask-grcnn``  GR-ConvNet on the true target mask (a perfect segmenter: the upper bound)
``gt-box-grcnn``   GR-ConvNet on the true box of the target (a perfect box detector)
``ssd-grcnn``      GR-ConvNet on the detector's best box of the target class (SSD-GRCNN)
``yolo-gg``        detector ‖ grasp network in two threads, fused (YOLO–GG)
``yolo-gg-serial`` the same two networks one after the other (its latency reference)
``rem``            multi-task REM: the grasps whose predicted class is the target
=================  ==========================================================================

Options: the checkpoints a method `needs` (``segmenter``, ``grasp_net``, ``detector``: a path or
``zoo:NAME``; missing ones default to the zoo model `ZOO_DEFAULTS` names, when the zoo has it),
``mask_dilation`` (pixels, mask-guided methods) and ``device``. The mask mode follows the grasp
network: ``channel`` for one trained with the mask as an input channel, else ``blank``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.core.errors import SemgraspError

Method = Callable[[np.ndarray, np.ndarray, str, Any], Any]


@dataclass(frozen=True)
class MethodSpec:
    """A registered method: `build(options, models)` returns the callable (`models`: a
    `ModelCache`); `needs` names the checkpoints it requires; `zoo` the zoo defaults that
    differ from `ZOO_DEFAULTS` for it."""

    name: str
    description: str
    build: Callable[[dict[str, Any], ModelCache], Method]
    needs: tuple[str, ...] = ()
    zoo: dict[str, str] | None = None


# The zoo models a method's checkpoints default to (`semgrasp zoo list`).
ZOO_DEFAULTS = {
    "segmenter": "improved-deeplabv3plus",
    "grasp_net": "grconvnet",
    "detector": "ssdlite",
}

# how messages name the model given for a need
NEED_NAMES = {"segmenter": "segmenter", "grasp_net": "grasp network", "detector": "detector"}

METHODS: dict[str, MethodSpec] = {}


def register_method(spec: MethodSpec) -> MethodSpec:
    METHODS[spec.name] = spec
    return spec


def option_flag(name: str) -> str:
    """The command-line flag of a method option (``grasp_net`` → ``--grasp-net``)."""
    return "--" + name.replace("_", "-")


class ModelCache:
    """Trained models loaded once per checkpoint and shared by every method built with the
    cache (a command scoring ten methods of one GR-ConvNet loads it once).

    With `classes` (the class names of the data or scene the methods will see, named
    `classes_from` in messages), every model that has classes (segmenter, detector, multi-task
    REM) is paired with them by name when it loads (`semgrasp.core.class_match`): another order
    is noted (targets are looked up by name in each model), another set is refused."""

    def __init__(
        self,
        device: Any = "cpu",
        flags: dict[str, str] | None = None,
        *,
        classes: Sequence[str] | None = None,
        classes_from: str = "the data",
    ) -> None:
        self.device = device
        self.flags = {need: option_flag(need) for need in ZOO_DEFAULTS} | dict(flags or {})
        self.classes = None if classes is None else list(classes)
        self.classes_from = classes_from
        self._loaded: dict[tuple[str, str], Any] = {}

    def _get(self, kind: str, path: str, load: Callable[[], Any]) -> Any:
        key = (kind, str(path))
        if key not in self._loaded:
            self._loaded[key] = load()
        return self._loaded[key]

    def check_classes(self, model_classes: Sequence[str], need: str, path: str) -> None:
        """Pair a model's classes (of the checkpoint `path` given for `need`) with the
        cache's `classes` by name; models without classes fit any data."""
        from semgrasp.core.class_match import match_classes

        if self.classes is None or not model_classes:
            return
        match_classes(
            model_classes,
            self.classes,
            expected_from=f"the {NEED_NAMES.get(need, need)} {path}",
            found_from=self.classes_from,
        )

    def grasp_net(self, path: str):
        from semgrasp.pipelines.task_grasp import GraspNet

        def load():
            net = GraspNet.from_checkpoint(path, self.device)
            self.check_classes(net.classes, "grasp_net", path)
            return net

        return self._get("grasp", path, load)

    def segmenter(self, path: str):
        """``(Segmenter, class names)`` of a segmentation checkpoint (another task's is refused,
        naming the option that gave it: `flags`, e.g. ``{"segmenter": "--seg"}``)."""
        from semgrasp.pipelines.task_grasp import load_segmenter

        def load():
            loaded = load_segmenter(path, self.device, option=self.flags["segmenter"])
            self.check_classes(loaded[1], "segmenter", path)
            return loaded

        return self._get("seg", path, load)

    def detector(self, path: str):
        from semgrasp.models.detector import Detector

        def load():
            detector = Detector.from_checkpoint(path, self.device)
            self.check_classes(detector.classes, "detector", path)
            return detector

        return self._get("det", path, load)


def zoo_options(spec: MethodSpec, options: dict[str, Any]) -> dict[str, str]:
    """``zoo:NAME`` for each of `spec`'s needs that `options` leave empty and the zoo has."""
    from semgrasp.models.pretrained import has_model

    defaults = {**ZOO_DEFAULTS, **(spec.zoo or {})}
    return {
        need: f"zoo:{defaults[need]}"
        for need in spec.needs
        if not options.get(need) and need in defaults and has_model(defaults[need])
    }


def build_method(
    name: str, options: dict[str, Any] | None = None, models: ModelCache | None = None
) -> Method:
    """The method registered as `name`, built with `options` (module docstring). A checkpoint
    the method does not use is an error, not something to ignore."""
    if name not in METHODS:
        raise SemgraspError(f"unknown method {name!r} (known: {', '.join(sorted(METHODS))})")
    spec, options = METHODS[name], dict(options or {})
    checkpoints = {need for other in METHODS.values() for need in other.needs}
    unused = [key for key in options if options[key] and key in checkpoints - set(spec.needs)]
    if unused:
        needs = ", ".join(option_flag(n) for n in spec.needs) or "no model"
        raise SemgraspError(
            f"--method {name} does not use {', '.join(option_flag(n) for n in unused)} "
            f"(it takes {needs})"
        )
    options.update(zoo_options(spec, options))
    missing = [need for need in spec.needs if not options.get(need)]
    if missing:
        raise SemgraspError(
            f"method {name!r} needs {', '.join(option_flag(m) for m in missing)} (the zoo has "
            "no default model for it: `semgrasp zoo list`)"
        )
    return spec.build(options, models or ModelCache(options.get("device", "cpu")))


# -- the methods ------------------------------------------------------------------------------


def build_methods(
    rows: Sequence[tuple[str, str, dict[str, Any]]],
    device: Any = "cpu",
    models: ModelCache | None = None,
) -> dict[str, Method]:
    """``{row name: method}`` of ``(row name, registered method, options)`` rows, sharing one
    `ModelCache` (each model loaded once). ``functools.partial(build_methods, rows, device)``
    is what worker processes build their own methods with."""
    models = models or ModelCache(device)
    return {label: build_method(name, options, models) for label, name, options in rows}


class PipelineMethod:
    """A pipeline (anything with ``predict(rgb, depth, target)``) as a method."""

    def __init__(self, pipeline: Any) -> None:
        self.pipeline = pipeline

    def __call__(self, rgb: np.ndarray, depth: np.ndarray, target: str, truth: Any = None):
        return self.pipeline.predict(rgb, depth, target)


class GroundTruthMethod:
    """GR-ConvNet given the true target mask (`box=False`: the mask-guided structure with a
    perfect segmenter) or the true box (`box=True`: a perfect box detector), from the
    `semgrasp.eval.task_grasp.GroundTruth` of the call."""

    def __init__(self, grasp_net: Any, box: bool = False) -> None:
        from semgrasp.pipelines.task_grasp import TaskGraspPipeline

        self.box = box
        mode = "none" if box else mask_mode(grasp_net)
        self.pipeline = TaskGraspPipeline(None, grasp_net, mode)

    def __call__(self, rgb: np.ndarray, depth: np.ndarray, target: str, truth: Any):
        from semgrasp.pipelines.task_grasp import GraspResult

        if truth is None or (truth.box if self.box else truth.mask) is None:
            times = {"total": 0.0}
            return GraspResult(None, 0.0, None, times, reason=f"{target!r} not in view")
        if self.box:
            return self.pipeline.predict(rgb, depth, target, box=truth.box)
        return self.pipeline.predict(
            rgb, depth, target, mask=truth.mask, background=truth.background
        )


def mask_mode(grasp_net: Any) -> str:
    """``channel`` for a network trained with the mask as an input channel, else ``blank``."""
    return "channel" if grasp_net.view.inputs == "rgbd-mask" else "blank"


def mask_box(mask: np.ndarray) -> tuple[float, float, float, float] | None:
    """The (x, y, w, h) pixel box around the largest 8-connected region of a bool mask (a box
    detector reports one box per object, not one around every pixel of a class), or None when
    the mask is empty."""
    import cv2

    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    if count <= 1:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, w, h = (float(v) for v in stats[largest, :4])
    return x - 0.5, y - 0.5, w, h


def _segmenting(options: dict[str, Any], models: ModelCache):
    from semgrasp.pipelines.task_grasp import TaskGraspPipeline

    net = models.grasp_net(options["grasp_net"])
    segmenter, classes = models.segmenter(options["segmenter"])
    return TaskGraspPipeline(
        segmenter,
        net,
        mask_mode(net),
        class_names=classes,
        mask_dilation=int(options.get("mask_dilation") or 0),
    )


def _grcnn(options: dict[str, Any], models: ModelCache) -> Method:
    from semgrasp.pipelines.task_grasp import TaskGraspPipeline

    return PipelineMethod(TaskGraspPipeline(None, models.grasp_net(options["grasp_net"]), "none"))


def _mask_grcnn(options: dict[str, Any], models: ModelCache) -> Method:
    return PipelineMethod(_segmenting(options, models))


def _box_grcnn(options: dict[str, Any], models: ModelCache) -> Method:
    from semgrasp.pipelines.task_grasp import BoxCropPipeline

    segmenting = _segmenting({**options, "mask_dilation": 0}, models)

    def boxes(rgb, depth, target):
        return mask_box(segmenting.target_mask(segmenting.segmenter(rgb), target))

    return PipelineMethod(BoxCropPipeline(segmenting.grasp_net, boxes))


def _ground_truth(box: bool) -> Callable[[dict[str, Any], ModelCache], Method]:
    def build(options: dict[str, Any], models: ModelCache) -> Method:
        return GroundTruthMethod(models.grasp_net(options["grasp_net"]), box)

    return build


def _ssd_grcnn(options: dict[str, Any], models: ModelCache) -> Method:
    from semgrasp.pipelines.task_grasp import BoxCropPipeline

    detector = models.detector(options["detector"])
    return PipelineMethod(
        BoxCropPipeline(
            models.grasp_net(options["grasp_net"]),
            lambda rgb, depth, target: detector.best_box(rgb, target),
        )
    )


def _yolo_gg(parallel: bool) -> Callable[[dict[str, Any], ModelCache], Method]:
    def build(options: dict[str, Any], models: ModelCache) -> Method:
        from semgrasp.pipelines.yolo_gg import YoloGGPipeline

        detector = models.detector(options["detector"])
        net = models.grasp_net(options["grasp_net"])
        return PipelineMethod(YoloGGPipeline(detector, net, parallel=parallel))

    return build


def _rem(options: dict[str, Any], models: ModelCache) -> Method:
    from semgrasp.pipelines.task_grasp import TaskGraspPipeline

    net = models.grasp_net(options["grasp_net"])
    if not net.classes:  # only a multi-task detector predicts object classes
        raise SemgraspError(
            f"method 'rem': {options['grasp_net']} is not a rem_multitask checkpoint"
        )
    return PipelineMethod(TaskGraspPipeline(None, net, "none"))


for _spec in (
    MethodSpec("grcnn", "GR-ConvNet alone on the whole image", _grcnn, ("grasp_net",)),
    MethodSpec(
        "mask-grcnn",
        "segmenter + target mask + GR-ConvNet (the main paper's structure)",
        _mask_grcnn,
        ("segmenter", "grasp_net"),
        {"grasp_net": "grconvnet-blank"},
    ),
    MethodSpec(
        "box-grcnn",
        "GR-ConvNet on the box of the segmenter's target mask",
        _box_grcnn,
        ("segmenter", "grasp_net"),
    ),
    MethodSpec(
        "gt-mask-grcnn",
        "GR-ConvNet on the true target mask (a perfect segmenter)",
        _ground_truth(box=False),
        ("grasp_net",),
        {"grasp_net": "grconvnet-blank"},
    ),
    MethodSpec(
        "gt-box-grcnn",
        "GR-ConvNet on the true box of the largest target object (a perfect detector)",
        _ground_truth(box=True),
        ("grasp_net",),
    ),
    MethodSpec(
        "ssd-grcnn",
        "GR-ConvNet on the detector's best box of the target class (SSD-GRCNN)",
        _ssd_grcnn,
        ("detector", "grasp_net"),
    ),
    MethodSpec(
        "yolo-gg",
        "detector ‖ grasp network in two threads; detector centre + grasp maps (YOLO–GG)",
        _yolo_gg(parallel=True),
        ("detector", "grasp_net"),
    ),
    MethodSpec(
        "yolo-gg-serial",
        "YOLO–GG's two networks one after the other (its latency reference)",
        _yolo_gg(parallel=False),
        ("detector", "grasp_net"),
    ),
    MethodSpec(
        "rem",
        "multi-task REM: the grasps whose predicted object class is the target (no segmenter)",
        _rem,
        ("grasp_net",),
        {"grasp_net": "rem-multitask"},
    ),
):
    register_method(_spec)

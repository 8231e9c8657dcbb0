"""Grasping methods for the trials, registered by name.

A method is a callable ``(rgb, depth, target_class, observation) -> result`` where `result`
has ``.grasp`` (a (5,) array ``(cx, cy, theta, opening, jaw)`` in image pixels, or None with
``.reason``), ``.quality``, ``.mask`` and ``.times`` (seconds per stage) — the shape of
`semgrasp.task_grasp_pipeline.GraspResult`. `observation` is the robot's
`semgrasp.sim.robot.Observation`; only the ``oracle`` may read its ground-truth fields.

Registered: ``oracle`` (ground truth), and on the task-oriented pipeline of
`semgrasp.task_grasp_pipeline` with trained checkpoints: ``mask-grcnn`` (segmenter + the
target's mask + GR-ConvNet: the main paper's structure), ``grcnn`` (GR-ConvNet alone on the
whole image) and ``box-grcnn`` (GR-ConvNet on the bounding box of the segmenter's target
mask: a box-crop baseline with the same perception as ``mask-grcnn``, so the two differ only
in box against contour); ``gt-mask-grcnn`` and ``gt-box-grcnn`` give GR-ConvNet the true
target mask or box (perfect perception: the structures' upper bounds, no segmenter needed).
With a trained box detector (``semgrasp train det``, `--detector`): ``ssd-grcnn`` (GR-ConvNet
on the crop of the detector's best box of the target class: the main paper's SSD-GRCNN) and
``yolo-gg`` (detector and grasp network in two threads, fused: the second paper's YOLO–GG,
`semgrasp.yolo_gg_pipeline`). ``rem``: the multi-task REM
detector (`--grasp-net` a ``rem_multitask`` checkpoint) alone, the target chosen by the object
class its grasps predict (no segmenter).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec
from semgrasp.sim.robot import Observation

Method = Callable[[np.ndarray, np.ndarray, str, Observation], Any]


@dataclass(frozen=True)
class MethodSpec:
    """A registered method: `build(options)` returns the callable; `needs` names the options
    it requires (e.g. checkpoints); an option missing from the call defaults to ``zoo:NAME``
    with the name `ZOO_DEFAULTS` gives it, when the zoo has that model."""

    name: str
    description: str
    build: Callable[[dict[str, Any]], Method]
    needs: tuple[str, ...] = ()
    zoo: dict[str, str] | None = None  # per-method zoo defaults that differ from ZOO_DEFAULTS


# The zoo models a method's options default to (`semgrasp zoo list`).
ZOO_DEFAULTS = {
    "segmenter": "improved-deeplabv3plus",
    "grasp_net": "grconvnet",
    "detector": "ssdlite",
}


METHODS: dict[str, MethodSpec] = {}


def register_method(spec: MethodSpec) -> MethodSpec:
    METHODS[spec.name] = spec
    return spec


def option_flag(name: str) -> str:
    """The command-line flag of a method option (``grasp_net`` → ``--grasp-net``)."""
    return "--" + name.replace("_", "-")


def build_method(name: str, options: dict[str, Any] | None = None) -> Method:
    """The method registered as `name`, built with `options`."""
    from semgrasp.errors import SemgraspError

    if name not in METHODS:
        raise SemgraspError(f"unknown method {name!r} (known: {', '.join(sorted(METHODS))})")
    spec, options = METHODS[name], dict(options or {})
    models = {need for other in METHODS.values() for need in other.needs}
    unused = [key for key in options if options[key] and key in models - set(spec.needs)]
    if unused:  # a model the method does not use is a mistake, not something to ignore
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
    return spec.build(options)


def zoo_options(spec: MethodSpec, options: dict[str, Any]) -> dict[str, str]:
    """``zoo:NAME`` for each of `spec`'s needs that `options` leave empty and the zoo has."""
    from semgrasp.models.pretrained import has_model

    defaults = {**ZOO_DEFAULTS, **(spec.zoo or {})}
    return {
        need: f"zoo:{defaults[need]}"
        for need in spec.needs
        if not options.get(need) and need in defaults and has_model(defaults[need])
    }


class OracleMethod:
    """Ground truth as a method: the target class's objects' true masks and the geometric
    grasp labels of `semgrasp.sim.grasp_labels.view_grasps` (projected with the true camera
    pose). Best: on the target object that reaches highest (the one on top of the pile, the
    least likely to be pinned), the label nearest the object's frame origin (its middle, for
    a balanced lift)."""

    def __init__(self, spec: ParallelGripperSpec = DEFAULT_GRIPPER) -> None:
        self.spec = spec

    def __call__(self, rgb, depth, target_class: str, observation: Observation):
        from semgrasp.sim.clutter_scene import RenderedView
        from semgrasp.sim.grasp_labels import view_grasps
        from semgrasp.task_grasp_pipeline import GraspResult

        start = time.perf_counter()
        view = RenderedView(
            rgb,
            depth,
            observation.segmentation,
            observation.K,
            observation.true_camera_pose,
        )
        objects, poses = list(observation.objects), observation.object_poses
        labels, trials = view_grasps(objects, poses, view, self.spec, with_trials=True)
        targets = [i for i, o in enumerate(objects) if o.class_name == target_class]
        mask = np.isin(observation.segmentation, np.array(targets) + 1)
        best, best_key = None, None
        for index in targets:
            if not trials[index]:
                continue
            top = max(trial.centre[2] for trial in trials[index])
            origin = poses[index][:3, 3]
            for row, trial in zip(labels[index], trials[index], strict=True):
                off_centre = float(np.linalg.norm(np.array(trial.centre) - origin))
                key = (top, -off_centre)
                if best_key is None or key > best_key:
                    best, best_key = row, key
        seconds = time.perf_counter() - start
        times = {"total": seconds}
        if best is None:
            reason = "target not seen" if not mask.any() else "no collision-free label"
            return GraspResult(None, 0.0, mask, times, reason=reason)
        return GraspResult(np.asarray(best, dtype=np.float64), 1.0, mask, times)


register_method(
    MethodSpec(
        "oracle",
        "ground-truth mask + geometric labels (top object, grasp nearest its middle)",
        lambda options: OracleMethod(),
    )
)


class PipelineMethod:
    """A `semgrasp.task_grasp_pipeline` pipeline (anything with ``predict(rgb, depth,
    target)``) as a method."""

    def __init__(self, pipeline) -> None:
        self.pipeline = pipeline

    def __call__(self, rgb, depth, target_class: str, observation: Observation):
        return self.pipeline.predict(rgb, depth, target_class)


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


class GroundTruthMaskMethod:
    """GR-ConvNet with the simulator's true target mask: the mask-guided structure with a
    perfect segmenter (``box=True``: on the true box of the largest target object, a perfect
    box detector). Isolates contour against box against whole image for one grasp network."""

    def __init__(self, grasp_net, box: bool = False) -> None:
        from semgrasp.task_grasp_pipeline import TaskGraspPipeline

        self.box = box
        self.pipeline = TaskGraspPipeline(None, grasp_net, "none" if box else "blank")

    def __call__(self, rgb, depth, target_class: str, observation: Observation):
        targets = [i + 1 for i, o in enumerate(observation.objects) if o.class_name == target_class]
        mask = np.isin(observation.segmentation, targets)
        background = observation.segmentation == 0
        if self.box:
            box = mask_box(mask)
            if box is None:
                return _not_found(target_class)
            return self.pipeline.predict(rgb, depth, target_class, box=box)
        return self.pipeline.predict(rgb, depth, target_class, mask=mask, background=background)


def _not_found(target_class: str):
    from semgrasp.task_grasp_pipeline import GraspResult

    return GraspResult(None, 0.0, None, {"total": 0.0}, reason=f"{target_class!r} not in view")


def _mask_grcnn(options: dict[str, Any]) -> Method:
    from semgrasp.task_grasp_pipeline import TaskGraspPipeline

    return PipelineMethod(
        TaskGraspPipeline.from_checkpoints(
            options["segmenter"],
            options["grasp_net"],
            "blank",
            segmenter_option=option_flag("segmenter"),
            mask_dilation=int(options.get("mask_dilation", 0)),
        )
    )


def _grcnn(options: dict[str, Any]) -> Method:
    from semgrasp.task_grasp_pipeline import TaskGraspPipeline

    return PipelineMethod(TaskGraspPipeline.from_checkpoints(None, options["grasp_net"], "none"))


def box_crop_method(segmenting, grasp_net) -> Method:
    """GR-ConvNet (`grasp_net`, a `GraspNet`) on the box around the target's mask that
    `segmenting` (a `TaskGraspPipeline` with a segmenter and class names) finds."""
    from semgrasp.task_grasp_pipeline import BoxCropPipeline

    def boxes(rgb, depth, target):
        return mask_box(segmenting.target_mask(segmenting.segmenter(rgb), target))

    return PipelineMethod(BoxCropPipeline(grasp_net, boxes))


def _box_grcnn(options: dict[str, Any]) -> Method:
    from semgrasp.task_grasp_pipeline import TaskGraspPipeline

    segmenting = TaskGraspPipeline.from_checkpoints(
        options["segmenter"],
        options["grasp_net"],
        "blank",
        segmenter_option=option_flag("segmenter"),
    )
    return box_crop_method(segmenting, segmenting.grasp_net)


def _ground_truth(box: bool) -> Callable[[dict[str, Any]], Method]:
    def build(options: dict[str, Any]) -> Method:
        from semgrasp.task_grasp_pipeline import GraspNet

        return GroundTruthMaskMethod(GraspNet.from_checkpoint(options["grasp_net"]), box)

    return build


def _ssd_grcnn(options: dict[str, Any]) -> Method:
    from semgrasp.models.detector import Detector
    from semgrasp.task_grasp_pipeline import BoxCropPipeline, GraspNet

    detector = Detector.from_checkpoint(options["detector"])
    return PipelineMethod(
        BoxCropPipeline(
            GraspNet.from_checkpoint(options["grasp_net"]),
            lambda rgb, depth, target: detector.best_box(rgb, target),
        )
    )


def _yolo_gg(options: dict[str, Any]) -> Method:
    from semgrasp.models.detector import Detector
    from semgrasp.task_grasp_pipeline import GraspNet
    from semgrasp.yolo_gg_pipeline import YoloGGPipeline

    return PipelineMethod(
        YoloGGPipeline(
            Detector.from_checkpoint(options["detector"]),
            GraspNet.from_checkpoint(options["grasp_net"]),
        )
    )


for _spec in (
    MethodSpec(
        "ssd-grcnn",
        "GR-ConvNet on the detector's best box of the target class (SSD-GRCNN)",
        _ssd_grcnn,
        ("detector", "grasp_net"),
    ),
    MethodSpec(
        "yolo-gg",
        "detector ‖ grasp network in two threads; detector centre + grasp maps (YOLO–GG)",
        _yolo_gg,
        ("detector", "grasp_net"),
    ),
    MethodSpec(
        "mask-grcnn",
        "segmenter + target mask + GR-ConvNet (the main paper's structure)",
        _mask_grcnn,
        ("segmenter", "grasp_net"),
        {"grasp_net": "grconvnet-blank"},
    ),
    MethodSpec("grcnn", "GR-ConvNet alone on the whole image", _grcnn, ("grasp_net",)),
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
):
    register_method(_spec)


def _rem(options: dict[str, Any]) -> Method:
    from semgrasp.errors import SemgraspError
    from semgrasp.task_grasp_pipeline import GraspNet, TaskGraspPipeline

    net = GraspNet.from_checkpoint(options["grasp_net"])
    if net.anchor_grid is None or not net.anchor_grid.num_classes:
        raise SemgraspError(
            f"method 'rem': {options['grasp_net']} is not a rem_multitask checkpoint"
        )
    return PipelineMethod(TaskGraspPipeline(None, net, "none"))


register_method(
    MethodSpec(
        "rem",
        "multi-task REM: the grasps whose predicted object class is the target (no segmenter)",
        _rem,
        ("grasp_net",),
        {"grasp_net": "rem-multitask"},
    )
)

"""The registered segmentation models: DeepLabV3+ (baseline) and the improved DeepLabV3+.

Reference figures are for 21 classes (VOC), output stride 16, 512×512 input; parameters and
FLOPs (torch.utils.flop_counter, which counts a multiply-add as 2 FLOPs) were measured from
built models with `semgrasp bench model` (docs/segmentation.md); tests check the parameters.
"""

from __future__ import annotations

from typing import Any

from torch import nn

from semgrasp.models.deeplabv3plus import build_deeplabv3plus
from semgrasp.models.registry import RGB_INPUT, register_model


@register_model(
    "deeplabv3plus",
    task="segmentation",
    summary="DeepLabV3+ (ASPP + concatenation decoder); backbone xception65, resnet50 or "
    "mobilenet_v2; output stride 8 or 16",
    input=RGB_INPUT,
    defaults={"backbone": "xception65", "output_stride": 16},
    reference={"num_classes": 21, "output_stride": 16, "params": 54_711_461, "gflops": 165.64},
)
def deeplabv3plus(num_classes: int, **options: Any) -> nn.Module:
    return build_deeplabv3plus(num_classes, **options)


@register_model(
    "improved_deeplabv3plus",
    task="segmentation",
    summary="the main paper's DeepLabV3+: MobileNetV2 + CBAM(low) + CBAM(high) + ASPP + AFFM",
    input=RGB_INPUT,
    defaults={"output_stride": 16, "cbam_low": True, "cbam_high": True, "affm": True},
    reference={"num_classes": 21, "output_stride": 16, "params": 5_841_308, "gflops": 52.63},
)
def improved_deeplabv3plus(num_classes: int, **options: Any) -> nn.Module:
    """Options: output_stride, cbam_low, cbam_high, affm (ablation switches), width_mult,
    decoder_channels, low_project_channels, backbone_weights."""
    if "backbone" in options:
        raise ValueError("improved_deeplabv3plus always uses mobilenet_v2 (see deeplabv3plus)")
    return build_deeplabv3plus(num_classes, backbone="mobilenet_v2", **options)


# ---- grasp networks: output N×4×H×W maps (quality, cos 2θ, sin 2θ, width) -------
# Parameter counts measured from built models (tests/models/test_grasp_networks.py checks them).


def _grasp_input(channels: int, size: int, divisible_by: int) -> dict[str, Any]:
    from semgrasp.datasets.grasp_dataset import INPUT_CHANNELS

    return {
        "channels": channels,
        "order": "depth, R, G, B, mask (as chosen by the grasp data's `inputs`: "
        + ", ".join(f"{k}={v}" for k, v in INPUT_CHANNELS.items())
        + ")",
        "range": "depth: (d − median) / depth_scale clipped to ±1; RGB: x/255 − 0.5; mask 0/1",
        "reference_size": (size, size),
        "divisible_by": divisible_by,
    }


def _no_classes(num_classes: int | None) -> None:
    if num_classes not in (None, 0):
        raise ValueError("grasp networks have four fixed map heads; num_classes does not apply")


@register_model(
    "grconvnet",
    task="grasp",
    summary="GR-ConvNet: 3 conv + 5 residual blocks + 3 transposed conv, heads quality / "
    "cos 2θ / sin 2θ / width; options input_channels, channel_size, dropout",
    input=_grasp_input(4, 224, 1),
    defaults={"input_channels": 4, "channel_size": 32, "dropout": 0.0},
    reference={"input_channels": 4, "channel_size": 32, "size": 224, "params": 1_900_900},
)
def grconvnet(num_classes: int | None = None, **options: Any) -> nn.Module:
    from semgrasp.models.grconvnet import GRConvNet

    _no_classes(num_classes)
    return GRConvNet(**options)


@register_model(
    "ggcnn",
    task="grasp",
    summary="GG-CNN: 3 strided conv + 3 transposed conv, no batch norm, 2×2 heads (depth in)",
    input=_grasp_input(1, 300, 1),
    defaults={"input_channels": 1},
    reference={"input_channels": 1, "size": 300, "params": 62_420},
)
def ggcnn(num_classes: int | None = None, **options: Any) -> nn.Module:
    from semgrasp.models.ggcnn import GGCNN

    _no_classes(num_classes)
    return GGCNN(**options)


@register_model(
    "ggcnn2",
    task="grasp",
    summary="GG-CNN2: conv + max-pool encoder, dilated convs, bilinear upsampling, 1×1 heads",
    input=_grasp_input(1, 300, 1),
    defaults={"input_channels": 1},
    reference={"input_channels": 1, "size": 300, "params": 66_676},
)
def ggcnn2(num_classes: int | None = None, **options: Any) -> nn.Module:
    from semgrasp.models.ggcnn import GGCNN2

    _no_classes(num_classes)
    return GGCNN2(**options)


# ---- box detectors: torchvision detection outputs (boxes, labels, scores) -------


@register_model(
    "ssdlite",
    task="detection",
    summary="SSDlite320-MobileNetV3-Large (torchvision, random weights): the SSD of SSD-GRCNN "
    "and YOLO–GG's one-stage detector; options size, width_mult, min_ratio",
    input={
        "channels": 3,
        "order": "RGB",
        "range": "[0, 1] (the model normalises to [-1, 1] itself)",
        "reference_size": (320, 320),
        "divisible_by": 1,
    },
    defaults={"size": 320, "width_mult": 1.0, "min_ratio": 0.2},
    reference={"num_classes": 15, "size": 320, "width_mult": 1.0, "params": 2_386_700},
)
def ssdlite(num_classes: int, **options: Any) -> nn.Module:
    from semgrasp.models.detector import build_ssdlite

    return build_ssdlite(num_classes, **options)


# ---- REM: one-stage anchor-grid grasp detector, output N×2×A×channels×G×G -----
# (final and intermediate heads, layout of semgrasp.grasps.grasp_anchors). anchor_sizes "auto" is
# resolved by the grasp task from the training grasps; a built model needs actual pairs.

_REM_DEFAULTS = {
    "input_channels": 4,
    "backbone": "resnet18",
    "stride": 8,
    "orientations": 6,
    "anchor_sizes": "auto",
    "anchors": 3,
    "ensemble": True,
    "rotation_kernel": 3,
}


def _build_rem(num_classes: int, options: dict[str, Any]) -> nn.Module:
    from semgrasp.models.rem import REM

    options = dict(options)
    options.pop("anchors", None)  # how many sizes "auto" makes; the sizes themselves decide
    if isinstance(options.get("anchor_sizes"), str):
        raise ValueError(
            "anchor_sizes 'auto' must be resolved to (opening, jaw) pairs first (the grasp "
            "task does it from the training grasps); or pass e.g. anchor_sizes=[[20, 10]]"
        )
    return REM(num_classes=num_classes, **options)


@register_model(
    "rem",
    task="grasp",
    summary="REM: ResNet trunk + anchor grid (size anchors, K angle classes + residual) + the "
    "rotation ensemble module; options backbone, stride, orientations, anchor_sizes, ensemble",
    input=_grasp_input(4, 224, 1),
    defaults=_REM_DEFAULTS,
    reference={
        "input_channels": 4,
        "stride": 8,
        "orientations": 6,
        "anchors": 3,
        "params": 895_110,
    },
    grasp_output="anchors",
)
def rem(num_classes: int | None = None, **options: Any) -> nn.Module:
    _no_classes(num_classes)
    return _build_rem(0, options)


@register_model(
    "rem_multitask",
    task="grasp",
    summary="multi-task REM: every grasp anchor also predicts the object class (num_classes, "
    "index = label value, background included), so a target class selects its grasps",
    input=_grasp_input(4, 224, 1),
    defaults=_REM_DEFAULTS,
    reference={
        "input_channels": 4,
        "stride": 8,
        "orientations": 6,
        "anchors": 3,
        "num_classes": 15,
        "params": 912_480,
    },
    grasp_output="class_anchors",
)
def rem_multitask(num_classes: int | None = None, **options: Any) -> nn.Module:
    if not num_classes or num_classes < 2:
        raise ValueError("rem_multitask needs num_classes ≥ 2 (the data's class names)")
    return _build_rem(int(num_classes), options)

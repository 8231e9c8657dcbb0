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


# ---- grasp networks (issue #7): output N×4×H×W maps (quality, cos 2θ, sin 2θ, width) -------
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

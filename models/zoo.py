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

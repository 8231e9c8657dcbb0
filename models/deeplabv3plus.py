"""DeepLabV3+ composed as encoder + decoder + head, baseline and improved (main paper, III-A).

Shapes: input N×3×H×W (RGB, ImageNet-normalised), output N×num_classes×H×W logits.

- Baseline decoder: ASPP on the high-level feature → 1×1 → upsample to stride 4; the
  low-level feature → 1×1 to 48 channels; concatenation → two 3×3 convs.
- Improved (Fig. 2): CBAM on the high-level feature before ASPP and on the low-level feature
  before its 1×1 conv; AFFM instead of the concatenation. Each switch is a flag, for ablations.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from semgrasp.models.affm import AFFM
from semgrasp.models.aspp import ASPP, conv_bn_relu, upsample_to
from semgrasp.models.cbam import CBAM


class DeepLabV3PlusDecoder(nn.Module):
    """Fuses (low, high) encoder features into one map at the low-level stride (4)."""

    def __init__(
        self,
        low_channels: int,
        high_channels: int,
        *,
        channels: int = 256,
        low_project_channels: int = 48,
        atrous_rates: Sequence[int] = (6, 12, 18),
        cbam_low: bool = False,
        cbam_high: bool = False,
        affm: bool = False,
        cbam_reduction: int = 16,
        affm_reduction: int = 16,
    ) -> None:
        super().__init__()
        self.cbam_low = CBAM(low_channels, cbam_reduction) if cbam_low else nn.Identity()
        self.cbam_high = CBAM(high_channels, cbam_reduction) if cbam_high else nn.Identity()
        self.aspp = ASPP(high_channels, channels, atrous_rates)
        self.low_project = conv_bn_relu(low_channels, low_project_channels)
        self.affm = AFFM(low_project_channels, channels, affm_reduction) if affm else None
        self.fuse = nn.Sequential(
            conv_bn_relu(low_project_channels + channels, channels, 3),
            conv_bn_relu(channels, channels, 3),
        )
        self.out_channels = channels

    def forward(self, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
        low = self.low_project(self.cbam_low(low))
        multi = upsample_to(self.aspp(self.cbam_high(high)), low.shape[-2:])
        if self.affm is None:
            return self.fuse(torch.cat([low, multi], dim=1))
        return self.fuse(self.affm(low, multi))


class SegmentationHead(nn.Module):
    """1×1 classifier, then bilinear upsampling to the input image's size."""

    def __init__(self, in_channels: int, num_classes: int) -> None:
        super().__init__()
        self.classifier = nn.Conv2d(in_channels, num_classes, 1)

    def forward(self, features: torch.Tensor, size: Sequence[int]) -> torch.Tensor:
        return upsample_to(self.classifier(features), size)


class SegmentationModel(nn.Module):
    """encoder → decoder → head, in the style of segmentation_models_pytorch."""

    def __init__(self, encoder: nn.Module, decoder: nn.Module, head: nn.Module) -> None:
        super().__init__()
        self.encoder = encoder
        self.decoder = decoder
        self.head = head

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        low, high = self.encoder(image)
        return self.head(self.decoder(low, high), image.shape[-2:])


def atrous_rates(output_stride: int) -> tuple[int, int, int]:
    """ASPP rates 6/12/18 at output stride 16, doubled at 8 (same receptive field in pixels)."""
    return (6, 12, 18) if output_stride == 16 else (12, 24, 36)


def build_deeplabv3plus(
    num_classes: int,
    *,
    backbone: str = "xception65",
    output_stride: int = 16,
    backbone_weights: str | None = None,
    cbam_low: bool = False,
    cbam_high: bool = False,
    affm: bool = False,
    decoder_channels: int = 256,
    low_project_channels: int = 48,
    **backbone_options,
) -> SegmentationModel:
    """DeepLabV3+ with any registered backbone; `cbam_*` / `affm` switch the paper's additions."""
    from semgrasp.models.encoders import build_encoder

    encoder = build_encoder(
        backbone, output_stride=output_stride, weights=backbone_weights, **backbone_options
    )
    decoder = DeepLabV3PlusDecoder(
        encoder.low_channels,
        encoder.high_channels,
        channels=decoder_channels,
        low_project_channels=low_project_channels,
        atrous_rates=atrous_rates(output_stride),
        cbam_low=cbam_low,
        cbam_high=cbam_high,
        affm=affm,
    )
    return SegmentationModel(encoder, decoder, SegmentationHead(decoder.out_channels, num_classes))

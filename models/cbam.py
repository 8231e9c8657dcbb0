"""CBAM: the convolutional block attention module (main paper, section III-A, equations 3-5).

CBAM refines a feature map `F` (N×C×H×W) with a channel attention map `M_c(F)` (N×C×1×1) and
then a spatial attention map `M_s(F1)` (N×1×H×W). Both maps are in (0, 1) and multiply the
features; shapes are unchanged.
"""

from __future__ import annotations

import torch
from torch import nn


def clamped_hidden(channels: int, reduction: int, minimum: int = 8) -> int:
    """Hidden width of a channel MLP: channels // reduction, but at least min(channels, minimum).

    The paper's reduction 16 would leave MobileNetV2's 24-channel low-level map a 1-unit MLP;
    the clamp keeps it useful (docs/segmentation.md).
    """
    return max(channels // reduction, min(channels, minimum))


class ChannelAttention(nn.Module):
    """M_c(F) = σ(MLP(AvgPool(F)) + MLP(MaxPool(F)))  (equation 4); the MLP is shared."""

    def __init__(self, channels: int, reduction: int = 16, min_hidden: int = 8) -> None:
        super().__init__()
        hidden = clamped_hidden(channels, reduction, min_hidden)
        self.mlp = nn.Sequential(
            nn.Conv2d(channels, hidden, 1, bias=False),
            nn.ReLU(inplace=True),
            nn.Conv2d(hidden, channels, 1, bias=False),
        )

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        average = torch.mean(features, dim=(2, 3), keepdim=True)
        maximum = torch.amax(features, dim=(2, 3), keepdim=True)
        return torch.sigmoid(self.mlp(average) + self.mlp(maximum))


class SpatialAttention(nn.Module):
    """M_s(F1) = σ(f7×7([AvgPool_c(F1); MaxPool_c(F1)]))  (equation 5), pooling over channels."""

    def __init__(self, kernel_size: int = 7) -> None:
        super().__init__()
        self.conv = nn.Conv2d(2, 1, kernel_size, padding=kernel_size // 2, bias=False)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        average = torch.mean(features, dim=1, keepdim=True)
        maximum = torch.amax(features, dim=1, keepdim=True)
        return torch.sigmoid(self.conv(torch.cat([average, maximum], dim=1)))


class CBAM(nn.Module):
    """F1 = M_c(F) ⊗ F;  F_refine = M_s(F1) ⊗ F1  (equation 3)."""

    def __init__(
        self, channels: int, reduction: int = 16, kernel_size: int = 7, min_hidden: int = 8
    ) -> None:
        super().__init__()
        self.channel = ChannelAttention(channels, reduction, min_hidden)
        self.spatial = SpatialAttention(kernel_size)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        refined = self.channel(features) * features
        return self.spatial(refined) * refined

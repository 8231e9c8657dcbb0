"""ASPP: atrous spatial pyramid pooling (DeepLabV3+, main paper section II-A).

A 1×1 convolution, three 3×3 atrous convolutions (rates 6, 12, 18 at output stride 16; doubled
at output stride 8), and global average pooling, concatenated and projected by a 1×1
convolution. Input N×C_in×h×w, output N×C_out×h×w.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn


def conv_bn_relu(
    in_channels: int, out_channels: int, kernel_size: int = 1, dilation: int = 1
) -> nn.Sequential:
    padding = dilation * (kernel_size - 1) // 2
    return nn.Sequential(
        nn.Conv2d(
            in_channels, out_channels, kernel_size, padding=padding, dilation=dilation, bias=False
        ),
        nn.BatchNorm2d(out_channels),
        nn.ReLU(inplace=True),
    )


class ImagePooling(nn.Module):
    """Global average pooling → 1×1 conv → broadcast back to the input's size."""

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.project = conv_bn_relu(in_channels, out_channels)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        pooled = self.project(torch.mean(features, dim=(2, 3), keepdim=True))
        return pooled.expand(-1, -1, features.shape[2], features.shape[3])


class ASPP(nn.Module):
    def __init__(
        self,
        in_channels: int,
        out_channels: int = 256,
        rates: Sequence[int] = (6, 12, 18),
        dropout: float = 0.1,
    ) -> None:
        super().__init__()
        branches = [conv_bn_relu(in_channels, out_channels)]
        branches += [conv_bn_relu(in_channels, out_channels, 3, rate) for rate in rates]
        branches.append(ImagePooling(in_channels, out_channels))
        self.branches = nn.ModuleList(branches)
        self.project = nn.Sequential(
            conv_bn_relu(out_channels * len(branches), out_channels), nn.Dropout(dropout)
        )

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.project(torch.cat([branch(features) for branch in self.branches], dim=1))


def upsample_to(features: torch.Tensor, size: Sequence[int]) -> torch.Tensor:
    """Bilinear resize to (height, width), align_corners=False."""
    return F.interpolate(features, size=tuple(size), mode="bilinear", align_corners=False)

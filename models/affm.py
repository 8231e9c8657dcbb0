"""AFFM: the attention feature fusion module (main paper, section III-A, Fig. 4, equations 6-8).

AFFM replaces DeepLabV3+'s plain concatenation of the low-level feature F_low (N×B×H×W) and
the upsampled multi-scale feature F_multi (N×C×H×W). The output is N×(B+C)×H×W, the same
shape the concatenation gives, so the rest of the decoder is unchanged.
"""

from __future__ import annotations

import torch
from torch import nn

from semgrasp.models.cbam import clamped_hidden


class AFFM(nn.Module):
    """Channel-attention fusion of a low-level and a multi-scale feature map.

    F_GAP = GAP(F_low ⊙ F_multi)  (⊙ = channel concatenation);
    F_ca_low   = ω2(ω1(F_GAP)) ⊗ F_low ⊕ F_low        (equation 6)
    F_ca_multi = ω3(ω1(F_GAP)) ⊗ F_multi ⊕ F_multi    (equation 7)
    F_fusion   = F_ca_low ⊙ F_ca_multi                (equation 8)

    Each weight module ω is a 1×1 convolution followed by a sigmoid, as the paper's text says
    ("each module is composed of a 1×1 convolution and a sigmoid function"): ω1 compresses
    B+C channels to `hidden`, ω2 and ω3 decompress to B and C.
    """

    def __init__(
        self, low_channels: int, multi_channels: int, reduction: int = 16, min_hidden: int = 8
    ) -> None:
        super().__init__()
        total = low_channels + multi_channels
        hidden = clamped_hidden(total, reduction, min_hidden)
        self.low_channels = low_channels
        self.omega1 = nn.Sequential(nn.Conv2d(total, hidden, 1), nn.Sigmoid())
        self.omega2 = nn.Sequential(nn.Conv2d(hidden, low_channels, 1), nn.Sigmoid())
        self.omega3 = nn.Sequential(nn.Conv2d(hidden, multi_channels, 1), nn.Sigmoid())

    def forward(self, low: torch.Tensor, multi: torch.Tensor) -> torch.Tensor:
        pooled = torch.mean(torch.cat([low, multi], dim=1), dim=(2, 3), keepdim=True)
        shared = self.omega1(pooled)
        low_attended = self.omega2(shared) * low + low
        multi_attended = self.omega3(shared) * multi + multi
        return torch.cat([low_attended, multi_attended], dim=1)

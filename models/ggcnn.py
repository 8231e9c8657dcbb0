"""GG-CNN and GG-CNN2 (Morrison et al.): small fully convolutional grasp-map networks.

Both output one ``N×4×H×W`` tensor (quality, cos 2θ, sin 2θ, width — the layout of
`semgrasp.models.grconvnet`) for an ``N×input_channels×H×W`` input (depth only in the papers).

* GG-CNN: conv 9×9/32 stride 3, 5×5/16 stride 2, 3×3/8 stride 2; transposed 3×3/8 stride 2,
  5×5/16 stride 2, 9×9/32 stride 3; ReLU and no batch norm; four 2×2 heads. Sides are padded
  to a multiple of 12 and the maps cropped back.
* GG-CNN2: two 11×11 / 5×5 convs (16), max-pool, two 5×5 convs (16), max-pool, two dilated
  5×5 convs (32, dilation 2 and 4), then twice bilinear ×2 upsampling + 3×3 conv (16); 1×1
  heads. Sides are padded to a multiple of 4.
"""

from __future__ import annotations

import torch
from torch import nn

from semgrasp.models.grconvnet import GraspHeads, pad_to_multiple


class GGCNN(nn.Module):
    def __init__(self, input_channels: int = 1, filters: tuple[int, ...] = (32, 16, 8)) -> None:
        super().__init__()
        f1, f2, f3 = (int(f) for f in filters)
        self.input_channels = int(input_channels)
        relu = nn.ReLU(inplace=True)
        self.encoder = nn.Sequential(
            nn.Conv2d(self.input_channels, f1, 9, 3, padding=3),
            relu,
            nn.Conv2d(f1, f2, 5, 2, padding=2),
            relu,
            nn.Conv2d(f2, f3, 3, 2, padding=1),
            relu,
        )
        # sizes: H/12 → H/6 → H/3 → H + 1; the 2×2 heads give H
        self.decoder = nn.Sequential(
            nn.ConvTranspose2d(f3, f3, 3, 2, padding=1, output_padding=1),
            relu,
            nn.ConvTranspose2d(f3, f2, 5, 2, padding=2, output_padding=1),
            relu,
            nn.ConvTranspose2d(f2, f1, 9, 3, padding=3, output_padding=1),
            relu,
        )
        self.heads = GraspHeads(f1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x, (height, width) = pad_to_multiple(x, 12)
        return self.heads(self.decoder(self.encoder(x)))[..., :height, :width]


class GGCNN2(nn.Module):
    def __init__(
        self,
        input_channels: int = 1,
        filters: tuple[int, ...] = (16, 16, 32, 16),
        dilations: tuple[int, int] = (2, 4),
    ) -> None:
        super().__init__()
        f1, f2, f3, f4 = (int(f) for f in filters)
        self.input_channels = int(input_channels)
        relu = nn.ReLU(inplace=True)
        self.body = nn.Sequential(
            nn.Conv2d(self.input_channels, f1, 11, padding=5),
            relu,
            nn.Conv2d(f1, f1, 5, padding=2),
            relu,
            nn.MaxPool2d(2),
            nn.Conv2d(f1, f2, 5, padding=2),
            relu,
            nn.Conv2d(f2, f2, 5, padding=2),
            relu,
            nn.MaxPool2d(2),
            nn.Conv2d(f2, f3, 5, padding=2 * dilations[0], dilation=dilations[0]),
            relu,
            nn.Conv2d(f3, f3, 5, padding=2 * dilations[1], dilation=dilations[1]),
            relu,
            nn.Upsample(scale_factor=2, mode="bilinear", align_corners=True),
            nn.Conv2d(f3, f4, 3, padding=1),
            relu,
            nn.Upsample(scale_factor=2, mode="bilinear", align_corners=True),
            nn.Conv2d(f4, f4, 3, padding=1),
            relu,
        )
        self.heads = GraspHeads(f4, kernel=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x, (height, width) = pad_to_multiple(x, 4)
        return self.heads(self.body(x))[..., :height, :width]

"""GR-ConvNet (Kumra et al.): a generative residual network predicting dense grasp maps.

Encoder → bottleneck → decoder → heads, as in the paper (anchors in
``../shared/notes/anchors.md``), with channel size ``C``:

* encoder: conv 9×9 stride 1 (C) → conv 4×4 stride 2 (2C) → conv 4×4 stride 2 (4C), each
  followed by batch norm and ReLU;
* bottleneck: 5 residual blocks at 4C (conv 3×3 – BN – ReLU – conv 3×3 – BN, plus the input;
  no ReLU after the sum);
* decoder: transposed convs 4C → 2C and 2C → C (4×4, stride 2) with BN and ReLU, then C → C
  (9×9, stride 1);
* heads: optional dropout, then one 2×2 conv per map.

The output is one ``N×4×H×W`` tensor whose channels are, in order, quality (0–1 target), cos 2θ,
sin 2θ and width (``opening / width_scale``, see `semgrasp.grasps.grasp_maps`) — the layout
`semgrasp.grasps.grasp_maps.decode_grasps` reads. Input is ``N×input_channels×H×W``; a side
that is not a multiple of 4 is padded (replicated border) and the maps cropped back, so any
size works.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

GRASP_MAP_CHANNELS = ("quality", "cos", "sin", "width")


def pad_to_multiple(x: torch.Tensor, multiple: int) -> tuple[torch.Tensor, tuple[int, int]]:
    """`x` padded at the bottom / right (replicated border) to sides divisible by `multiple`;
    returns the padded tensor and the original (height, width)."""
    height, width = x.shape[-2:]
    pad_h, pad_w = (-height) % multiple, (-width) % multiple
    if pad_h or pad_w:
        x = F.pad(x, (0, pad_w, 0, pad_h), mode="replicate")
    return x, (height, width)


def _conv_bn(cin: int, cout: int, kernel: int, stride: int, padding: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, kernel, stride, padding), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class ResidualBlock(nn.Module):
    """conv 3×3 – BN – ReLU – conv 3×3 – BN, plus the identity."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1),
            nn.BatchNorm2d(channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(channels, channels, 3, padding=1),
            nn.BatchNorm2d(channels),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class GraspHeads(nn.Module):
    """Four 2×2 convs (quality, cos 2θ, sin 2θ, width) stacked into N×4×H×W, after dropout.

    A 2×2 conv shrinks each side by one, so decoders here produce maps one pixel larger than
    the input and the heads bring them back to the input size.
    """

    def __init__(self, channels: int, dropout: float = 0.0, kernel: int = 2) -> None:
        super().__init__()
        self.dropout = nn.Dropout(dropout) if dropout > 0 else nn.Identity()
        self.heads = nn.ModuleList(nn.Conv2d(channels, 1, kernel) for _ in GRASP_MAP_CHANNELS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.dropout(x)
        return torch.cat([head(x) for head in self.heads], dim=1)


class GRConvNet(nn.Module):
    """GR-ConvNet with `input_channels` inputs, channel size `channel_size`, head `dropout`."""

    def __init__(self, input_channels: int = 4, channel_size: int = 32, dropout: float = 0.0):
        super().__init__()
        c = int(channel_size)
        self.input_channels = int(input_channels)
        self.encoder = nn.Sequential(
            _conv_bn(self.input_channels, c, 9, 1, 4),
            _conv_bn(c, 2 * c, 4, 2, 1),
            _conv_bn(2 * c, 4 * c, 4, 2, 1),
        )
        self.bottleneck = nn.Sequential(*(ResidualBlock(4 * c) for _ in range(5)))
        # sizes: H/4 → H/2 + 1 → H + 1 → H + 1; the 2×2 heads give H
        self.decoder = nn.Sequential(
            nn.ConvTranspose2d(4 * c, 2 * c, 4, 2, padding=1, output_padding=1),
            nn.BatchNorm2d(2 * c),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(2 * c, c, 4, 2, padding=2, output_padding=1),
            nn.BatchNorm2d(c),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(c, c, 9, 1, padding=4),
        )
        self.heads = GraspHeads(c, dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x, (height, width) = pad_to_multiple(x, 4)
        maps = self.heads(self.decoder(self.bottleneck(self.encoder(x))))
        return maps[..., :height, :width]

"""REM: a one-stage fully convolutional grasp detector with a rotation ensemble module.

After the third seed (Park & Chun's rotation ensemble module, its Fig. 2.2); the choices where
its text is silent are listed in docs/rem.md. Layout:

* **backbone**: torchvision's ResNet-18 or -34 (random init), its first conv taking
  `input_channels`, cut after the stage that reaches `stride` (4: ``layer1``, 8: ``layer2``,
  16: ``layer3``, 32: ``layer4``);
* **intermediate head** (1×1 conv): per cell and anchor ``{txm, tym, twm, thm, tzm, θm, …}``
  in the layout of `semgrasp.grasps.grasp_anchors` (θm: angle-class logits and residuals);
* **rotation convolutions** (`RotationConv`): one kernel applied at the orientation of each
  of the K angle classes;
* **ensemble**: their K outputs (a quarter of the feature width each) summed with per-cell
  weights ``w_k = mean over anchors of σ(tzm) · softmax(θm)_k`` (the intermediate grasp
  probability times its angle-class probability), back to the feature width by a 1×1 conv,
  batch norm and ReLU;
* **decompression**: the intermediate output back to the feature width (1×1 conv, BN, ReLU),
  added with the ensemble to the features, then a 3×3 conv block and the final 1×1 head.

The output is one tensor ``N × 2 × A × channels × G × G``: index 0 the final prediction (what
is decoded), 1 the intermediate one (also supervised). ``ensemble=False`` (the ablation) drops
the rotation convolutions and their ensemble, keeping the intermediate head and decompression.
The multi-task variant adds ``num_classes`` object-class logits to every anchor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from semgrasp.grasps.grasp_anchors import AnchorGrid
from semgrasp.models.grconvnet import pad_to_multiple

_STAGES = {4: "layer1", 8: "layer2", 16: "layer3", 32: "layer4"}
_WIDTHS = {"layer1": 64, "layer2": 128, "layer3": 256, "layer4": 512}
ROTATION_REDUCTION = 4  # the rotation convolutions output channels / 4 (K copies are costly)
GRASP_PRIOR = 0.01  # the grasp probability the heads start from (as RetinaNet's focal loss)


def rotate_kernels(weight: torch.Tensor, angle: float) -> torch.Tensor:
    """`weight` (…×k×k) rotated by `angle` radians counter-clockwise on the screen (rows
    down, as images), then symmetrised under a half turn.

    The angle is split into quarter turns (exact, `torch.rot90`) and a remainder in
    [0, π/2) (bilinear resampling about the kernel centre, zero outside). The half-turn
    symmetrisation ``(V + rot180 V) / 2`` makes a kernel and its half turn equal — a
    parallel-jaw grasp is symmetric so, and it makes rotations by quarter turns compose
    exactly: ``rotate_kernels(w, a + π/2) == rot90(rotate_kernels(w, a))``.
    """
    quarters = math.floor(angle / (math.pi / 2) + 1e-9)
    rest = angle - quarters * math.pi / 2
    rotated = weight
    if abs(rest) > 1e-9:
        size = weight.shape[-1]
        flat = weight.reshape(-1, 1, size, size)
        cos, sin = math.cos(rest), math.sin(rest)
        # output (x, y) samples the input at the inverse rotation (x right, y down, both in
        # grid_sample's normalised coordinates, which keep that orientation)
        theta = torch.tensor(
            [[cos, -sin, 0.0], [sin, cos, 0.0]], dtype=weight.dtype, device=weight.device
        )
        grid = F.affine_grid(theta[None].expand(len(flat), 2, 3), list(flat.shape), True)
        rotated = F.grid_sample(flat, grid, align_corners=True).reshape(weight.shape)
    rotated = torch.rot90(rotated, quarters % 4, dims=(-2, -1))
    return (rotated + torch.rot90(rotated, 2, dims=(-2, -1))) / 2


class RotationConv(nn.Module):
    """One k×k conv kernel applied at `orientations` angles ``k·π/K`` (k = 0 … K−1).

    Input N×C×H×W, output N×K×C'×H×W ('same' padding, odd `kernel_size`). Rotating the
    input by a quarter turn counter-clockwise (`torch.rot90` over H, W; K even) rotates every
    output map the same way and shifts the orientations by K/2 (mod K), exactly.
    """

    def __init__(
        self, in_channels: int, out_channels: int, kernel_size: int, orientations: int
    ) -> None:
        super().__init__()
        if kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd, got {kernel_size}")
        self.orientations = int(orientations)
        self.out_channels = int(out_channels)
        self.weight = nn.Parameter(torch.empty(out_channels, in_channels, kernel_size, kernel_size))
        self.bias = nn.Parameter(torch.zeros(out_channels))
        nn.init.kaiming_uniform_(self.weight, a=math.sqrt(5))

    def kernels(self) -> torch.Tensor:
        """(K·C')×C×k×k: the kernel at each orientation, orientation-major."""
        step = math.pi / self.orientations
        return torch.cat([rotate_kernels(self.weight, k * step) for k in range(self.orientations)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        padding = self.weight.shape[-1] // 2
        out = F.conv2d(x, self.kernels(), self.bias.repeat(self.orientations), padding=padding)
        return out.view(x.shape[0], self.orientations, self.out_channels, *out.shape[-2:])


def _conv_bn_relu(cin: int, cout: int, kernel: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, kernel, padding=kernel // 2, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


def resnet_trunk(name: str, input_channels: int, stride: int) -> tuple[nn.Sequential, int]:
    """torchvision ResNet `name` (random init) up to the stage of output `stride`, its first
    conv taking `input_channels`; returns (trunk, output channels)."""
    import torchvision

    if stride not in _STAGES:
        raise ValueError(f"stride must be one of {sorted(_STAGES)}, got {stride}")
    if name not in ("resnet18", "resnet34"):
        raise ValueError(f"backbone must be resnet18 or resnet34, got {name!r}")
    net = getattr(torchvision.models, name)(weights=None)
    net.conv1 = nn.Conv2d(int(input_channels), 64, 7, 2, 3, bias=False)
    last = _STAGES[stride]
    layers = [net.conv1, net.bn1, net.relu, net.maxpool]
    for stage in ("layer1", "layer2", "layer3", "layer4"):
        layers.append(getattr(net, stage))
        if stage == last:
            break
    return nn.Sequential(*layers), _WIDTHS[last]


class RotationEnsembleModule(nn.Module):
    """The intermediate head, rotation convolutions, ensemble, decompression and final head
    (module docstring); features N×C×G×G in, N×2×A×channels×G×G out."""

    def __init__(
        self, channels: int, grid: AnchorGrid, *, ensemble: bool = True, kernel_size: int = 3
    ) -> None:
        super().__init__()
        self.grid = grid
        outputs = grid.anchors * grid.channels
        self.intermediate = nn.Conv2d(channels, outputs, 1)
        self.ensemble = bool(ensemble)
        if self.ensemble:
            width = max(channels // ROTATION_REDUCTION, 1)
            self.rotation = RotationConv(channels, width, kernel_size, grid.orientations)
            self.ensemble_norm = _conv_bn_relu(width, channels, 1)
        self.decompress = _conv_bn_relu(outputs, channels, 1)
        self.fuse = _conv_bn_relu(channels, channels, 3)
        self.final = nn.Conv2d(channels, outputs, 1)
        for head in (self.intermediate, self.final):  # RetinaNet's prior: σ(tz) = 0.01 at start
            bias = head.bias.detach().view(grid.anchors, grid.channels)
            bias[:, 4] = -math.log((1 - GRASP_PRIOR) / GRASP_PRIOR)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        n, _, h, w = features.shape
        a, c, k = self.grid.anchors, self.grid.channels, self.grid.orientations
        middle = self.intermediate(features)
        parts = middle.view(n, a, c, h, w)
        fused = features + self.decompress(middle)
        if self.ensemble:
            angle = torch.softmax(parts[:, :, 5 : 5 + k], dim=2)  # N×A×K×G×G
            grasp = torch.sigmoid(parts[:, :, 4:5])  # N×A×1×G×G
            weights = (grasp * angle).mean(dim=1)  # N×K×G×G
            rotated = self.rotation(features)  # N×K×C×G×G
            fused = fused + self.ensemble_norm((weights.unsqueeze(2) * rotated).sum(dim=1))
        final = self.final(self.fuse(fused)).view(n, a, c, h, w)
        return torch.stack([final, parts], dim=1)


class REM(nn.Module):
    """The REM grasp detector (module docstring). `anchor_sizes`: (opening, jaw) pairs in
    view pixels; `orientations`: K angle classes; `num_classes`: object classes per grasp
    (0: single task)."""

    def __init__(
        self,
        input_channels: int = 4,
        *,
        anchor_sizes: Sequence[Sequence[float]],
        backbone: str = "resnet18",
        stride: int = 8,
        orientations: int = 6,
        num_classes: int = 0,
        ensemble: bool = True,
        rotation_kernel: int = 3,
    ) -> None:
        super().__init__()
        self.anchor_grid = AnchorGrid(
            stride=int(stride),
            sizes=tuple((float(a), float(b)) for a, b in anchor_sizes),
            orientations=int(orientations),
            num_classes=int(num_classes),
        )
        # the output kind (`semgrasp.grasps.codecs`): grasps on an anchor grid, with classes
        self.grasp_output = "class_anchors" if num_classes else "anchors"
        self.input_channels = int(input_channels)
        self.backbone, channels = resnet_trunk(backbone, self.input_channels, int(stride))
        self.rem = RotationEnsembleModule(
            channels, self.anchor_grid, ensemble=ensemble, kernel_size=int(rotation_kernel)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x, _ = pad_to_multiple(x, self.anchor_grid.stride)
        return self.rem(self.backbone(x))

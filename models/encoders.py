"""Backbones as encoders that return (low-level, high-level) features.

Every encoder maps an N×3×H×W image to two feature maps: `low` at stride 4 (the decoder's
detail input) and `high` at the output stride (8 or 16, through dilation instead of striding).
`low_channels` and `high_channels` give their widths. Weights start random: no downloads.
`weights` names a local state-dict file of the matching torchvision / timm model, loaded with
``torch.load(weights_only=True)``; the classifier's keys are ignored.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import torch
from torch import nn

from semgrasp.core.errors import DataError

OUTPUT_STRIDES = (8, 16)


def load_backbone_state(
    module: nn.Module, path: str | os.PathLike[str], ignore_prefixes: tuple[str, ...]
) -> None:
    """Load a state dict file into `module`; every key except the classifier's must match."""
    from semgrasp.models.checkpoint import load_weights_only

    path = Path(path)
    state = load_weights_only(path, what="backbone state dict")
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise DataError(path, None, "expected a state dict (a mapping of names to tensors)")
    state = {k: v for k, v in state.items() if not k.startswith(ignore_prefixes)}
    result = module.load_state_dict(state, strict=False)
    missing = [k for k in result.missing_keys if not k.startswith(ignore_prefixes)]
    if missing or result.unexpected_keys:
        raise DataError(
            path,
            "state_dict",
            f"does not fit the backbone: {len(missing)} missing keys (e.g. {missing[:3]}), "
            f"{len(result.unexpected_keys)} unexpected (e.g. {result.unexpected_keys[:3]})",
        )


def _check_output_stride(output_stride: int) -> None:
    if output_stride not in OUTPUT_STRIDES:
        raise ValueError(f"output_stride must be one of {OUTPUT_STRIDES}, got {output_stride}")


def _dilate(block: nn.Module, dilation: int, remove_stride: bool) -> None:
    """Turn a block's 3×3 convolutions atrous (and its stride-2 ones stride 1)."""
    for conv in block.modules():
        if isinstance(conv, nn.Conv2d) and conv.kernel_size == (3, 3):
            if remove_stride and conv.stride == (2, 2):
                conv.stride = (1, 1)
            conv.dilation = (dilation, dilation)
            conv.padding = (dilation, dilation)


class MobileNetV2Encoder(nn.Module):
    """torchvision MobileNetV2: low = features[0:4] (24 ch, stride 4), high = features[4:-1].

    The high-level map has 320 channels (at width_mult 1).

    The last 1×1 conv to 1280 channels is dropped, as in DeepLabV3+ implementations. Blocks
    past the output stride have their stride removed and their depthwise convs dilated.
    """

    def __init__(
        self,
        output_stride: int = 16,
        width_mult: float = 1.0,
        weights: str | os.PathLike[str] | None = None,
    ) -> None:
        super().__init__()
        import torchvision

        _check_output_stride(output_stride)
        network = torchvision.models.mobilenet_v2(weights=None, width_mult=width_mult)
        if weights is not None:
            load_backbone_state(network, weights, ("classifier.",))
        features = network.features
        stride, dilation = 1, 1
        for block in features[:-1]:
            block_stride = _block_stride(block)
            if block_stride == 2 and stride >= output_stride:
                dilation *= 2
                _dilate(block, dilation // 2, remove_stride=True)
                continue
            stride *= block_stride
            if dilation > 1:
                _dilate(block, dilation, remove_stride=False)
        self.low = features[:4]
        self.high = features[4:-1]
        self.low_channels = _last_out_channels(self.low)
        self.high_channels = _last_out_channels(self.high)

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        low = self.low(image)
        return low, self.high(low)


def _block_stride(block: nn.Module) -> int:
    return max((m.stride[0] for m in block.modules() if isinstance(m, nn.Conv2d)), default=1)


def _last_out_channels(module: nn.Module) -> int:
    convs = [m for m in module.modules() if isinstance(m, nn.Conv2d)]
    return convs[-1].out_channels


class ResNet50Encoder(nn.Module):
    """torchvision ResNet-50: low = layer1 (256 ch, stride 4), high = layer4 (2048 ch)."""

    def __init__(
        self, output_stride: int = 16, weights: str | os.PathLike[str] | None = None
    ) -> None:
        super().__init__()
        import torchvision

        _check_output_stride(output_stride)
        dilate = [False, output_stride == 8, True]
        network = torchvision.models.resnet50(weights=None, replace_stride_with_dilation=dilate)
        if weights is not None:
            load_backbone_state(network, weights, ("fc.",))
        self.stem = nn.Sequential(
            network.conv1, network.bn1, network.relu, network.maxpool, network.layer1
        )
        self.body = nn.Sequential(network.layer2, network.layer3, network.layer4)
        self.low_channels = 256
        self.high_channels = 2048

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        low = self.stem(image)
        return low, self.body(low)


class Xception65Encoder(nn.Module):
    """timm aligned Xception-65: low = the stride-4 block (256 ch), high = the last (2048 ch)."""

    def __init__(
        self, output_stride: int = 16, weights: str | os.PathLike[str] | None = None
    ) -> None:
        super().__init__()
        import timm

        _check_output_stride(output_stride)
        self.features = timm.create_model(
            "xception65",
            pretrained=False,
            features_only=True,
            output_stride=output_stride,
            out_indices=(1, 4),
        )
        if weights is not None:
            # timm's feature wrapper flattens the top-level names ("blocks.3" → "blocks_3"):
            # load into the plain model first (which checks the file), then copy across.
            network = timm.create_model("xception65", pretrained=False)
            load_backbone_state(network, weights, ("head.", "fc."))
            plain = network.state_dict()
            self.features.load_state_dict(
                {key: plain[key.replace("_", ".", 1)] for key in self.features.state_dict()}
            )
        self.low_channels, self.high_channels = self.features.feature_info.channels()

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        low, high = self.features(image)
        return low, high


ENCODERS: dict[str, Callable[..., nn.Module]] = {
    "mobilenet_v2": MobileNetV2Encoder,
    "resnet50": ResNet50Encoder,
    "xception65": Xception65Encoder,
}


def build_encoder(name: str, **options) -> nn.Module:
    """Build a registered encoder by name (``mobilenet_v2``, ``resnet50``, ``xception65``)."""
    if name not in ENCODERS:
        raise ValueError(f"unknown backbone {name!r}; known: {', '.join(ENCODERS)}")
    return ENCODERS[name](**options)

"""CBAM (equations 3-5) against values computed by hand on tiny tensors."""

from __future__ import annotations

import math

import pytest
import torch

from semgrasp.models.cbam import CBAM, ChannelAttention, SpatialAttention, clamped_hidden


def sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


def test_hidden_size_is_clamped_for_narrow_maps():
    assert clamped_hidden(24, 16) == 8  # MobileNetV2's low-level map: 24 // 16 would be 1
    assert clamped_hidden(320, 16) == 20
    assert clamped_hidden(4, 16) == 4  # never wider than the input
    assert ChannelAttention(24).mlp[0].out_channels == 8


def identity_channel_attention(channels: int) -> ChannelAttention:
    attention = ChannelAttention(channels, reduction=1)
    with torch.no_grad():
        attention.mlp[0].weight.copy_(torch.eye(channels).view(channels, channels, 1, 1))
        attention.mlp[2].weight.copy_(torch.eye(channels).view(channels, channels, 1, 1))
    return attention  # MLP(x) = ReLU(x)


def test_channel_attention_equation_4():
    # Channel 0 holds 1 and 3 (avg 2, max 3); channel 1 holds -1 and -3 (avg -2, max -1).
    features = torch.tensor([[[[1.0, 3.0]], [[-1.0, -3.0]]]])
    weights = identity_channel_attention(2)(features)
    assert weights.shape == (1, 2, 1, 1)
    assert weights[0, 0, 0, 0].item() == pytest.approx(sigmoid(2 + 3))
    assert weights[0, 1, 0, 0].item() == pytest.approx(sigmoid(0 + 0))  # ReLU kills both


def test_spatial_attention_equation_5():
    attention = SpatialAttention(kernel_size=7)
    with torch.no_grad():
        attention.conv.weight.zero_()
        attention.conv.weight[0, 0, 3, 3] = 1.0  # centre tap on the channel average
        attention.conv.weight[0, 1, 3, 3] = 2.0  # centre tap on the channel maximum
    features = torch.tensor([[[[1.0, -2.0]], [[3.0, 0.0]]]])  # 2 channels, 1×2 pixels
    weights = attention(features)
    assert weights.shape == (1, 1, 1, 2)
    assert weights[0, 0, 0, 0].item() == pytest.approx(sigmoid(2.0 + 2 * 3.0))
    assert weights[0, 0, 0, 1].item() == pytest.approx(sigmoid(-1.0 + 2 * 0.0))


def test_cbam_applies_channel_then_spatial_equation_3():
    cbam = CBAM(2, reduction=1)
    cbam.channel = identity_channel_attention(2)
    with torch.no_grad():
        cbam.spatial.conv.weight.zero_()
        cbam.spatial.conv.weight[0, 1, 3, 3] = 1.0  # M_s = σ(max over channels of F1)
    features = torch.tensor([[[[1.0, 3.0]], [[-1.0, -3.0]]]])
    out = cbam(features)
    c0, c1 = sigmoid(5), sigmoid(0)
    f1 = [[1.0 * c0, 3.0 * c0], [-1.0 * c1, -3.0 * c1]]
    for pixel in range(2):
        spatial = sigmoid(max(f1[0][pixel], f1[1][pixel]))
        for channel in range(2):
            assert out[0, channel, 0, pixel].item() == pytest.approx(
                f1[channel][pixel] * spatial, rel=1e-6
            )


def test_cbam_keeps_shape():
    cbam = CBAM(24)
    x = torch.randn(2, 24, 5, 7)
    assert cbam(x).shape == x.shape

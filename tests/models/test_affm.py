"""AFFM (equations 6-8) against values computed by hand on tiny tensors."""

from __future__ import annotations

import math

import pytest
import torch

from semgrasp.models.affm import AFFM


def sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


def test_affm_equations_6_to_8():
    affm = AFFM(low_channels=1, multi_channels=2, reduction=16)
    assert affm.omega1[0].out_channels == 3  # hidden clamped to min(B + C, 8)
    low = torch.tensor([[[[1.0, 3.0]]]])  # B = 1: GAP 2
    multi = torch.tensor([[[[2.0, 2.0]], [[-4.0, 0.0]]]])  # C = 2: GAP 2 and -2
    with torch.no_grad():
        for module in (affm.omega1[0], affm.omega2[0], affm.omega3[0]):
            module.weight.zero_()
            module.bias.zero_()
        # ω1: hidden 0 reads GAP(low), hidden 1 reads GAP(multi channel 1), hidden 2 nothing.
        affm.omega1[0].weight[0, 0] = 1.0
        affm.omega1[0].weight[1, 2] = 1.0
        # ω2: the low channel's weight from hidden 0; ω3: multi channels from hidden 1 and 2.
        affm.omega2[0].weight[0, 0] = 1.0
        affm.omega3[0].weight[0, 1] = 1.0
        affm.omega3[0].bias[1] = 1.0
    hidden = [sigmoid(2.0), sigmoid(-2.0), sigmoid(0.0)]
    w_low = sigmoid(hidden[0])
    w_multi = [sigmoid(hidden[1]), sigmoid(1.0)]
    out = affm(low, multi)
    assert out.shape == (1, 3, 1, 2)  # F_fusion = F_ca_low ⊙ F_ca_multi: low channels first
    for pixel in range(2):
        assert out[0, 0, 0, pixel].item() == pytest.approx(
            w_low * low[0, 0, 0, pixel].item() + low[0, 0, 0, pixel].item()
        )
        for channel in range(2):
            value = multi[0, channel, 0, pixel].item()
            assert out[0, 1 + channel, 0, pixel].item() == pytest.approx(
                w_multi[channel] * value + value
            )


def test_affm_with_zero_attention_halves_to_residual():
    # All-zero weights: every ω gives σ(0) = 0.5, so each input comes out as 1.5 × itself.
    affm = AFFM(3, 5)
    with torch.no_grad():
        for parameter in affm.parameters():
            parameter.zero_()
    low, multi = torch.randn(2, 3, 4, 4), torch.randn(2, 5, 4, 4)
    out = affm(low, multi)
    torch.testing.assert_close(out, torch.cat([1.5 * low, 1.5 * multi], dim=1))

import math

import pytest
import torch

from semgrasp.models import build_model, model_info
from semgrasp.models.rem import RotationConv, rotate_kernels

SIZES = [[20, 10], [40, 15], [60, 20]]


@pytest.mark.parametrize(("name", "classes"), [("rem", None), ("rem_multitask", 15)])
def test_parameters_and_output_layout_match_the_registry(name, classes):
    model = build_model(name, num_classes=classes, anchor_sizes=SIZES).eval()
    info = model_info(name)
    assert sum(p.numel() for p in model.parameters()) == info.reference["params"]
    assert info.task == "grasp"
    assert info.grasp_output == ("class_anchors" if classes else "anchors")
    with torch.no_grad():
        out = model(torch.randn(1, 4, 61, 75))  # padded to multiples of the stride
    assert out.shape == (1, 2, 3, model.anchor_grid.channels, 8, 10)
    assert model.anchor_grid.channels == 5 + 2 * 6 + (classes or 0)


def test_ensemble_false_drops_the_rotation_convolutions_and_auto_sizes_are_refused():
    model = build_model("rem", anchor_sizes=SIZES, ensemble=False)
    assert not hasattr(model.rem, "rotation")
    with pytest.raises(ValueError, match="auto"):
        build_model("rem")
    with pytest.raises(ValueError, match="num_classes"):
        build_model("rem_multitask", anchor_sizes=SIZES)


@pytest.mark.parametrize("orientations", [2, 4, 6])
def test_a_quarter_turn_of_the_input_shifts_the_orientations_by_half(orientations):
    """rot90(x) through the rotation conv equals rot90 of the output, orientations shifted by
    K/2 (a quarter turn = K/2 classes of π/K), to float precision."""
    torch.manual_seed(0)
    conv = RotationConv(3, 5, 5, orientations).double()
    x = torch.randn(2, 3, 17, 17, dtype=torch.float64)
    out = conv(x)
    turned = conv(torch.rot90(x, 1, dims=(-2, -1)))
    half = orientations // 2
    for k in range(orientations):
        expected = torch.rot90(out[:, (k - half) % orientations], 1, dims=(-2, -1))
        torch.testing.assert_close(turned[:, k], expected, atol=1e-10, rtol=0)


def test_kernels_rotate_counter_clockwise_on_screen():
    kernel = torch.zeros(1, 1, 5, 5, dtype=torch.float64)
    kernel[..., 2, 4] = 1.0  # right of the centre (rows down)
    quarter = rotate_kernels(kernel, math.pi / 2)
    assert quarter[0, 0, 0, 2] == 0.5 and quarter[0, 0, 4, 2] == 0.5  # up, and its half turn
    # the resampled eighth turn puts the weight up and to the right (and its half turn)
    eighth = rotate_kernels(kernel, math.pi / 4)[0, 0]
    assert eighth[1, 3] > 0.2 and eighth[3, 1] > 0.2
    assert eighth[3, 3] == 0 and eighth[1, 1] == 0
    # resampling by a whisker under a quarter turn is close to the exact quarter turn
    almost = rotate_kernels(kernel, math.pi / 2 - 1e-7)
    torch.testing.assert_close(almost, quarter, atol=1e-5, rtol=0)

"""DeepLabV3+ (baseline and improved): shapes, ablation switches, parameter counts, registry."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from semgrasp.core.errors import DataError
from semgrasp.models import build_model, list_models, model_info
from semgrasp.models.affm import AFFM
from semgrasp.models.cbam import CBAM


def count(model: torch.nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


@pytest.mark.parametrize("output_stride", [8, 16])
@pytest.mark.parametrize(
    ("name", "options"),
    [
        ("improved_deeplabv3plus", {}),
        ("deeplabv3plus", {"backbone": "mobilenet_v2"}),
        ("deeplabv3plus", {"backbone": "resnet50"}),
        ("deeplabv3plus", {"backbone": "xception65"}),
    ],
)
def test_output_shape_for_every_model_and_stride(name, options, output_stride):
    model = build_model(name, num_classes=3, output_stride=output_stride, **options).eval()
    low, high = model.encoder(torch.zeros(1, 3, 64, 64))
    assert low.shape[-2:] == (16, 16)  # the low-level feature is at stride 4
    assert high.shape[-2:] == (64 // output_stride,) * 2
    with torch.no_grad():
        logits = model(torch.zeros(1, 3, 64, 48))
    assert logits.shape == (1, 3, 64, 48)


def test_sizes_not_divisible_by_the_stride_still_come_back_full_size():
    model = build_model("improved_deeplabv3plus", num_classes=2, width_mult=0.5).eval()
    with torch.no_grad():
        assert model(torch.zeros(2, 3, 50, 70)).shape == (2, 2, 50, 70)


def test_improved_model_has_cbam_on_both_features_and_affm():
    model = build_model("improved_deeplabv3plus", num_classes=21)
    decoder = model.decoder
    assert isinstance(decoder.cbam_low, CBAM) and isinstance(decoder.cbam_high, CBAM)
    assert decoder.cbam_low.channel.mlp[0].in_channels == 24
    assert decoder.cbam_high.channel.mlp[0].in_channels == 320
    assert isinstance(decoder.affm, AFFM)


def test_ablation_switches_remove_exactly_the_modules():
    full = build_model("improved_deeplabv3plus", num_classes=21)
    bare = build_model(
        "improved_deeplabv3plus", num_classes=21, cbam_low=False, cbam_high=False, affm=False
    )
    baseline = build_model("deeplabv3plus", num_classes=21, backbone="mobilenet_v2")
    assert count(bare) == count(baseline)
    extra = count(full.decoder.cbam_low) + count(full.decoder.cbam_high) + count(full.decoder.affm)
    assert count(full) == count(bare) + extra
    no_affm = build_model("improved_deeplabv3plus", num_classes=21, affm=False)
    assert no_affm.decoder.affm is None and count(no_affm) == count(full) - count(full.decoder.affm)


def test_parameter_counts_at_21_classes_output_stride_16():
    improved = count(build_model("improved_deeplabv3plus", num_classes=21))
    xception = count(build_model("deeplabv3plus", num_classes=21))
    # Recorded from built models (docs/segmentation.md); the paper's family sizes are about
    # 5.8 M (MobileNetV2) and 54.7 M (Xception-65).
    assert improved == 5_841_308
    assert xception == 54_711_461
    assert model_info("improved_deeplabv3plus").reference["params"] == improved
    assert model_info("deeplabv3plus").reference["params"] == xception


def test_registry_lists_and_describes_models():
    assert {"deeplabv3plus", "improved_deeplabv3plus"} <= set(list_models())
    assert list_models(task="segmentation") == sorted(list_models(task="segmentation"))
    info = model_info("improved_deeplabv3plus")
    assert info.task == "segmentation"
    assert info.input["channels"] == 3 and info.input["reference_size"] == (512, 512)
    assert info.reference["gflops"] > 0
    with pytest.raises(KeyError, match="unknown model"):
        model_info("nope")
    with pytest.raises(ValueError, match="output_stride"):
        build_model("deeplabv3plus", num_classes=2, backbone="mobilenet_v2", output_stride=32)
    with pytest.raises(ValueError, match="unknown backbone"):
        build_model("deeplabv3plus", num_classes=2, backbone="vgg")


def test_backbone_weights_load_from_a_torchvision_state_dict(tmp_path):
    import torchvision

    source = torchvision.models.mobilenet_v2(weights=None)
    path = tmp_path / "mobilenet_v2.pth"
    torch.save(source.state_dict(), path)
    model = build_model("improved_deeplabv3plus", num_classes=2, backbone_weights=str(path))
    torch.testing.assert_close(model.encoder.low[0][0].weight, source.features[0][0].weight)
    torch.testing.assert_close(
        model.encoder.high[-1].conv[0][0].weight, source.features[17].conv[0][0].weight
    )


def test_bad_backbone_weights_are_data_errors(tmp_path):
    with pytest.raises(DataError, match="not found"):
        build_model("improved_deeplabv3plus", num_classes=2, backbone_weights=tmp_path / "x.pth")
    wrong = tmp_path / "wrong.pth"
    torch.save({"conv.weight": torch.zeros(1)}, wrong)
    with pytest.raises(DataError, match="does not fit"):
        build_model("improved_deeplabv3plus", num_classes=2, backbone_weights=wrong)
    pickle = tmp_path / "pickle.pth"
    torch.save({"state": Path("x")}, pickle)  # an arbitrary class: weights_only refuses it
    with pytest.raises(DataError, match="weights-only"):
        build_model("improved_deeplabv3plus", num_classes=2, backbone_weights=pickle)


@pytest.mark.slow
def test_xception_backbone_weights_load_from_a_timm_state_dict(tmp_path):
    import timm

    source = timm.create_model("xception65", pretrained=False)
    path = tmp_path / "xception65.pth"
    torch.save(source.state_dict(), path)
    model = build_model("deeplabv3plus", num_classes=2, backbone_weights=str(path))
    torch.testing.assert_close(
        model.encoder.features.stem_0.conv.weight, source.stem[0].conv.weight
    )

import pytest
import torch

from semgrasp.models import build_model, list_models, model_info


@pytest.mark.parametrize(
    ("name", "options", "params"),
    [
        ("grconvnet", {"input_channels": 4, "channel_size": 32}, 1_900_900),
        ("ggcnn", {}, 62_420),
        ("ggcnn2", {}, 66_676),
    ],
)
def test_parameter_counts_match_the_registry(name, options, params):
    model = build_model(name, **options)
    assert sum(p.numel() for p in model.parameters()) == params
    assert model_info(name).reference["params"] == params
    assert model_info(name).task == "grasp"


@pytest.mark.parametrize("name", ["grconvnet", "ggcnn", "ggcnn2"])
@pytest.mark.parametrize("size", [(64, 64), (61, 75)])
def test_maps_have_the_input_size_for_any_size(name, size):
    options = {"input_channels": 5, "channel_size": 8} if name == "grconvnet" else {}
    model = build_model(name, **options).eval()
    channels = options.get("input_channels", 1)
    with torch.no_grad():
        out = model(torch.randn(2, channels, *size))
    assert out.shape == (2, 4, *size)


def test_grasp_models_are_listed_and_refuse_classes():
    assert {"grconvnet", "ggcnn", "ggcnn2"} <= set(list_models(task="grasp"))
    assert "grconvnet" not in list_models(task="segmentation")
    with pytest.raises(ValueError, match="num_classes"):
        build_model("grconvnet", num_classes=3)


def test_dropout_and_channel_size_are_options():
    model = build_model("grconvnet", input_channels=1, channel_size=8, dropout=0.5)
    assert isinstance(model.heads.dropout, torch.nn.Dropout)
    assert model.encoder[0][0].in_channels == 1 and model.encoder[0][0].out_channels == 8

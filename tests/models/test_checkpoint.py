"""Checkpoints: atomic save, weights-only load, rebuilding the model they name."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from semgrasp.core.errors import DataError
from semgrasp.models import build_model
from semgrasp.models.checkpoint import (
    content_checksum,
    load_checkpoint,
    load_weights,
    model_from_checkpoint,
    save_checkpoint,
)

OPTIONS = {"width_mult": 0.5, "decoder_channels": 16, "low_project_channels": 8}


def test_round_trip_rebuilds_the_model(tmp_path):
    model = build_model("improved_deeplabv3plus", num_classes=3, **OPTIONS).eval()
    path = save_checkpoint(
        tmp_path / "ckpt" / "last.pt",
        task="segmentation",
        builder="improved_deeplabv3plus",
        model_options=OPTIONS,
        classes=["_background_", "cup", "box"],
        config={"train": {"seed": 0}},
        state_dict=model.state_dict(),
        metrics={"miou": 0.5},
        epoch=3,
        step=12,
    )
    assert sorted(p.name for p in path.parent.iterdir()) == ["last.pt"]  # no temporaries left
    rebuilt, checkpoint = model_from_checkpoint(path)
    assert checkpoint["epoch"] == 3 and checkpoint["metrics"] == {"miou": 0.5}
    x = torch.randn(1, 3, 32, 32)
    with torch.no_grad():
        torch.testing.assert_close(rebuilt(x), model(x))


def test_foreign_and_unsafe_files_are_refused(tmp_path):
    with pytest.raises(DataError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(1)}, foreign)
    with pytest.raises(DataError, match="not a semgrasp checkpoint"):
        load_checkpoint(foreign)
    unsafe = tmp_path / "unsafe.pt"
    with open(unsafe, "wb") as handle:
        pickle.dump({"format": "semgrasp.checkpoint", "payload": Path("x")}, handle, protocol=2)
    with pytest.raises(DataError, match="weights-only") as refused:
        load_checkpoint(unsafe)
    # one line, what it held, and never torch's advice to load it with weights_only=False
    message = str(refused.value)
    assert "\n" not in message and "never unpickles code" in message
    assert "Unsupported global" in message and "weights_only=False" not in message
    torn = tmp_path / "torn.pt"
    save_checkpoint(torn, builder="improved_deeplabv3plus", state_dict={})
    torn.write_bytes(torn.read_bytes()[:50])
    with pytest.raises(DataError) as broken:
        load_checkpoint(torn)
    assert "\n" not in str(broken.value)


def test_a_state_dict_of_another_model_is_a_data_error(tmp_path):
    path = save_checkpoint(
        tmp_path / "x.pt",
        builder="improved_deeplabv3plus",
        model_options=OPTIONS,
        classes=["_background_", "cup"],
        state_dict={"nonsense": torch.zeros(1)},
    )
    with pytest.raises(DataError, match="does not fit"):
        model_from_checkpoint(path)


def _segmentation_checkpoint(path, classes=3, **fields):
    model = build_model("improved_deeplabv3plus", num_classes=classes, **OPTIONS)
    names = ["_background_", *(f"c{i}" for i in range(1, classes))]
    return save_checkpoint(
        path,
        task="segmentation",
        builder=fields.pop("builder", "improved_deeplabv3plus"),
        model_options=OPTIONS,
        classes=names,
        state_dict=model.state_dict(),
        **fields,
    )


def _flip_a_bit_in(path, tensor):
    data = bytearray(path.read_bytes())
    offset = data.find(tensor.numpy().tobytes())
    assert offset >= 0
    data[offset + tensor.numel() * tensor.element_size() // 2] ^= 0x04
    path.write_bytes(bytes(data))


def test_a_flipped_bit_in_the_weights_is_a_checksum_mismatch(tmp_path):
    path = _segmentation_checkpoint(tmp_path / "x.pt", metrics={"miou": 0.5})
    checkpoint = load_checkpoint(path)
    assert checkpoint["checksum"] == content_checksum(checkpoint)
    largest = max(checkpoint["state_dict"].values(), key=lambda t: t.numel())
    _flip_a_bit_in(path, largest)
    with pytest.raises(DataError, match=r"x\.pt: checksum mismatch \(the file is corrupt"):
        load_checkpoint(path)


def test_the_checksum_depends_on_the_values_only():
    state = {"b": torch.arange(6.0).reshape(2, 3), "a": torch.zeros(2, dtype=torch.bfloat16)}
    payload = {"builder": "m", "state_dict": state, "optimizer": {"state": {0: {}, 1: {}}}}
    reordered = {"optimizer": payload["optimizer"], "state_dict": dict(reversed(state.items()))}
    reordered["builder"] = "m"
    transposed = {**payload, "state_dict": {**state, "b": state["b"].t().contiguous().t()}}
    assert content_checksum(payload) == content_checksum(reordered) == content_checksum(transposed)
    assert content_checksum({**payload, "checksum": "x"}) == content_checksum(payload)
    changed = {**payload, "state_dict": {**state, "b": state["b"].reshape(3, 2)}}
    assert content_checksum(changed) != content_checksum(payload)
    assert content_checksum({**payload, "builder": "n"}) != content_checksum(payload)


def test_a_checkpoint_written_before_checksums_still_loads(tmp_path):
    path = _segmentation_checkpoint(tmp_path / "x.pt")
    old = torch.load(path, weights_only=True)
    del old["checksum"]
    torch.save(old, path)
    model, checkpoint = model_from_checkpoint(path)
    assert "checksum" not in checkpoint and model.training is False


def test_weights_of_another_class_count_name_the_first_tensor_that_differs(tmp_path):
    path = _segmentation_checkpoint(tmp_path / "x.pt", classes=5)
    model = build_model("improved_deeplabv3plus", num_classes=3, **OPTIONS)
    state = load_checkpoint(path)["state_dict"]
    with pytest.raises(DataError) as error:
        load_weights(model, state, path)
    assert str(error.value) == (
        f"{path}: head.classifier.weight has shape (5, 16, 1, 1) in the file, the model "
        "expects (3, 16, 1, 1): the checkpoint was made for another model or class count"
    )


def test_an_unknown_builder_lists_the_known_ones(tmp_path):
    path = _segmentation_checkpoint(tmp_path / "x.pt", builder="deeplab_v9")
    with pytest.raises(DataError, match=r"unknown model builder 'deeplab_v9' \(known: .*grconvnet"):
        load_checkpoint(path)


def test_another_tasks_checkpoint_is_refused_before_it_is_built(tmp_path):
    model = build_model("grconvnet", input_channels=4, channel_size=4)
    path = save_checkpoint(
        tmp_path / "grasp.pt", task="grasp", builder="grconvnet", state_dict=model.state_dict()
    )
    with pytest.raises(DataError) as error:
        model_from_checkpoint(path, task="segmentation", option="--segmenter")
    assert str(error.value) == (
        f"{path}: a grasp checkpoint (builder grconvnet), --segmenter needs a segmentation "
        "checkpoint"
    )

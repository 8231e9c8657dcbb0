"""Checkpoints: atomic save, weights-only load, rebuilding the model they name."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from semgrasp.checkpoint import load_checkpoint, model_from_checkpoint, save_checkpoint
from semgrasp.errors import DataError
from semgrasp.models import build_model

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
    with pytest.raises(DataError, match="weights-only"):
        load_checkpoint(unsafe)
    torn = tmp_path / "torn.pt"
    save_checkpoint(torn, builder="improved_deeplabv3plus", state_dict={})
    torn.write_bytes(torn.read_bytes()[:50])
    with pytest.raises(DataError):
        load_checkpoint(torn)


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

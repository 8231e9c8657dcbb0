"""Datasets and checkpoints whose class lists differ: the same classes in another order, or
other classes, for the tests that pair models with data by class name."""

from __future__ import annotations

import shutil
import warnings
from collections.abc import Sequence
from pathlib import Path

from semgrasp.core.class_match import ClassOrderNote, match_classes

TINY_SEGMENTER = {"width_mult": 0.5, "decoder_channels": 32, "low_project_channels": 16}


def reordered_voc(source: Path, dest: Path, classes: Sequence[str]) -> Path:
    """A copy of the VOC folder `source` listing its classes as `classes` (the same names in
    another order), its label maps relabeled to match; the same splits."""
    from semgrasp.datasets.voc import VOCReader, VOCWriter

    reader = VOCReader(source)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ClassOrderNote)
        match = match_classes(classes, reader.class_names(), expected_from="a", found_from="b")
    writer = VOCWriter(dest, list(classes))
    writer.prepare()
    parts = [
        (reader.stem(i), writer.write(reader.read(i).relabeled(match))) for i in reader.items()
    ]
    writer.finish(parts)
    shutil.rmtree(dest / "ImageSets")
    shutil.copytree(source / "ImageSets", dest / "ImageSets")
    return dest


def renamed_voc(source: Path, dest: Path, classes: Sequence[str]) -> Path:
    """A copy of the VOC folder `source` whose class_names.txt says `classes` (other names for
    the same ids)."""
    shutil.copytree(source, dest)
    (dest / "class_names.txt").write_text("\n".join(classes) + "\n", encoding="utf-8")
    return dest


def segmentation_checkpoint(path: Path, classes: Sequence[str], size: int = 48) -> Path:
    """An untrained small improved DeepLabV3+ checkpoint for `classes` (seeded weights)."""
    import torch

    from semgrasp.models import build_model
    from semgrasp.models.checkpoint import save_checkpoint

    torch.manual_seed(0)
    model = build_model("improved_deeplabv3plus", num_classes=len(classes), **TINY_SEGMENTER)
    return save_checkpoint(
        path,
        task="segmentation",
        builder="improved_deeplabv3plus",
        model_options=dict(TINY_SEGMENTER),
        classes=list(classes),
        input_size=size,
        state_dict=model.state_dict(),
    )

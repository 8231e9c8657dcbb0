"""Helpers of the command tests."""

from __future__ import annotations

from pathlib import Path


def write_shapes_voc(folder: Path, count: int) -> Path:
    """A VOC folder of `count` generated shapes images (48 px), a quarter of them in val."""
    from semgrasp.datasets.shapes import SHAPE_CLASSES, make_shapes
    from semgrasp.datasets.voc import VOCWriter

    writer = VOCWriter(folder, SHAPE_CLASSES, val_fraction=0.25)
    writer.prepare()
    writer.finish([(s.stem, writer.write(s)) for s in make_shapes(count, 48, seed=4)])
    return folder

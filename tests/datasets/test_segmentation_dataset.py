"""The segmentation torch dataset: transforms, seeding, padding, VOC through the VOC reader."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from semgrasp.core.errors import DataError
from semgrasp.core.preprocessing import letterbox
from semgrasp.datasets.sample import Sample
from semgrasp.datasets.segmentation_dataset import SegmentationDataset, VOCSource
from semgrasp.datasets.shapes import SHAPE_CLASSES, make_shapes


def write_voc(folder, samples, val_fraction=0.25):
    from semgrasp.datasets.voc import VOCWriter

    writer = VOCWriter(folder, SHAPE_CLASSES, val_fraction=val_fraction)
    writer.prepare()
    writer.finish([(s.stem, writer.write(s)) for s in samples])
    return folder


def test_evaluation_items_are_letterboxed_with_ignored_padding():
    image = np.full((20, 40, 3), 200, np.uint8)
    label = np.ones((20, 40), np.uint8)
    dataset = SegmentationDataset([Sample("a", image=image, semantic=label)], size=32, train=False)
    x, y = dataset[0]
    assert x.shape == (3, 32, 32) and x.dtype == torch.float32
    assert y.shape == (32, 32) and y.dtype == torch.int64
    assert (y[:16] == 1).all() and (y[16:] == 255).all()
    assert torch.allclose(x[:, 16:], torch.zeros(1), atol=0.02)  # the mean colour → 0
    _, _, valid = letterbox(image, None, 32)
    assert valid == (16, 32)


def test_training_augmentation_is_seeded_by_seed_epoch_and_index():
    samples = make_shapes(3, 40, seed=0)
    a = SegmentationDataset(samples, size=32, train=True, seed=5)
    b = SegmentationDataset(samples, size=32, train=True, seed=5)
    for index in range(3):
        torch.testing.assert_close(a[index], b[index])
    first = a[1]
    a.set_epoch(1)
    assert not torch.equal(a[1][0], first[0])
    labels = torch.cat([a[i][1].flatten() for i in range(3)])
    assert set(labels.unique().tolist()) <= {0, 1, 2, 255}


def test_missing_or_mismatched_labels_are_data_errors():
    image = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(DataError, match="no label map"):
        SegmentationDataset([Sample("a", image=image)], size=8, train=False)[0]
    bad = Sample("b", image=image, semantic=np.zeros((4, 4), np.uint8))
    with pytest.raises(DataError, match="does not match"):
        SegmentationDataset([bad], size=8, train=False)[0]


def test_voc_source_reads_a_split_through_the_voc_reader(tmp_path):
    samples = make_shapes(8, 32, seed=3)
    root = write_voc(tmp_path / "voc", samples)
    train, val = VOCSource(root, "train"), VOCSource(root, "val")
    assert len(train) + len(val) == 8 and len(val) == 2
    assert train.class_names() == SHAPE_CLASSES
    sample = val[0]
    original = next(s for s in samples if s.stem == sample.stem)
    np.testing.assert_array_equal(sample.semantic, original.semantic)  # PNG labels are exact
    with pytest.raises(DataError, match="no split file"):
        VOCSource(root, "test")

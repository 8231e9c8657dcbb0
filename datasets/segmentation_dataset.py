"""A torch dataset for semantic segmentation over any source of `Sample`s.

Each item is ``(image, label)``: image 3×S×S float32 (RGB scaled to [0, 1], then ImageNet
mean/std), label S×S int64 with 255 = ignore. S is `size` in pixels.

- Training (``train=True``): random scale in `scale_range` (of the size that fits the longer
  side to S), random crop or pad to S×S (image padded with 0 after normalisation = the mean
  colour, label with 255), random horizontal flip. The randomness of item `i` in epoch `e` is
  seeded from (seed, e, i), so a resumed run sees the same data as an uninterrupted one.
- Evaluation: the longer side scaled to S, padded bottom/right to S×S (mean colour, label
  255), so the padding is never scored.

`source` is anything with ``len()`` and ``[i] -> Sample`` (a list of samples, or `VOCSource`
over a VOC folder read by `semgrasp.datasets.voc`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError
from semgrasp.core.preprocessing import IGNORE_INDEX, MEAN_COLOUR, letterbox, normalise_image
from semgrasp.datasets.sample import Sample


def _resize(image: np.ndarray, label: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    import cv2

    height, width = label.shape
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    return (
        cv2.resize(image, size, interpolation=cv2.INTER_LINEAR),
        cv2.resize(label, size, interpolation=cv2.INTER_NEAREST),
    )


class SegmentationDataset:
    """(image, label) tensors from samples; see the module docstring for the transforms."""

    def __init__(
        self,
        source: Sequence[Sample],
        *,
        size: int,
        train: bool,
        seed: int = 0,
        scale_range: tuple[float, float] = (0.5, 2.0),
        hflip: bool = True,
        max_pixels: int | None = None,
    ) -> None:
        self.source = source
        self.size = int(size)
        self.train = train
        self.seed = int(seed)
        self.scale_range = (float(scale_range[0]), float(scale_range[1]))
        self.hflip = hflip
        self.max_pixels = max_pixels
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.source)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def sample_arrays(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """The item's raw (H×W×3 uint8 image, H×W uint8 label)."""
        sample = self.source[index]
        image = sample.load_image(max_pixels=self.max_pixels)
        if sample.semantic is None:
            raise DataError(sample.source, "semantic", f"sample {sample.stem!r} has no label map")
        if sample.semantic.shape != image.shape[:2]:
            raise DataError(
                sample.source,
                "semantic",
                f"label map {sample.semantic.shape} does not match image {image.shape[:2]}",
            )
        return image, sample.semantic.astype(np.uint8, copy=False)

    def __getitem__(self, index: int) -> tuple[Any, Any]:
        import torch

        image, label = self.sample_arrays(index)
        if self.train:
            image, label = self._augment(image, label, index)
        else:
            image, label, _ = letterbox(image, label, self.size)
        return torch.from_numpy(normalise_image(image)), torch.from_numpy(label.astype(np.int64))

    def _augment(self, image: np.ndarray, label: np.ndarray, index: int):
        rng = np.random.default_rng((self.seed, self.epoch, index))
        fit = self.size / max(label.shape)
        image, label = _resize(image, label, fit * rng.uniform(*self.scale_range))
        height, width = label.shape
        out_image = np.empty((self.size, self.size, 3), np.uint8)
        out_image[:] = MEAN_COLOUR
        out_label = np.full((self.size, self.size), IGNORE_INDEX, np.uint8)
        top = int(rng.integers(0, max(height - self.size, 0) + 1))
        left = int(rng.integers(0, max(width - self.size, 0) + 1))
        crop_image = image[top : top + self.size, left : left + self.size]
        crop_label = label[top : top + self.size, left : left + self.size]
        h, w = crop_label.shape
        y = int(rng.integers(0, self.size - h + 1))
        x = int(rng.integers(0, self.size - w + 1))
        out_image[y : y + h, x : x + w] = crop_image
        out_label[y : y + h, x : x + w] = crop_label
        if self.hflip and rng.random() < 0.5:
            out_image, out_label = out_image[:, ::-1], out_label[:, ::-1]
        return np.ascontiguousarray(out_image), np.ascontiguousarray(out_label)


class VOCSource:
    """The samples of one split of a VOC segmentation folder, read by `semgrasp.datasets.voc`."""

    def __init__(
        self,
        root: str | os.PathLike[str],
        split: str,
        *,
        max_pixels: int | None = None,
    ) -> None:
        from semgrasp.datasets.voc import VOCReader

        self.root = Path(root)
        self.split = split
        self.reader = VOCReader(self.root, split=split, max_pixels=max_pixels)
        if not self.reader.split_file(split).is_file():
            raise DataError(self.reader.split_file(split), None, f"no split file for {split!r}")
        self.items = self.reader.items()

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> Sample:
        return self.reader.read(self.items[index])

    def class_names(self) -> list[str]:
        return list(self.reader.class_names())

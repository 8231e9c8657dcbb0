"""A tiny generated segmentation set: red discs and blue squares on a noisy grey background.

For smoke tests, the "learns" test and demos that need labelled images without any download.
Classes: 0 = background, 1 = disc, 2 = square; one disc and one square per image (they may
overlap; the one drawn later wins). Deterministic for a given seed.
"""

from __future__ import annotations

import numpy as np

from semgrasp.datasets.sample import BACKGROUND, Sample

SHAPE_CLASSES = [BACKGROUND, "disc", "square"]


def make_shapes(count: int, size: int = 64, seed: int = 0) -> list[Sample]:
    """`count` samples of size×size pixels (image uint8 RGB, semantic uint8)."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:size, 0:size]
    samples = []
    for index in range(count):
        image = rng.normal(110, 20, (size, size, 3))
        label = np.zeros((size, size), np.uint8)
        for class_id in rng.permutation([1, 2]):
            radius = rng.uniform(size * 0.12, size * 0.22)
            cy, cx = rng.uniform(radius, size - radius, 2)
            if class_id == 1:
                mask = (rows - cy) ** 2 + (cols - cx) ** 2 <= radius * radius
                colour = (200, 40, 40)
            else:
                mask = (abs(rows - cy) <= radius) & (abs(cols - cx) <= radius)
                colour = (40, 60, 200)
            image[mask] = np.asarray(colour) + rng.normal(0, 15, (int(mask.sum()), 3))
            label[mask] = class_id
        samples.append(
            Sample(
                stem=f"shapes_{index:04d}",
                image=image.clip(0, 255).astype(np.uint8),
                semantic=label,
                class_names=list(SHAPE_CLASSES),
                source="semgrasp.datasets.shapes",
            )
        )
    return samples

"""Network input preprocessing, one copy for every model and benchmark.

Conventions: images are RGB uint8, channels last (``H×W×3``, or ``N×H×W×3`` for a batch); the
segmentation networks take them scaled to [0, 1] and normalised with the ImageNet mean / std,
channels first (`normalise_image`). `letterbox` scales the longer side to the network size and
pads bottom / right with the mean colour (0 after normalisation); a label map is padded with
`IGNORE_INDEX` (255), the value no metric or loss counts.
"""

from __future__ import annotations

import numpy as np

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
IGNORE_INDEX = 255  # the label value of pixels no metric or loss counts (void)
MEAN_COLOUR = (np.asarray(IMAGENET_MEAN) * 255).round().astype(np.uint8)  # 0 once normalised

_MEAN = np.asarray(IMAGENET_MEAN, np.float32)
_STD = np.asarray(IMAGENET_STD, np.float32)


def normalise_image(images: np.ndarray) -> np.ndarray:
    """``H×W×3`` uint8 RGB → ``3×H×W`` float32 (or ``N×H×W×3`` → ``N×3×H×W``): ``x / 255``,
    then ImageNet mean / std."""
    scaled = (images.astype(np.float32) / 255.0 - _MEAN) / _STD
    return np.ascontiguousarray(np.moveaxis(scaled, -1, -3))


def letterbox(
    image: np.ndarray, label: np.ndarray | None, size: int
) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int]]:
    """Scale the longer side to `size` pixels, pad bottom / right to ``size×size`` (mean
    colour; label `IGNORE_INDEX`). Returns (image, label or None, (valid height, valid width))."""
    import cv2

    height, width = image.shape[:2]
    scale = size / max(height, width)
    new = (max(1, round(width * scale)), max(1, round(height * scale)))
    resized = cv2.resize(image, new, interpolation=cv2.INTER_LINEAR)
    padded = np.empty((size, size, 3), np.uint8)
    padded[:] = MEAN_COLOUR
    padded[: new[1], : new[0]] = resized
    padded_label = None
    if label is not None:
        padded_label = np.full((size, size), IGNORE_INDEX, np.uint8)
        padded_label[: new[1], : new[0]] = cv2.resize(label, new, interpolation=cv2.INTER_NEAREST)
    return padded, padded_label, (new[1], new[0])

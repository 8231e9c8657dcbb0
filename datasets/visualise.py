"""Pictures of annotations: a sample's image, its class map and its grasps side by side.

Grasps are drawn as in the grasp literature: the rectangle in one colour with its two jaw
edges (the edges across the closing direction, Cornell's p1→p2 and p3→p0) thicker, so the
closing direction reads at a glance.
"""

from __future__ import annotations

import cv2
import numpy as np

from semgrasp.datasets.sample import Sample
from semgrasp.datasets.voc import voc_colormap
from semgrasp.geometry import to_corners

GRASP_COLOUR = (255, 40, 40)
JAW_COLOUR = (40, 90, 255)


def draw_grasps(image: np.ndarray, grasps: np.ndarray, *, thickness: int = 1) -> np.ndarray:
    """A copy of RGB `image` with (N, 5) `grasps` drawn on it."""
    canvas = np.ascontiguousarray(image.copy())
    for corners in to_corners(np.asarray(grasps, dtype=np.float64).reshape(-1, 5)):
        points = np.round(corners).astype(np.int32)
        cv2.polylines(canvas, [points], True, GRASP_COLOUR, thickness, cv2.LINE_AA)
        for start, end in ((1, 2), (3, 0)):
            cv2.line(
                canvas,
                tuple(map(int, points[start])),
                tuple(map(int, points[end])),
                JAW_COLOUR,
                thickness + 1,
                cv2.LINE_AA,
            )
    return canvas


def sample_panel(sample: Sample) -> np.ndarray:
    """Image | class map (VOC colours) | image with every positive grasp, side by side."""
    image = sample.load_image()
    semantic = sample.semantic if sample.semantic is not None else sample.semantic_from_instances()
    classes = voc_colormap()[semantic]
    grasps = draw_grasps(image, sample.all_grasps())
    return np.concatenate([image, classes, grasps], axis=1)

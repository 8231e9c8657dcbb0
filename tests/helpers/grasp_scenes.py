"""Small generated RGB-D scenes with known grasps for grasp-network tests (no SAPIEN).

Each scene is a tilted table plane (`table_depth`) with one to three bars standing 3 cm
proud of it; each bar has three grasps across its width, spread along its length.
"""

from __future__ import annotations

import math

import numpy as np

from semgrasp.datasets.sample import Instance, Sample
from semgrasp.grasps.geometry import to_corners

CLASSES = ["_background_", "bar", "block"]


def _rectangle_mask(shape, cx, cy, theta, length, width):
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    dx, dy = cols - cx, rows - cy
    u = dx * math.cos(theta) - dy * math.sin(theta)
    v = dx * math.sin(theta) + dy * math.cos(theta)
    return (np.abs(u) <= length / 2) & (np.abs(v) <= width / 2)


def table_depth(size: int) -> np.ndarray:
    """A tilted plane seen by a pinhole camera: 1 / depth is linear in the pixel (≈ 0.5 m)."""
    rows, cols = np.mgrid[0:size, 0:size]
    return (1.0 / (2.0 - 0.0016 * (cols - size / 2) - 0.0008 * (rows - size / 2))).astype(
        np.float32
    )


def make_scene(seed: int, size: int = 64, objects: int = 1) -> Sample:
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:size, 0:size]
    depth = table_depth(size)
    image = np.full((size, size, 3), 90, np.uint8) + rng.integers(0, 20, (size, size, 3)).astype(
        np.uint8
    )
    semantic = np.zeros((size, size), np.uint8)
    instances = []
    placed = np.zeros((size, size), bool)
    for k in range(objects):
        for _ in range(20):
            cx, cy = (
                rng.uniform(0.3 * size, 0.7 * size, 2)
                if objects == 1
                else rng.uniform(0.2 * size, 0.8 * size, 2)
            )
            length, width = rng.uniform(0.35, 0.5) * size, rng.uniform(0.12, 0.18) * size
            theta = rng.uniform(-math.pi / 2, math.pi / 2)
            mask = _rectangle_mask((size, size), cx, cy, theta, length, width)
            if not (mask & placed).any():
                break
        placed |= mask
        class_id = 1 + k % 2
        depth[mask] -= 0.03
        image[mask] = (200, 60, 40) if class_id == 1 else (40, 80, 200)
        semantic[mask] = class_id
        # the closing direction is across the bar: theta + 90°
        close = (theta + math.pi) % math.pi - math.pi / 2
        along = np.array([math.cos(theta), -math.sin(theta)])
        grasps = np.array(
            [
                [cx + t * along[0], cy + t * along[1], close, width + 4, 0.12 * size]
                for t in (-length / 4, 0.0, length / 4)
            ]
        )
        instances.append(Instance(mask=mask, class_id=class_id, instance_id=k + 1, grasps=grasps))
    return Sample(
        stem=f"scene{seed:04d}",
        image=image,
        depth=depth,
        semantic=semantic,
        instances=instances,
        class_names=list(CLASSES),
    )


def corners(sample: Sample) -> np.ndarray:
    return to_corners(sample.all_grasps())


def write_clutter_folder(
    root, train: int = 6, val: int = 3, objects: int = 2, classes: list[str] | None = None
):
    """A folder laid out like `semgrasp synth` output (COCO + grasps, depth/, ImageSets).
    `classes`: the folder's class list (default `CLASSES`): a class of `CLASSES` it names keeps
    its name at its position there; one it does not takes the name at its own position."""
    from pathlib import Path

    from semgrasp.core.image_io import write_depth
    from semgrasp.datasets.coco import COCOWriter

    root = Path(root)
    names = list(classes or CLASSES)
    ids = np.array([names.index(n) if n in names else k for k, n in enumerate(CLASSES)], np.uint8)
    writer = COCOWriter(root, names)
    writer.prepare()
    scenes = [make_scene(i, objects=objects) for i in range(train + val)]
    for scene in scenes:
        scene.class_names = list(names)
        for instance in scene.instances:
            instance.class_id = int(ids[instance.class_id])
        if scene.semantic is not None:
            scene.semantic = np.where(scene.semantic == 255, 255, ids[scene.semantic % 255]).astype(
                np.uint8
            )
    parts = [(scene.stem, writer.write(scene)) for scene in scenes]
    writer.finish(parts)
    (root / "depth").mkdir()
    for scene in scenes:
        write_depth(root / "depth" / f"{scene.stem}.tiff", scene.depth)
    lists = root / "ImageSets" / "Segmentation"
    lists.mkdir(parents=True)
    (lists / "train.txt").write_text("".join(f"{s.stem}\n" for s in scenes[:train]))
    (lists / "val.txt").write_text("".join(f"{s.stem}\n" for s in scenes[train:]))
    return root

"""Benchmark of the rectangle metric: exact shapely IoU against a rasterising IoU.

`run_benchmark` builds synthetic images (ground truths spread over a 640×480 image, predictions
perturbed copies of some of them, a few partly outside the image), then times

* the exact (N × M) IoU matrix per image (`semgrasp.grasps.geometry.grasp_iou`), in rectangle pairs
  per second, and the same pairs of all images in one `semgrasp.grasps.geometry.paired_iou` call;
* the rasterising IoU the reference code uses (both rectangles filled on an image-sized
  canvas, pixels counted), in pairs per second, on a subset of the same images;
* the whole `RectangleMetric` (update per image + compute), in images per second;

and checks the exact IoU against analytic cases (worst absolute error). Times are
``time.perf_counter`` medians of `repeats` runs.
"""

from __future__ import annotations

import math
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from semgrasp.grasps.geometry import grasp_iou, inside_image, paired_iou, to_corners

IMAGE_SIZE = (480, 640)  # (height, width), Cornell's


def synthetic_images(
    count: int, n_pred: int = 5, n_gt: int = 8, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """`count` (pred (n_pred, 5), scores (n_pred,), gt (n_gt, 5)) triples in pixels/radians."""
    rng = np.random.default_rng(seed)
    height, width = IMAGE_SIZE
    images = []
    for _ in range(count):
        centre = rng.uniform([0, 0], [width, height])  # some objects near or over a border
        gt = np.column_stack(
            [
                centre[0] + rng.normal(0, 25, n_gt),
                centre[1] + rng.normal(0, 25, n_gt),
                rng.uniform(-math.pi / 2, math.pi / 2, n_gt),
                rng.uniform(20, 80, n_gt),
                rng.uniform(10, 30, n_gt),
            ]
        )
        pred = gt[rng.integers(0, n_gt, n_pred)] + rng.normal(0, [6, 6, 0.3, 8, 4], (n_pred, 5))
        pred[:, 3:] = np.abs(pred[:, 3:]) + 1
        images.append((pred, rng.uniform(0, 1, n_pred), gt))
    return images


def _raster_pixels(
    corners: np.ndarray, shape: tuple[int, int] | None
) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the pixels whose centres lie inside a convex polygon; negative
    ones are dropped, and with a `shape` those past the bottom / right edge too."""
    low = np.maximum(np.ceil(corners.min(axis=0)), 0).astype(int)
    high = np.floor(corners.max(axis=0)).astype(int)
    if shape is not None:
        high = np.minimum(high, [shape[1] - 1, shape[0] - 1])
    if (high < low).any():
        return np.zeros(0, int), np.zeros(0, int)
    cols, rows = np.meshgrid(np.arange(low[0], high[0] + 1), np.arange(low[1], high[1] + 1))
    signs = []
    for k in range(4):
        (x0, y0), (x1, y1) = corners[k], corners[(k + 1) % 4]
        signs.append((x1 - x0) * (rows - y0) - (y1 - y0) * (cols - x0))
    inside = np.all([s >= 0 for s in signs], axis=0) | np.all([s <= 0 for s in signs], axis=0)
    return rows[inside], cols[inside]


def raster_iou(a: np.ndarray, b: np.ndarray, shape: tuple[int, int] | None = None) -> np.ndarray:
    """(N, M) IoU by rasterising, re-created from the GG-CNN / GR-ConvNet evaluation code.

    Per pair: the pixels whose centres lie inside each rectangle (those at negative rows or
    columns dropped, as scikit-image's ``polygon`` does there, and past `shape` when one is
    given: the reference's mistake near borders), added onto a canvas as large as the
    largest row and column touched, then ``count(canvas == 2) / count(canvas > 0)``.
    """
    corners_a, corners_b = to_corners(a), to_corners(b)
    result = np.zeros((len(a), len(b)))
    for i, pa in enumerate(corners_a):
        rows_a, cols_a = _raster_pixels(pa, shape)
        for j, pb in enumerate(corners_b):
            rows_b, cols_b = _raster_pixels(pb, shape)
            if not (rows_a.size and rows_b.size):
                continue
            canvas = np.zeros(
                (max(rows_a.max(), rows_b.max()) + 1, max(cols_a.max(), cols_b.max()) + 1)
            )
            canvas[rows_a, cols_a] += 1
            canvas[rows_b, cols_b] += 1
            union = np.count_nonzero(canvas > 0)
            result[i, j] = np.count_nonzero(canvas == 2) / union if union else 0.0
    return result


def analytic_cases() -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(name, grasp a, grasp b, exact IoU) cases with closed-form answers."""
    s2 = math.sqrt(2)
    length, jaw, dx = 60.0, 20.0, 15.0
    cases = [
        ("identical", [100, 100, 0.3, 50, 20], [100, 100, 0.3, 50, 20], 1.0),
        ("half-turn is the same grasp", [50, 60, 0.4, 30, 10], [50, 60, 0.4 - math.pi, 30, 10], 1),
        ("square shifted by half its side", [0, 0, 0, 2, 2], [1, 0, 0, 2, 2], 1 / 3),
        ("square vs itself at 45 degrees", [5, 5, 0, 4, 4], [5, 5, math.pi / 4, 4, 4], 1 / s2),
        (
            "perpendicular cross",
            [0, 0, 0, length, jaw],
            [0, 0, math.pi / 2, length, jaw],
            jaw / (2 * length - jaw),
        ),
        (
            "shift along the opening, centre outside the image",
            [-5, 10, 0, length, jaw],
            [-5 + dx, 10, 0, length, jaw],
            (length - dx) / (length + dx),
        ),
        (
            "rotated shift along the opening",
            [300, 200, 1.0, length, jaw],
            [300 + dx * math.cos(1.0), 200 - dx * math.sin(1.0), 1.0, length, jaw],
            (length - dx) / (length + dx),
        ),
        ("disjoint", [0, 0, 0, 10, 10], [100, 0, 0, 10, 10], 0.0),
        ("touching edges", [0, 0, 0, 10, 10], [10, 0, 0, 10, 10], 0.0),
    ]
    return [(name, np.asarray(a, float), np.asarray(b, float), float(v)) for name, a, b, v in cases]


def _median_seconds(work: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def run_benchmark(
    images: int = 10_000,
    raster_images: int = 100,
    n_pred: int = 5,
    n_gt: int = 8,
    seed: int = 0,
    repeats: int = 3,
) -> dict[str, Any]:
    """Run the benchmark (module docstring); returns the record's fields."""
    import shapely

    from semgrasp.eval.rectangle_metric import RectangleMetric

    data = synthetic_images(images, n_pred, n_gt, seed)
    pairs = images * n_pred * n_gt
    exact_s = _median_seconds(lambda: [grasp_iou(p, g) for p, _, g in data], repeats)
    # every image's pairs in one call, as when a whole split is scored at once
    left = np.concatenate([np.repeat(p, len(g), axis=0) for p, _, g in data])
    right = np.concatenate([np.tile(g, (len(p), 1)) for p, _, g in data])
    batched_s = _median_seconds(lambda: paired_iou(left, right), repeats)
    subset = data[: max(1, min(raster_images, images))]
    raster_pairs = len(subset) * n_pred * n_gt
    raster_s = _median_seconds(lambda: [raster_iou(p, g) for p, _, g in subset], repeats)

    def whole_metric() -> dict[str, Any]:
        metric = RectangleMetric()
        for index, (pred, scores, gt) in enumerate(data):
            metric.update(pred, scores, gt, image_id=index)
        return metric.compute()

    metric_s = _median_seconds(whole_metric, repeats)
    result = whole_metric()
    # how far the rasterised IoU strays, for pairs inside the image and for all pairs
    inside = np.concatenate(
        [
            (inside_image(p, IMAGE_SIZE, centre_only=False)[:, None]
             & inside_image(g, IMAGE_SIZE, centre_only=False)[None, :]).ravel()
            for p, _, g in subset
        ]
    )  # fmt: skip
    exact_subset = np.concatenate([grasp_iou(p, g).ravel() for p, _, g in subset])
    raster_subset = np.concatenate([raster_iou(p, g).ravel() for p, _, g in subset])
    difference = np.abs(exact_subset - raster_subset)
    errors = []
    for name, a, b, expected in analytic_cases():
        got = float(grasp_iou(a, b)[0, 0])
        errors.append(
            {"case": name, "expected": expected, "exact": got, "error": abs(got - expected)}
        )
    pairs_per_s = pairs / exact_s
    raster_per_s = raster_pairs / raster_s
    return {
        "settings": {
            "images": images,
            "predictions_per_image": n_pred,
            "ground_truths_per_image": n_gt,
            "image_size": list(IMAGE_SIZE),
            "seed": seed,
            "repeats": repeats,
            "raster_images": len(subset),
        },
        "exact_iou": {"pairs": pairs, "seconds": exact_s, "pairs_per_s": pairs_per_s},
        "exact_iou_batched": {
            "pairs": pairs,
            "seconds": batched_s,
            "pairs_per_s": pairs / batched_s,
        },
        "raster_iou": {"pairs": raster_pairs, "seconds": raster_s, "pairs_per_s": raster_per_s},
        "speedup_per_pair": pairs_per_s / raster_per_s,
        "speedup_per_pair_batched": pairs / batched_s / raster_per_s,
        "metric": {
            "images": images,
            "seconds": metric_s,
            "images_per_s": images / metric_s,
            "accuracy": result["accuracy"],
        },
        "raster_vs_exact": {
            "max_abs_difference_inside_image": float(difference[inside].max(initial=0.0)),
            "max_abs_difference_any": float(difference.max()),
            "pairs_inside_image": int(inside.sum()),
            "pairs": int(inside.size),
        },
        "analytic": {
            "max_abs_error": max(e["error"] for e in errors),
            "cases": errors,
        },
        "versions": {
            "numpy": np.__version__,
            "shapely": shapely.__version__,
            "python": platform.python_version(),
        },
    }

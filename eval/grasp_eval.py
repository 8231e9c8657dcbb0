"""Scoring a grasp network on a data source: rectangle-metric accuracy and latency.

`evaluate_grasp_net` runs a `semgrasp.pipelines.task_grasp.GraspNet` on every item of a source
(the item's view as in validation: no augmentation, the window about the image centre unless
the network was trained with the legacy ground-truth crop), decodes the top-k grasps, maps
them back to image pixels and scores them with `semgrasp.eval.RectangleMetric` against all
ground-truth rectangles of the image. Latency per image is timed twice: the network alone
(forward pass, device synchronised) and end to end (view, normalisation, forward, decoding;
the image is already in memory, file reading is not timed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np


def latency_stats(seconds: Sequence[float]) -> dict[str, float]:
    """Median, 90th percentile and mean of `seconds`, in milliseconds."""
    values = np.asarray(seconds, dtype=np.float64) * 1000.0
    if not len(values):
        return {"median_ms": float("nan"), "p90_ms": float("nan"), "mean_ms": float("nan")}
    return {
        "median_ms": float(np.median(values)),
        "p90_ms": float(np.percentile(values, 90)),
        "mean_ms": float(values.mean()),
    }


def evaluate_grasp_net(
    net: Any,
    source: Sequence[Any],
    *,
    top_k: int = 1,
    warmup: int = 2,
    on_prediction: Callable[[str, np.ndarray, np.ndarray, np.ndarray], None] | None = None,
) -> dict[str, Any]:
    """Accuracy, per-image results and latency of `net` on `source` (module docstring);
    `on_prediction(image id, RGB image, predicted grasps, ground-truth grasps)` sees every
    item (``eval grasp --save-predictions``; grasps in image pixels)."""
    import torch

    from semgrasp.core.clock import device_clock
    from semgrasp.datasets.grasp_dataset import GraspDataset
    from semgrasp.eval.rectangle_metric import RectangleMetric

    dataset = GraspDataset(source, net.view, train=False)
    metric = RectangleMetric(top_k=top_k)
    network_s, total_s = [], []
    for index in range(len(dataset)):
        parts = dataset.item_sample(index)  # file reading: not timed
        for _ in range(warmup + 1 if index == 0 else 1):
            start = device_clock(net.device)
            item = dataset.build_item(index, *parts)
            inputs = item["input"][None].to(net.device)
            forward_start = device_clock(net.device)
            with torch.inference_mode():
                outputs = net.model(inputs)
            forward_end = device_clock(net.device)
            ((pred, scores),) = net.decode(outputs, item["matrix"][None], top_k=top_k)
            end = device_clock(net.device)
        network_s.append(forward_end - forward_start)  # the last repeat: warm
        total_s.append(end - start)
        metric.update(pred, scores, parts[1], image_id=f"{parts[0].stem}#{index}")
        if on_prediction is not None:
            on_prediction(f"{parts[0].stem}#{index}", parts[0].image, pred, parts[1])
    result = metric.compute()
    return {
        **result,
        "latency": {"network": latency_stats(network_s), "end_to_end": latency_stats(total_s)},
    }

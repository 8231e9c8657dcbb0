"""YOLO–GG (the second paper): a detector and a grasp-map network run in parallel, then fused.

The two networks see the same RGB-D image at the same time: the detector (a
`semgrasp.models.detector.Detector`; our SSDlite stands in for YOLOv3, docs/detection.md) in a
worker thread, the grasp network (GG-CNN in the paper; any `GraspNet`, on the whole image,
unmasked) in the calling thread — two CPU threads, so the wall time is about the slower of
the two, not their sum (PyTorch releases the GIL inside its kernels). ``parallel=False`` runs
them one after the other, for comparison; the result is the same.

Fusion, as the paper describes it (section 4.2): the class and the position come from the
detector — its highest-scoring box of the target class, whose centre is the grasp's position
— and the angle, opening width and quality from the grasp network's maps at that position.
"At or near": with ``search_radius`` r > 0 the grasp is placed at the pixel of highest
smoothed quality within r × the box's shorter side of the centre and inside the box (the
grasp maps' own choice near the detector's centre), r = 0 reads the maps at the centre
itself. The jaw size is half the opening, as `semgrasp.grasps.grasp_maps.decode_grasps` sets it.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from semgrasp.pipelines.task_grasp import GraspNet, GraspResult, TaskGraspPipeline


def fuse_at_box(
    maps: dict[str, np.ndarray],
    box: tuple[float, float, float, float],
    *,
    search_radius: float = 0.25,
    jaw_ratio: float = 0.5,
    sigma_quality: float = 2.0,
) -> tuple[np.ndarray, float]:
    """The grasp (5,) in image pixels and its quality from a network's `maps` (``quality``,
    ``angle``, ``width`` in the view, ``matrix`` image → view, as `GraspResult.maps` holds
    them) at or near the centre of `box` (``x, y, w, h`` image pixels, COCO convention)."""
    from semgrasp.datasets.grasp_dataset import grasps_to_image
    from semgrasp.grasps.grasp_maps import smooth_map

    quality = smooth_map(maps["quality"], sigma_quality)
    matrix = np.asarray(maps["matrix"], np.float64)
    x, y, w, h = (float(v) for v in box)
    centre = np.array([x + w / 2 - 0.5, y + h / 2 - 0.5])  # pixel-centre coordinates
    rows, cols = np.mgrid[0 : quality.shape[0], 0 : quality.shape[1]]
    view_points = np.stack([cols.ravel(), rows.ravel(), np.ones(cols.size)])
    image_points = (np.linalg.inv(matrix) @ view_points)[:2].T.reshape(*quality.shape, 2)
    offset = image_points - centre
    inside = (
        (image_points[..., 0] >= x - 0.5)
        & (image_points[..., 0] <= x + w - 0.5)
        & (image_points[..., 1] >= y - 0.5)
        & (image_points[..., 1] <= y + h - 0.5)
    )
    distance = np.hypot(offset[..., 0], offset[..., 1])
    candidates = inside & (distance <= search_radius * min(w, h))
    if candidates.any():
        row, col = np.unravel_index(
            np.argmax(np.where(candidates, quality, -np.inf)), quality.shape
        )
        view_centre = np.array([col, row], np.float64)
    else:  # the radius is under a view pixel: the view point of the centre itself
        view_centre = (matrix @ np.array([*centre, 1.0]))[:2]
        col = int(np.clip(np.rint(view_centre[0]), 0, quality.shape[1] - 1))
        row = int(np.clip(np.rint(view_centre[1]), 0, quality.shape[0] - 1))
    opening = float(maps["width"][row, col])
    theta = (float(maps["angle"][row, col]) + np.pi / 2) % np.pi - np.pi / 2
    grasp = np.array([[*view_centre, theta, opening, jaw_ratio * opening]])
    return grasps_to_image(grasp, matrix)[0], float(quality[row, col])


class YoloGGPipeline:
    """Detector ‖ grasp network, fused (module docstring); ``predict(rgb, depth, target)``."""

    def __init__(
        self,
        detector: Any,
        grasp_net: GraspNet,
        *,
        parallel: bool = True,
        search_radius: float = 0.25,
        min_score: float = 0.0,
    ) -> None:
        from semgrasp.core.errors import SemgraspError

        if grasp_net.codec.kind != "maps":
            raise SemgraspError("YOLO–GG fuses grasp maps; an anchor grasp detector has none")
        self.detector = detector
        self.grasping = TaskGraspPipeline(None, grasp_net, "none", restrict_to_mask=False)
        self.parallel = bool(parallel)
        self.search_radius = float(search_radius)
        self.min_score = float(min_score)
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="yolo-gg-detector")

    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, target: str) -> GraspResult:
        """The target's grasp; `times` has ``detection``, ``grasp_net`` (the network's whole
        predict call), ``fusion`` and ``total`` (wall time, parallel or not)."""
        from semgrasp.models.detector import target_box

        class_id = self.detector.class_id(target)
        started = time.perf_counter()
        if self.parallel:
            pending = self._pool.submit(self.detector, rgb)
            grasping = self.grasping.predict(rgb, depth)
            detections = pending.result()
        else:
            detections = self.detector(rgb)
            grasping = self.grasping.predict(rgb, depth)
        joined = time.perf_counter()
        times = {
            "detection": detections.seconds,
            "grasp_net": grasping.times["total"],
            "fusion": 0.0,
            "total": 0.0,
        }
        box = target_box(detections, class_id, self.min_score)
        if box is None:
            times["total"] = time.perf_counter() - started
            return GraspResult(None, 0.0, None, times, reason=f"no box for target {target!r}")
        grasp, quality = fuse_at_box(grasping.maps, box, search_radius=self.search_radius)
        finished = time.perf_counter()
        times["fusion"] = finished - joined
        times["total"] = finished - started
        return GraspResult(
            grasp, quality, None, times, grasps=grasp[None], qualities=np.array([quality])
        )

    def close(self) -> None:
        self._pool.shutdown(wait=True)

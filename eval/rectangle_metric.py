"""The grasp rectangle metric ("Jaccard index" metric) used by every grasp paper.

A predicted grasp is correct for an image when, for at least one ground-truth rectangle of the
image, both hold:

* the angle differs by **less than** `angle_threshold_deg` (30°) modulo 180°
  (``semgrasp.grasps.geometry.angle_diff``: +89° vs −89° is 2°); exactly 30° apart fails — a
  difference within 1e-9 rad of the threshold is taken as on it, since floating point puts
  an exact 30° one ulp either side (the IoU and overlap thresholds likewise, within 1e-9);
* the exact polygon IoU is **greater than** `iou_threshold` (0.25), computed on the full
  rectangles even where they leave the image (``semgrasp.grasps.geometry.grasp_iou``).

The metric also measures the **opening error** of the best-ranked prediction: its opening
against the opening of the ground-truth rectangle whose centre is nearest its centre,
``|pred − gt| / gt`` (mean over images with a prediction) and the median ratio ``pred / gt``
(below 1: the network predicts grasps too narrow — which a gripper that opens exactly as
predicted meets as a collision).

Only the `top_k` predictions with the highest scores are tried (top-1 by default; ties keep
the given order); an image is correct when any of them is. With ``rule="cornell"`` the overlap
is the original Cornell scorer's ``area(pred ∩ gt) / area(pred)`` and must exceed
`overlap_threshold` (0.5) instead of the IoU test. Images without ground truth cannot be scored
and are counted apart (``skipped``), never as correct or wrong; images without predictions are
wrong.

Usage follows pycocotools' COCOeval split and the metric protocol (`semgrasp.eval.metric`):
`update` per image accumulates, `compute` returns the results, `summary` the JSON-ready
totals, `record` makes the JSON record; `merge`, `state_dict` / `load_state_dict` combine
metrics of other processes (totals add up; the per-image tables stay where they were made).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError
from semgrasp.grasps.geometry import angle_diff, grasp_array, grasp_iou, grasp_overlap_over_a

RULES = ("iou", "cornell")
# the additive totals: images scored, correct, the sum of best IoUs, images with an opening
# ratio and the sum of their |ratio − 1|, images skipped
TOTALS = ("n", "correct", "best_iou_sum", "openings", "opening_error_sum", "skipped")
BOUNDARY = 1e-9  # radians / IoU: closer than this to a threshold counts as on it


class RectangleMetric:
    """Accumulates per-image correctness under the rectangle metric (module docstring).

    Parameters: `angle_threshold_deg` (degrees, strict ``<``), `iou_threshold` (strict ``>``),
    `top_k` (predictions tried per image), `rule` (``"iou"`` or ``"cornell"``) and
    `overlap_threshold` (strict ``>``, the Cornell rule's). `context`: facts about how the
    predictions were made, carried into `summary` as they are (e.g. ``legacy_gt_crop``).
    """

    def __init__(
        self,
        angle_threshold_deg: float = 30.0,
        iou_threshold: float = 0.25,
        top_k: int = 1,
        *,
        rule: str = "iou",
        overlap_threshold: float = 0.5,
        context: dict[str, Any] | None = None,
    ) -> None:
        if rule not in RULES:
            raise DataError(None, "rule", f"must be one of {', '.join(RULES)}, got {rule!r}")
        if top_k < 1:
            raise DataError(None, "top_k", f"must be at least 1, got {top_k}")
        self.angle_threshold_deg = float(angle_threshold_deg)
        self.iou_threshold = float(iou_threshold)
        self.top_k = int(top_k)
        self.rule = rule
        self.overlap_threshold = float(overlap_threshold)
        self.context = dict(context or {})
        self.reset()

    def reset(self) -> None:
        self.image_ids: list[Any] = []
        self.correct: list[bool] = []
        self.best_iou: list[float] = []
        self.opening_ratio: list[float] = []  # top-1 opening / nearest ground truth's
        self.skipped: list[Any] = []
        # totals (additive across processes: `state_dict`); the lists above are per image
        self.totals = dict.fromkeys(TOTALS, 0.0)

    def update(
        self,
        pred: np.ndarray,
        scores: np.ndarray | None,
        gt: np.ndarray,
        *,
        image_id: Any = None,
    ) -> bool | None:
        """Score one image: `pred` (N, 5), `scores` (N,) (None = already in rank order), `gt`
        (M, 5), all in the grasp convention (pixels, radians). Returns the image's correctness,
        or None when it has no ground truth (then it is counted in ``skipped``)."""
        pred, gt = grasp_array(pred, "pred"), grasp_array(gt, "gt")
        image_id = len(self.image_ids) + len(self.skipped) if image_id is None else image_id
        if not len(gt):
            self.skipped.append(image_id)
            self.totals["skipped"] += 1
            return None
        if scores is not None:
            scores = np.asarray(scores, dtype=np.float64).reshape(-1)
            if scores.shape[0] != pred.shape[0]:
                raise DataError(
                    None, "scores", f"{scores.shape[0]} scores for {pred.shape[0]} predictions"
                )
            pred = pred[np.argsort(-scores, kind="stable")]
        pred = pred[: self.top_k]
        correct, best = False, 0.0
        if len(pred):
            # Strict at the thresholds: a value within `BOUNDARY` of one is floating-point noise
            # of a value *at* it (30° apart computes one ulp below π/6), so it fails.
            angle_ok = angle_diff(pred[:, None, 2], gt[None, :, 2]) < (
                math.radians(self.angle_threshold_deg) - BOUNDARY
            )
            iou = grasp_iou(pred, gt)
            if self.rule == "iou":
                hit = angle_ok & (iou > self.iou_threshold + BOUNDARY)
            else:
                overlap = grasp_overlap_over_a(pred, gt)
                hit = angle_ok & (overlap > self.overlap_threshold + BOUNDARY)
            correct = bool(hit.any())
            best = float(np.where(angle_ok, iou, 0.0).max())
            nearest = int(np.argmin(np.hypot(*(gt[:, :2] - pred[0, :2]).T)))
            if gt[nearest, 3] > 0:
                ratio = float(pred[0, 3] / gt[nearest, 3])
                self.opening_ratio.append(ratio)
                self.totals["openings"] += 1
                self.totals["opening_error_sum"] += abs(ratio - 1)
        self.image_ids.append(image_id)
        self.correct.append(correct)
        self.best_iou.append(best)
        self.totals["n"] += 1
        self.totals["correct"] += correct
        self.totals["best_iou_sum"] += best
        return correct

    def compute(self) -> dict[str, Any]:
        """Results so far.

        ``accuracy`` (correct / n; NaN when n is 0), ``n`` (images scored), ``correct`` (count),
        ``per_image`` ({image_id: bool}), ``best_iou`` ({image_id: the highest IoU of a top-k
        prediction with a ground truth whose angle matches, 0 if none}), ``mean_best_iou``,
        ``skipped`` (ids of images without ground truth), ``opening_error_mean`` (mean
        ``|pred − gt| / gt`` of the top-1 opening against the nearest ground truth's; NaN with no
        prediction), ``opening_ratio_median`` (median ``pred / gt``) and the settings used.
        """
        ratios = np.asarray(self.opening_ratio)
        return {
            **self._totals(),
            "per_image": dict(zip(self.image_ids, self.correct, strict=True)),
            "best_iou": dict(zip(self.image_ids, self.best_iou, strict=True)),
            "skipped": list(self.skipped),
            "opening_ratio_median": float(np.median(ratios)) if len(ratios) else math.nan,
            "settings": self.settings(),
        }

    def _totals(self) -> dict[str, Any]:
        t = self.totals
        n = int(t["n"])
        return {
            "accuracy": t["correct"] / n if n else float("nan"),
            "n": n,
            "correct": int(t["correct"]),
            "mean_best_iou": t["best_iou_sum"] / n if n else float("nan"),
            "opening_error_mean": (
                t["opening_error_sum"] / t["openings"] if t["openings"] else math.nan
            ),
        }

    def summary(self) -> dict[str, Any]:
        """The totals, JSON-ready (NaN → None): accuracy, n, correct, mean_best_iou,
        opening_error_mean, skipped (a count), and the `context`."""
        totals = {
            k: None if isinstance(v, float) and math.isnan(v) else v
            for k, v in self._totals().items()
        }
        return {**totals, "skipped": int(self.totals["skipped"]), **self.context}

    def merge(self, other: RectangleMetric) -> None:
        """Add `other`'s images (scored with the same settings) to this metric."""
        if other.settings() != self.settings():
            raise ValueError(
                f"cannot merge metrics of settings {other.settings()} into {self.settings()}"
            )
        self.image_ids += other.image_ids
        self.correct += other.correct
        self.best_iou += other.best_iou
        self.opening_ratio += other.opening_ratio
        self.skipped += other.skipped
        for key in TOTALS:
            self.totals[key] += other.totals[key]

    def state_dict(self) -> dict[str, np.ndarray]:
        """The totals as arrays (additive across processes)."""
        return {key: np.array([self.totals[key]], np.float64) for key in TOTALS}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.totals = {key: float(np.asarray(state[key]).reshape(-1)[0]) for key in TOTALS}

    def settings(self) -> dict[str, Any]:
        return {
            "angle_threshold_deg": self.angle_threshold_deg,
            "iou_threshold": self.iou_threshold,
            "top_k": self.top_k,
            "rule": self.rule,
            "overlap_threshold": self.overlap_threshold,
        }

    def record(self, **fields: Any) -> dict[str, Any]:
        """A ``kind: "eval.rectangle"`` JSON record of `compute()` plus `fields` (data, split…).

        Image ids become strings (JSON object keys); NaN accuracy becomes null.
        """
        from semgrasp.core.records import make_record

        result = self.compute()
        for key in ("per_image", "best_iou"):
            result[key] = {str(k): v for k, v in result[key].items()}
        for key in ("accuracy", "mean_best_iou", "opening_error_mean", "opening_ratio_median"):
            if isinstance(result[key], float) and math.isnan(result[key]):
                result[key] = None
        result["skipped"] = [str(k) for k in result["skipped"]]
        return make_record("eval.rectangle", **fields, **result)

"""Semantic segmentation scores from one confusion matrix accumulated over a split.

Equations 16 and 17 of the main paper, with p_ij = pixels of true class i predicted as j:

    IoU_i = p_ii / (Σ_j p_ij + Σ_j p_ji − p_ii)        MIoU = mean_i IoU_i      (16)
    Acc_i = p_ii / Σ_j p_ij                              MPA  = mean_i Acc_i      (17)
    aAcc  = Σ_i p_ii / Σ_ij p_ij

The paper averages over all n+1 classes; a class absent from both truth and prediction has
0/0 there, so it is excluded (NaN, listed in ``excluded``) rather than scored 0. A class
predicted but never true has IoU 0 and accuracy NaN (0/0): it is excluded from MPA only.
Results are fractions in [0, 1] (the paper prints them ×100). Pixels whose truth is
`ignore_index` are not counted; predictions outside [0, num_classes) are an error.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _as_numpy(array: Any) -> np.ndarray:
    if hasattr(array, "detach"):  # a torch tensor, on any device
        array = array.detach().cpu().numpy()
    return np.asarray(array)


class SegmentationMetric:
    """Accumulates a confusion matrix (rows = truth, columns = prediction) over many batches."""

    def __init__(
        self, num_classes: int, ignore_index: int = 255, class_names: list[str] | None = None
    ) -> None:
        if num_classes < 1:
            raise ValueError(f"num_classes must be at least 1, got {num_classes}")
        if class_names is not None and len(class_names) != num_classes:
            raise ValueError(f"{len(class_names)} class names for {num_classes} classes")
        self.num_classes = num_classes
        self.ignore_index = ignore_index
        self.class_names = list(class_names) if class_names else None
        self.confusion = np.zeros((num_classes, num_classes), dtype=np.int64)

    def reset(self) -> None:
        self.confusion[:] = 0

    def update(self, pred: Any, target: Any) -> None:
        """Add integer label maps of equal shape (any batch shape; numpy or torch)."""
        pred, target = _as_numpy(pred), _as_numpy(target)
        if pred.shape != target.shape:
            raise ValueError(f"prediction shape {pred.shape} != target shape {target.shape}")
        if not (np.issubdtype(pred.dtype, np.integer) and np.issubdtype(target.dtype, np.integer)):
            raise TypeError("prediction and target must be integer label maps")
        keep = target != self.ignore_index
        truth = target[keep].astype(np.int64)
        guess = pred[keep].astype(np.int64)
        for name, values in (("target", truth), ("prediction", guess)):
            if values.size and (values.min() < 0 or values.max() >= self.num_classes):
                raise ValueError(
                    f"{name} holds labels outside [0, {self.num_classes}) "
                    f"(min {values.min()}, max {values.max()}) other than {self.ignore_index}"
                )
        counts = np.bincount(truth * self.num_classes + guess, minlength=self.num_classes**2)
        self.confusion += counts.reshape(self.num_classes, self.num_classes)

    def merge(self, other: SegmentationMetric) -> None:
        """Add another metric's counts (e.g. from another process)."""
        self.confusion += other.confusion

    def state_dict(self) -> dict[str, np.ndarray]:
        """Additive state: summing it across processes gives the metric of the union."""
        return {"confusion": self.confusion.copy()}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.confusion = np.asarray(state["confusion"], dtype=np.int64).copy()

    def compute(self) -> dict[str, Any]:
        """MIoU, MPA, aAcc (fractions), per-class IoU / accuracy (NaN = excluded), the matrix."""
        confusion = self.confusion.astype(np.float64)
        true_positive = np.diag(confusion)
        truth_total = confusion.sum(axis=1)
        predicted_total = confusion.sum(axis=0)
        union = truth_total + predicted_total - true_positive
        with np.errstate(divide="ignore", invalid="ignore"):
            iou = np.where(union > 0, true_positive / union, np.nan)
            acc = np.where(truth_total > 0, true_positive / truth_total, np.nan)
        total = confusion.sum()
        excluded = [int(i) for i in np.flatnonzero(union == 0)]
        return {
            "miou": float(np.nanmean(iou)) if np.isfinite(iou).any() else float("nan"),
            "mpa": float(np.nanmean(acc)) if np.isfinite(acc).any() else float("nan"),
            "aacc": float(true_positive.sum() / total) if total > 0 else float("nan"),
            "iou": iou,
            "acc": acc,
            "confusion": self.confusion.copy(),
            "excluded": excluded,
            "excluded_names": [self.class_names[i] for i in excluded] if self.class_names else [],
            "pixels": int(total),
            "num_classes": self.num_classes,
            "ignore_index": self.ignore_index,
        }

    def summary(self) -> dict[str, Any]:
        """`compute()` as JSON-ready values (NaN → null, arrays → lists) for records."""
        result = self.compute()
        return {
            key: _jsonable(value) for key, value in result.items() if key not in ("iou", "acc")
        } | {
            "per_class": [
                {
                    "class": i,
                    "name": self.class_names[i] if self.class_names else str(i),
                    "iou": _jsonable(result["iou"][i]),
                    "acc": _jsonable(result["acc"][i]),
                }
                for i in range(self.num_classes)
            ],
            "note": "classes absent from both truth and prediction are excluded (null), not 0",
        }


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, list):
        return [_jsonable(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return None if not np.isfinite(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value

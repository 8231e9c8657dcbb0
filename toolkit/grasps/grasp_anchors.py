"""Anchor-grid grasp coding for one-stage detectors (REM): targets, decoding and the loss.

The network sees an ``S×S`` view (`semgrasp.datasets.grasp_dataset`) and predicts on a grid
of ``G = ceil(S / stride)`` cells per side. Cell ``(i, j)`` (row, column) covers the view
pixels ``[j·stride − 0.5, (j + 1)·stride − 0.5) × [i·stride − 0.5, (i + 1)·stride − 0.5)``
(pixel centres at integers, docs/conventions.md). Each cell has ``A`` size anchors
``(opening, jaw)`` in view pixels and ``K`` orientation classes whose centres are
``θ_k = −π/2 + (k + ½)·π/K`` (the bins tile [−π/2, π/2)).

Per anchor the network outputs ``5 + 2K + C`` channels, in this order (`AnchorGrid.channels`):

* ``tx, ty``: the centre inside its cell, ``σ(tx) = (cx + ½) / stride − j``;
* ``tw, th``: ``opening = anchor_opening · exp(tw)``, ``jaw = anchor_jaw · exp(th)``;
* ``tz``: the grasp probability logit, ``σ(tz)``;
* ``K`` angle-class logits, then ``K`` residuals: ``θ = θ_k + r_k · π/K`` for the chosen
  class ``k`` (a residual per class, as class-specific box regression does);
* ``C`` object-class logits (the multi-task variant; ``C = 0`` otherwise).

Targets (`encode_grasps`): a grasp goes to the cell holding its centre and to the size anchor
of highest IoU with its (opening, jaw) (YOLO's assignment: both boxes centred, axis-aligned).
Where two grasps want the same cell and anchor, the one nearer the cell centre wins (so the
result does not depend on label order). Grasps centred outside the view are dropped.

Decoding (`decode_anchor_outputs`, `grasps_from_fields`): every (cell, anchor) is a candidate
scored ``σ(tz)`` (times the target class's probability when a class is asked for; then only
anchors whose most likely class is the target count); candidates are taken best first,
skipping one whose centre lies within `min_distance` view pixels of a kept one. No threshold by
default: the detector always returns its best candidate, as the seed selects "the best grasp
among all anchor box candidates".

Loss (`anchor_loss`): sigmoid focal loss on ``tz`` over every anchor (α 0.25, γ 2, summed and
divided by the number of positives, as RetinaNet), and on the positives: L1 of ``σ(tx), σ(ty)``
against their targets (cell units), smooth L1 on ``tw, th``, cross-entropy of the angle
class, smooth L1 of the class's residual and cross-entropy of the object class; each term a
mean over the positives, summed with weight 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from semgrasp.core.errors import SemgraspError

MAX_LOG_SCALE = 4.0  # |tw|, |th| beyond this are clipped when decoding (e^4 ≈ 55× the anchor)


@dataclass(frozen=True)
class AnchorGrid:
    """The grid a one-stage grasp detector predicts on (module docstring)."""

    stride: int
    sizes: tuple[tuple[float, float], ...]  # (opening, jaw) per size anchor, view pixels
    orientations: int
    num_classes: int = 0

    def __post_init__(self) -> None:
        if self.stride < 1:
            raise SemgraspError(f"anchor stride must be ≥ 1, got {self.stride}")
        if self.orientations < 1:
            raise SemgraspError(f"orientations must be ≥ 1, got {self.orientations}")
        if not self.sizes or any(len(s) != 2 or min(s) <= 0 for s in self.sizes):
            raise SemgraspError(f"anchor sizes must be positive (opening, jaw) pairs: {self.sizes}")

    @property
    def anchors(self) -> int:
        return len(self.sizes)

    @property
    def channels(self) -> int:
        """Output channels per anchor: tx ty tw th tz, K angle logits, K residuals, C classes."""
        return 5 + 2 * self.orientations + self.num_classes

    def cells(self, size: int) -> int:
        """Cells per side of an `size`² view."""
        return math.ceil(int(size) / self.stride)

    def angle_centres(self) -> np.ndarray:
        """(K,) the orientation classes' centre angles, radians, increasing from near −π/2."""
        step = math.pi / self.orientations
        return -math.pi / 2 + (np.arange(self.orientations) + 0.5) * step


def grid_from_options(options: Mapping, num_classes: int = 0) -> AnchorGrid:
    """The `AnchorGrid` of REM builder options ``stride``, ``anchor_sizes``, ``orientations``."""
    sizes = options.get("anchor_sizes")
    if isinstance(sizes, str) or sizes is None:
        raise SemgraspError(
            f"model.options.anchor_sizes: {sizes!r} must be resolved to (opening, jaw) pairs "
            "(the grasp task turns 'auto' into sizes from the training grasps)"
        )
    return AnchorGrid(
        stride=int(options["stride"]),
        sizes=tuple((float(w), float(h)) for w, h in sizes),
        orientations=int(options["orientations"]),
        num_classes=int(num_classes),
    )


def anchor_sizes_from_grasps(grasps: np.ndarray, count: int) -> list[list[float]]:
    """`count` (opening, jaw) anchors from (N, 5) view-pixel grasps: sorted by opening, split
    into `count` equal groups, each group's median (opening, jaw), rounded to 0.01 px."""
    g = np.asarray(grasps, dtype=np.float64).reshape(-1, 5)
    g = g[np.all(np.isfinite(g), axis=1) & (g[:, 3] > 0) & (g[:, 4] > 0)]
    if len(g) < count:
        raise SemgraspError(f"{len(g)} training grasps cannot give {count} anchor sizes")
    ordered = g[np.argsort(g[:, 3], kind="stable")]
    groups = np.array_split(ordered, count)
    return [
        [round(float(np.median(p[:, 3])), 2), round(float(np.median(p[:, 4])), 2)] for p in groups
    ]


def _size_iou(sizes: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """(M, A) IoU of centred axis-aligned boxes (opening × jaw) against the anchors."""
    inter = np.minimum(sizes[:, None, 0], anchors[None, :, 0]) * np.minimum(
        sizes[:, None, 1], anchors[None, :, 1]
    )
    union = sizes[:, None, 0] * sizes[:, None, 1] + anchors[None, :, 0] * anchors[None, :, 1]
    return inter / (union - inter)


def encode_grasps(
    grid: AnchorGrid, grasps: np.ndarray, classes: np.ndarray | None, size: int
) -> dict[str, np.ndarray]:
    """Targets of (M, 5) view-pixel `grasps` (object class ids `classes`, (M,) int) on the
    `size`² view: a dict of arrays shaped ``(A, G, G)`` (``(A, 2, G, G)`` for ``xy`` and
    ``wh``): ``score`` 0/1, ``xy`` in [0, 1), ``wh`` log ratios, ``angle`` class (int64),
    ``residual`` in [−½, ½), ``cls`` (int64; 0 where no grasp or no class)."""
    g = np.asarray(grasps, dtype=np.float64).reshape(-1, 5)
    cls_ids = np.zeros(len(g), np.int64) if classes is None else np.asarray(classes, np.int64)
    if len(cls_ids) != len(g):
        raise SemgraspError(f"{len(cls_ids)} classes for {len(g)} grasps")
    n, a, k = grid.cells(size), grid.anchors, grid.orientations
    out = {
        "score": np.zeros((a, n, n), np.float32),
        "xy": np.zeros((a, 2, n, n), np.float32),
        "wh": np.zeros((a, 2, n, n), np.float32),
        "angle": np.zeros((a, n, n), np.int64),
        "residual": np.zeros((a, n, n), np.float32),
        "cls": np.zeros((a, n, n), np.int64),
    }
    keep = (
        np.all(np.isfinite(g), axis=1)
        & (g[:, 3] > 0)
        & (g[:, 4] > 0)
        & (g[:, 0] >= -0.5)
        & (g[:, 0] < size - 0.5)
        & (g[:, 1] >= -0.5)
        & (g[:, 1] < size - 0.5)
    )
    g, cls_ids = g[keep], cls_ids[keep]
    if not len(g):
        return out
    u = (g[:, 0] + 0.5) / grid.stride
    v = (g[:, 1] + 0.5) / grid.stride
    col, row = np.floor(u).astype(int), np.floor(v).astype(int)
    anchors = np.asarray(grid.sizes, dtype=np.float64)
    best = np.argmax(_size_iou(g[:, 3:5], anchors), axis=1)
    step = math.pi / k
    wrapped = (g[:, 2] + math.pi / 2) % math.pi - math.pi / 2
    angle_class = np.clip(np.floor((wrapped + math.pi / 2) / step).astype(int), 0, k - 1)
    residual = (wrapped - grid.angle_centres()[angle_class]) / step
    off_centre = (u - col - 0.5) ** 2 + (v - row - 0.5) ** 2
    for m in np.argsort(-off_centre, kind="stable"):  # nearest the cell centre written last
        at = (best[m], row[m], col[m])
        out["score"][at] = 1.0
        out["xy"][best[m], :, row[m], col[m]] = (u[m] - col[m], v[m] - row[m])
        out["wh"][best[m], :, row[m], col[m]] = np.log(g[m, 3:5] / anchors[best[m]])
        out["angle"][at] = angle_class[m]
        out["residual"][at] = residual[m]
        out["cls"][at] = cls_ids[m]
    return out


def _split(grid: AnchorGrid, outputs):
    """Raw N×A×channels×G×G outputs into their parts (module docstring)."""
    k = grid.orientations
    return {
        "xy": outputs[:, :, 0:2],
        "wh": outputs[:, :, 2:4],
        "score": outputs[:, :, 4],
        "angle": outputs[:, :, 5 : 5 + k],
        "residual": outputs[:, :, 5 + k : 5 + 2 * k],
        "cls": outputs[:, :, 5 + 2 * k :],
    }


def decode_fields(grid: AnchorGrid, outputs) -> list[dict[str, np.ndarray]]:
    """Per item, the decoded fields of raw N×A×channels×G×G `outputs` (a torch tensor), in the
    layout of `encode_grasps` (``score`` a probability; ``cls`` N/A: ``cls_prob`` (A, C, G, G)
    holds the class probabilities when C > 0)."""
    import torch

    parts = _split(grid, outputs.detach().float())
    angle_class = parts["angle"].argmax(dim=2)  # N×A×G×G
    residual = torch.gather(parts["residual"], 2, angle_class.unsqueeze(2)).squeeze(2)
    fields = {
        "score": torch.sigmoid(parts["score"]),
        "xy": torch.sigmoid(parts["xy"]),
        "wh": parts["wh"].clamp(-MAX_LOG_SCALE, MAX_LOG_SCALE),
        "angle": angle_class,
        "residual": residual,
    }
    if grid.num_classes:
        fields["cls_prob"] = torch.softmax(parts["cls"], dim=2)
    arrays = {key: value.cpu().numpy() for key, value in fields.items()}
    return [{key: value[n] for key, value in arrays.items()} for n in range(outputs.shape[0])]


def grasps_from_fields(
    grid: AnchorGrid,
    fields: Mapping[str, np.ndarray],
    *,
    top_k: int = 1,
    target_class: int | None = None,
    keep: np.ndarray | None = None,
    min_distance: float | None = None,
    threshold: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The best `top_k` grasps (K, 5, view pixels) and scores of one item's fields (module
    docstring). `target_class`: only anchors whose most likely class it is, scored
    ``σ(tz) · p(class)``. `keep`: an S×S bool view mask; candidates centred off it are
    dropped. `min_distance` (default: the stride) between kept centres, view pixels."""
    score = np.asarray(fields["score"], dtype=np.float64)
    a, n, _ = score.shape
    if target_class is not None:
        if "cls_prob" in fields:
            probs = np.asarray(fields["cls_prob"], dtype=np.float64)  # A×C×G×G
            if not 0 <= target_class < probs.shape[1]:
                raise SemgraspError(f"class {target_class} is not one of {probs.shape[1]}")
            score = np.where(
                probs.argmax(axis=1) == target_class, score * probs[:, target_class], 0.0
            )
        else:  # targets: the assigned class
            score = np.where(np.asarray(fields["cls"]) == target_class, score, 0.0)
    rows, cols = np.mgrid[0:n, 0:n]
    xy = np.asarray(fields["xy"], dtype=np.float64)
    cx = (cols[None] + xy[:, 0]) * grid.stride - 0.5
    cy = (rows[None] + xy[:, 1]) * grid.stride - 0.5
    anchors = np.asarray(grid.sizes, dtype=np.float64)
    wh = np.exp(np.asarray(fields["wh"], dtype=np.float64)) * anchors[:, :, None, None]
    angle_class = np.asarray(fields["angle"], dtype=np.int64)
    theta = grid.angle_centres()[angle_class] + np.asarray(fields["residual"], dtype=np.float64) * (
        math.pi / grid.orientations
    )
    theta = (theta + math.pi / 2) % math.pi - math.pi / 2
    candidates = np.stack([cx, cy, theta, wh[:, 0], wh[:, 1]], axis=-1).reshape(-1, 5)
    scores = score.reshape(-1)
    valid = scores > threshold
    if keep is not None:
        keep = np.asarray(keep, bool)
        px = np.clip(np.rint(candidates[:, 0]).astype(int), 0, keep.shape[1] - 1)
        py = np.clip(np.rint(candidates[:, 1]).astype(int), 0, keep.shape[0] - 1)
        valid &= keep[py, px]
    order = [i for i in np.argsort(-scores, kind="stable") if valid[i]]
    spacing = float(grid.stride if min_distance is None else min_distance)
    chosen: list[int] = []
    for i in order:
        if len(chosen) == top_k:
            break
        if chosen:
            gaps = np.hypot(*(candidates[chosen, :2] - candidates[i, :2]).T)
            if np.any(gaps < spacing):
                continue
        chosen.append(i)
    return candidates[chosen], scores[chosen]


def decode_anchor_outputs(
    grid: AnchorGrid, outputs, *, top_k: int = 1, target_class: int | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per item of raw N×A×channels×G×G `outputs`, (grasps (K, 5) view pixels, scores)."""
    return [
        grasps_from_fields(grid, fields, top_k=top_k, target_class=target_class)
        for fields in decode_fields(grid, outputs)
    ]


def anchor_loss(grid: AnchorGrid, outputs, targets: Mapping[str, object]):
    """The detection loss of raw N×A×channels×G×G `outputs` against batched `encode_grasps`
    targets (module docstring); a scalar tensor."""
    import torch
    import torch.nn.functional as F
    from torchvision.ops import sigmoid_focal_loss

    parts = _split(grid, outputs.float())
    positive = targets["score"] > 0.5  # N×A×G×G
    count = positive.sum().clamp(min=1).float()
    loss = sigmoid_focal_loss(parts["score"], targets["score"], reduction="sum") / count
    if not positive.any():
        return loss

    def at_positives(tensor):  # N×A×c×G×G → P×c
        return tensor.permute(0, 1, 3, 4, 2)[positive]

    loss = loss + F.l1_loss(torch.sigmoid(at_positives(parts["xy"])), at_positives(targets["xy"]))
    loss = loss + F.smooth_l1_loss(at_positives(parts["wh"]), at_positives(targets["wh"]))
    angle_class = targets["angle"][positive]
    loss = loss + F.cross_entropy(at_positives(parts["angle"]), angle_class)
    residual = at_positives(parts["residual"]).gather(1, angle_class[:, None]).squeeze(1)
    loss = loss + F.smooth_l1_loss(residual, targets["residual"][positive])
    if grid.num_classes:
        loss = loss + F.cross_entropy(at_positives(parts["cls"]), targets["cls"][positive])
    return loss

"""Score grasp predictions given as files (any model's) against a dataset with the rectangle metric.

Prediction files, matched to ground-truth images by stem:

* ``json``: one file ``{"<stem>": {"grasps": [[cx, cy, theta, opening, jaw], ...],
  "scores": [...]}}`` (pixels, radians, docs/conventions.md; ``scores`` optional, higher is
  better; a bare list of grasps is accepted too);
* ``cornell``: a folder of Cornell rectangle files ``<stem>cpos.txt`` (or ``<stem>.txt``);
* ``jacquard``: a folder of ``<stem>_grasps.txt`` (or ``<stem>.txt``) in ``x;y;theta;w;h``.

Text files carry no scores: their order is the rank (first line = best). An image of the
split without a prediction file counts as wrong and is listed under ``missing``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError

PREDICTION_FORMATS = ("json", "cornell", "jacquard")
_TEXT_SUFFIXES = {"cornell": "cpos.txt", "jacquard": "_grasps.txt"}

Prediction = tuple[np.ndarray, "np.ndarray | None"]


def _json_predictions(path: Path) -> dict[str, Prediction]:
    from semgrasp.datasets.sample import as_grasps

    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"cannot read predictions ({error})") from None
    if not isinstance(document, dict):
        raise DataError(path, None, "expected an object {stem: {grasps, scores}}")
    result: dict[str, Prediction] = {}
    for stem, entry in document.items():
        if isinstance(entry, list):
            entry = {"grasps": entry}
        if not isinstance(entry, dict) or "grasps" not in entry:
            raise DataError(path, stem, "expected {'grasps': [[cx, cy, theta, opening, jaw]...]}")
        grasps = as_grasps(entry["grasps"], file=str(path), field_name=f"{stem}.grasps")
        scores = entry.get("scores")
        if scores is not None:
            scores = np.asarray(scores, dtype=np.float64).reshape(-1)
            if scores.shape[0] != grasps.shape[0]:
                raise DataError(
                    path, f"{stem}.scores", f"{scores.shape[0]} scores for {len(grasps)} grasps"
                )
        result[str(stem)] = (grasps, scores)
    return result


def read_predictions(path: str | os.PathLike[str], fmt: str = "json") -> dict[str, Prediction]:
    """{stem: (grasps (N, 5), scores (N,) or None)} from prediction files (module docstring)."""
    path = Path(path)
    if fmt not in PREDICTION_FORMATS:
        raise DataError(None, "format", f"must be one of {', '.join(PREDICTION_FORMATS)}")
    if fmt == "json":
        return _json_predictions(path)
    if not path.is_dir():
        raise DataError(path, None, f"{fmt} predictions are a folder of text files")
    if fmt == "cornell":
        from semgrasp.datasets.cornell import read_rectangles as read
    else:
        from semgrasp.datasets.jacquard import read_jacquard_grasps as read
    specific = _TEXT_SUFFIXES[fmt]
    found: dict[str, tuple[bool, Path]] = {}
    for file in sorted(path.rglob("*.txt")):
        if fmt == "cornell" and file.name.endswith("cneg.txt"):
            continue  # negatives are not predictions
        own = file.name.endswith(specific)
        stem = file.name[: -len(specific if own else ".txt")]
        if stem and (stem not in found or (own and not found[stem][0])):
            found[stem] = (own, file)  # <stem><suffix> wins over a plain <stem>.txt
    return {stem: (read(file), None) for stem, (_, file) in sorted(found.items())}


def score_predictions(
    predictions: dict[str, Prediction],
    ground_truth: Iterable[tuple[str, np.ndarray]],
    metric: Any,
) -> dict[str, Any]:
    """Update `metric` (a `RectangleMetric`) image by image; returns what was missing / extra.

    `ground_truth` yields ``(stem, gt grasps (M, 5))`` for the images to score.
    """
    from semgrasp.grasps.geometry import grasp_array

    seen, missing = set(), []
    for stem, gt in ground_truth:
        seen.add(stem)
        pred, scores = predictions.get(stem, (None, None))
        if pred is None:
            missing.append(stem)
            pred = grasp_array(None)
        metric.update(pred, scores, gt, image_id=stem)
    return {"missing": missing, "unmatched": sorted(set(predictions) - seen)}

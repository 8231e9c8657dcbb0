"""The report's figures as PNG bytes (matplotlib, Agg): per-class IoU, confusion matrices,
accuracy against latency, success rates with their intervals. Our rows only.

A record of more than `MAX_PLOT_CLASSES` classes gets no per-class or confusion figure (the
figure would be too large to draw); labels longer than `MAX_LABEL` characters are cut.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.errors import DataError
from semgrasp.eval.leaderboard import Leaderboard, LoadedRecord, is_missing
from semgrasp.eval.record_metrics import checked, field, number, per_class

MAX_PLOT_CLASSES = 100
MAX_LABEL = 80


@dataclass(frozen=True)
class Plot:
    name: str  # file name stem, e.g. "01_class_iou_seg_eval-val"
    title: str
    png: bytes


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(figure: Any) -> bytes:
    plt = _pyplot()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90, bbox_inches="tight", metadata={"Software": None})
    plt.close(figure)
    return buffer.getvalue()


def _clip(text: str) -> str:
    """`text` cut to `MAX_LABEL` characters (a label matplotlib can lay out)."""
    return text if len(text) <= MAX_LABEL else text[: MAX_LABEL - 1] + "…"


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "_" for c in text)
    return keep.strip("_")[:60] or "plot"


def class_iou_figure(names: list[str], values: list[float | None], title: str) -> Any:
    """Bars of per-class IoU (%); classes excluded from scoring (None) are marked, not 0."""
    plt = _pyplot()
    heights = [0.0 if v is None else 100.0 * v for v in values]
    figure, axes = plt.subplots(figsize=(max(4.0, 0.4 * len(names) + 2), 3.2))
    bars = axes.bar(range(len(names)), heights, color="#3b75af")
    for bar, value in zip(bars, values, strict=True):
        if value is None:
            bar.set_hatch("//")
            bar.set_facecolor("none")
            axes.text(bar.get_x() + bar.get_width() / 2, 1, "n/a", ha="center", fontsize=7)
    axes.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=8)
    axes.set_ylim(0, 100)
    axes.set_ylabel("IoU %")
    axes.set_title(_clip(title), fontsize=9)
    figure.tight_layout()
    return figure


def _scatter(points: list[tuple[str, float, float]], xlabel: str, ylabel: str, title: str):
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6.0, 4.0))
    for label, x, y in points:
        axes.scatter([x], [100.0 * y])
        axes.annotate(
            _clip(label), (x, 100.0 * y), fontsize=7, xytext=(4, 4), textcoords="offset points"
        )
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    axes.set_title(title, fontsize=9)
    axes.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _short_label(row: dict[str, Any]) -> str:
    protocol = str(row.get("protocol", ""))
    where = "sim" if protocol.startswith("SAPIEN") else "images" if protocol else ""
    return f"{row['method']} [{where}]" if where else str(row["method"])


def intervals_figure(rows: list[tuple[str, float, list[float]]], title: str) -> Any:
    """Success rates (%) with their 95 % intervals as horizontal error bars."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7.0, 0.35 * len(rows) + 1.5))
    y = np.arange(len(rows))
    rates = np.array([100.0 * r for _, r, _ in rows])
    low = np.array([100.0 * ci[0] for *_, ci in rows])
    high = np.array([100.0 * ci[1] for *_, ci in rows])
    # a rate outside its interval (a broken record) gets no bar on that side
    below, above = np.maximum(rates - low, 0), np.maximum(high - rates, 0)
    axes.errorbar(rates, y, xerr=[below, above], fmt="o", capsize=3)
    axes.set_yticks(y, [_clip(label) for label, *_ in rows], fontsize=7)
    axes.set_xlim(0, 100)
    axes.set_xlabel("success % (95 % Wilson interval)")
    axes.invert_yaxis()
    axes.set_title(title, fontsize=9)
    axes.grid(axis="x", alpha=0.3)
    figure.tight_layout()
    return figure


def _confusion(matrix: list[Any], classes: int, source: str) -> np.ndarray:
    """An ``eval.seg`` record's ``confusion`` as a square array of counts, one row per class
    of its ``per_class`` when it has any."""
    side = len(matrix)
    rows = [checked(row, list, source, f"confusion.{r}") for r, row in enumerate(matrix)]
    if any(len(row) != side for row in rows) or (classes and side != classes):
        shape = f"{side} rows of {sorted({len(row) for row in rows})} counts"
        reason = f"expected a square matrix of {classes or side} classes, got {shape}"
        raise DataError(source, "confusion", reason)
    counts = [
        [number(v, source, f"confusion.{r}.{c}") for c, v in enumerate(row)]
        for r, row in enumerate(rows)
    ]
    return np.array(counts, dtype=np.float64).reshape(side, side)


def _class_figures(item: LoadedRecord) -> list[tuple[str, str, Any]]:
    """The per-class IoU bars and the confusion matrix of an ``eval.seg`` record; none for
    more than `MAX_PLOT_CLASSES` classes."""
    from semgrasp.eval.segmentation_plot import confusion_figure

    source = str(item.path)
    listed = field(item.record, "per_class", source, list, default=[])
    matrix = field(item.record, "confusion", source, list, default=[])
    if max(len(listed), len(matrix)) > MAX_PLOT_CLASSES:
        return []
    classes = per_class(item.record, source) if listed else []
    names = [_clip(str(c.get("name"))) for c in classes]
    figures = []
    if classes:
        ious = [number(c.get("iou"), source, f"per_class.{k}.iou") for k, c in enumerate(classes)]
        title = f"per-class IoU: {item.label}"
        figures.append((f"class_iou_{item.label}", title, class_iou_figure(names, ious, title)))
    if matrix:
        figures.append(
            (
                f"confusion_{item.label}",
                f"confusion matrix: {item.label}",
                confusion_figure(
                    _confusion(matrix, len(classes), source),
                    names or [str(k) for k in range(len(matrix))],
                    _clip(item.label),
                ),
            )
        )
    return figures


def report_plots(board: Leaderboard) -> list[Plot]:
    """Every figure the records allow, in a fixed order."""
    figures = [
        figure
        for item in board.used
        if item.record["kind"] == "eval.seg"
        for figure in _class_figures(item)
    ]
    tables = {t.key: t for t in board.tables}
    seg_points = [
        (r["method"], r["fps"], r["miou"])
        for r in tables["segmentation"].rows
        if not is_missing(r.get("fps")) and not is_missing(r.get("miou"))
    ]
    if seg_points:
        figures.append(
            (
                "miou_vs_fps",
                "MIoU against speed",
                _scatter(seg_points, "FPS (network)", "MIoU %", "segmentation: MIoU vs FPS"),
            )
        )
    grasp_points = []
    for row in tables["grasp"].rows:
        for key, name in (("iw", "IW"), ("ow", "OW"), ("other", "")):
            if not is_missing(row.get(key)) and not is_missing(row.get("end_to_end_ms")):
                label = f"{row['method']} {name}".strip()
                grasp_points.append((label, row["end_to_end_ms"], row[key]))
    for row in tables["task_grasp"].rows:
        if not is_missing(row.get("success_rate")) and not is_missing(row.get("detection_s")):
            grasp_points.append((row["method"], 1000.0 * row["detection_s"], row["success_rate"]))
    if grasp_points:
        figures.append(
            (
                "accuracy_vs_latency",
                "grasp accuracy against latency",
                _scatter(
                    grasp_points,
                    "latency per image (ms): end to end / detection time",
                    "accuracy or success %",
                    "grasping: accuracy vs latency",
                ),
            )
        )
    for key in ("task_grasp", "viewpoint"):
        rows = [
            (_short_label(r), r["success_rate"], r["ci"])
            for r in tables[key].rows
            if not is_missing(r.get("success_rate")) and r.get("ci")
        ]
        if rows:
            title = f"{tables[key].title}: success with 95 % interval"
            figures.append((f"success_{key}", title, intervals_figure(rows, title)))
    return [
        Plot(f"{k + 1:02d}_{_slug(name)}", title, _png(figure))
        for k, (name, title, figure) in enumerate(figures)
    ]

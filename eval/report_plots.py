"""The report's figures as PNG bytes (matplotlib, Agg): per-class IoU, confusion matrices,
accuracy against latency, success rates with their intervals. Our rows only."""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.eval.leaderboard import Leaderboard, is_missing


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


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "_" for c in text)
    return keep.strip("_")[:60] or "plot"


def class_iou_figure(per_class: list[dict[str, Any]], title: str) -> Any:
    """Bars of per-class IoU (%); classes excluded from scoring (null) are marked, not 0."""
    plt = _pyplot()
    names = [str(c.get("name")) for c in per_class]
    values = [c.get("iou") for c in per_class]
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
    axes.set_title(title, fontsize=9)
    figure.tight_layout()
    return figure


def _scatter(points: list[tuple[str, float, float]], xlabel: str, ylabel: str, title: str):
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6.0, 4.0))
    for label, x, y in points:
        axes.scatter([x], [100.0 * y])
        axes.annotate(label, (x, 100.0 * y), fontsize=7, xytext=(4, 4), textcoords="offset points")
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
    axes.errorbar(rates, y, xerr=[rates - low, high - rates], fmt="o", capsize=3)
    axes.set_yticks(y, [label for label, *_ in rows], fontsize=7)
    axes.set_xlim(0, 100)
    axes.set_xlabel("success % (95 % Wilson interval)")
    axes.invert_yaxis()
    axes.set_title(title, fontsize=9)
    axes.grid(axis="x", alpha=0.3)
    figure.tight_layout()
    return figure


def report_plots(board: Leaderboard) -> list[Plot]:
    """Every figure the records allow, in a fixed order."""
    from semgrasp.eval.segmentation_plot import confusion_figure

    figures: list[tuple[str, str, Any]] = []
    for item in board.used:
        if item.record["kind"] != "eval.seg":
            continue
        per_class = item.record.get("per_class") or []
        if per_class:
            title = f"per-class IoU: {item.label}"
            figures.append((f"class_iou_{item.label}", title, class_iou_figure(per_class, title)))
        confusion = item.record.get("confusion")
        if confusion:
            names = [str(c.get("name")) for c in per_class] or [
                str(k) for k in range(len(confusion))
            ]
            figures.append(
                (
                    f"confusion_{item.label}",
                    f"confusion matrix: {item.label}",
                    confusion_figure(np.asarray(confusion), names, item.label),
                )
            )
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

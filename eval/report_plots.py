"""The report's figures as PNG bytes (matplotlib, Agg): per-class IoU, confusion matrices,
accuracy against latency, success rates with their intervals. Our rows only, named as the
tables name them (distinct within a table).

Scatter plots name their points in a legend (never printed beside the point, where labels
overprint one another), put protocols that do not compare in panels of their own, and start
both axes at 0 with percentages up to 100, so a gap is drawn at its true size.

A record of more than `MAX_PLOT_CLASSES` classes gets no per-class or confusion figure (the
figure would be too large to draw); labels longer than `MAX_LABEL` characters are cut.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError
from semgrasp.datasets.visualise import fit_figure
from semgrasp.eval.leaderboard import Leaderboard, is_missing
from semgrasp.eval.record_metrics import checked, field, number, per_class
from semgrasp.eval.result_rows import LoadedRecord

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
    figure, axes = plt.subplots(figsize=(max(4.0, 0.4 * len(names) + 2), 3.2), layout="constrained")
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
    return fit_figure(figure)


# ten colours × four markers: forty points that a legend tells apart
_COLOURS = [f"C{k}" for k in range(10)]
_MARKERS = ["o", "s", "^", "D"]


Panel = tuple[str, str, str, list[tuple[str, float, float]]]


def scatter_figure(panels: list[Panel]) -> Any:
    """One panel per (title, x label, y label, [(label, x, y fraction)]), stacked: every
    point its own colour
    and marker, named in a legend beside its panel (no label is printed on the plot, so none
    can cover another). Both axes start at 0, y (percent) ends at 100: a gap between two
    points is shown at its true size."""
    plt = _pyplot()
    heights = [max(2.6, 0.19 * len(points) + 0.6) for *_, points in panels]
    figure, axes_list = plt.subplots(
        len(panels),
        1,
        # the axes keep about 3.5 in beside a legend of the longest label (7 pt: ~0.06 in a
        # character)
        figsize=(3.9 + 0.06 * max(len(_clip(p[0])) for *_, ps in panels for p in ps), sum(heights)),
        squeeze=False,
        height_ratios=heights,
        layout="constrained",  # makes room for the legends beside the panels
    )
    for axes, (title, xlabel, ylabel, points) in zip(axes_list[:, 0], panels, strict=True):
        for k, (label, x, y) in enumerate(points):
            axes.scatter(
                [x],
                [100.0 * y],
                color=_COLOURS[k % len(_COLOURS)],
                marker=_MARKERS[(k // len(_COLOURS)) % len(_MARKERS)],
                label=_clip(label),
                zorder=3,
            )
        right = max(x for _, x, _ in points)
        # a margin of 3 % beyond 0 and 100 so a point at either end is drawn whole
        axes.set_xlim(-0.03 * right if right > 0 else 0, 1.1 * right if right > 0 else 1)
        axes.set_ylim(-3, 103)
        axes.set_yticks(range(0, 101, 20))
        axes.set_xlabel(xlabel, fontsize=8)
        axes.set_ylabel(ylabel, fontsize=8)
        axes.set_title(title, fontsize=9)
        axes.grid(alpha=0.3)
        axes.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=7, frameon=False)
    return fit_figure(figure)


def _protocol(row: dict[str, Any]) -> str:
    """``sim`` / ``images`` for a task-grasp row, from its protocol text."""
    return "sim" if str(row.get("protocol", "")).startswith("SAPIEN") else "images"


def intervals_figure(rows: list[tuple[str, float, list[float]]], title: str) -> Any:
    """Success rates (%) with their 95 % intervals as horizontal error bars."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7.0, 0.35 * len(rows) + 1.5), layout="constrained")
    y = np.arange(len(rows))
    rates = np.array([100.0 * r for _, r, _ in rows])
    low = np.array([100.0 * ci[0] for *_, ci in rows])
    high = np.array([100.0 * ci[1] for *_, ci in rows])
    # a rate outside its interval (a broken record) gets no bar on that side
    below, above = np.maximum(rates - low, 0), np.maximum(high - rates, 0)
    axes.errorbar(rates, y, xerr=[below, above], fmt="o", capsize=3)
    axes.set_yticks(y, [_clip(label) for label, *_ in rows], fontsize=7)
    axes.set_xlim(-3, 103)  # a rate of 0 or 100 drawn whole
    axes.set_xticks(range(0, 101, 20))
    axes.set_xlabel("success % (95 % Wilson interval)")
    axes.invert_yaxis()
    axes.set_title(title, fontsize=9)
    axes.grid(axis="x", alpha=0.3)
    return fit_figure(figure)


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


def _class_figures(item: LoadedRecord, name: str) -> list[tuple[str, str, Callable[[], Any]]]:
    """The per-class IoU bars and the confusion matrix of an ``eval.seg`` record, titled with
    its row's `name`; none for more than `MAX_PLOT_CLASSES` classes."""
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
        title = f"per-class IoU: {name}"
        figures.append((f"class_iou_{name}", title, partial(class_iou_figure, names, ious, title)))
    if matrix:
        figures.append(
            (
                f"confusion_{name}",
                f"confusion matrix: {name}",
                partial(
                    confusion_figure,
                    _confusion(matrix, len(classes), source),
                    names or [str(k) for k in range(len(matrix))],
                    _clip(name),
                ),
            )
        )
    return figures


def report_figures(board: Leaderboard) -> list[tuple[str, str, Callable[[], Any]]]:
    """(name, title, draw) of every figure the records allow, in a fixed order: ``draw()``
    makes the matplotlib figure (the caller closes it), so that only one is open at a time
    however many records there are."""
    tables = {t.key: t for t in board.tables}
    names = {row["record"]: row["method"] for row in tables["segmentation"].rows}
    figures = [
        figure
        for item in board.used
        if item.record["kind"] == "eval.seg"
        for figure in _class_figures(item, names.get(item.label, item.label))
    ]
    seg_points = [
        (r["method"], r["fps"], r["miou"])
        for r in tables["segmentation"].rows
        if not is_missing(r.get("fps")) and not is_missing(r.get("miou"))
    ]
    if seg_points:
        figures.append(
            (
                "miou_vs_fps",
                "segmentation: MIoU against network FPS (axes from 0)",
                partial(
                    scatter_figure,
                    [
                        (
                            "segmentation: MIoU vs speed",
                            "FPS (network, from bench model)",
                            "MIoU %",
                            seg_points,
                        )
                    ],
                ),
            )
        )
    grasp_points = []
    for row in tables["grasp"].rows:
        for key, name in (("iw", "IW"), ("ow", "OW"), ("other", "")):
            if not is_missing(row.get(key)) and not is_missing(row.get("end_to_end_ms")):
                label = f"{row['method']} {name}".strip()
                grasp_points.append((label, row["end_to_end_ms"], row[key]))
    task_points: dict[str, list[tuple[str, float, float]]] = {"images": [], "sim": []}
    for row in tables["task_grasp"].rows:
        if not is_missing(row.get("success_rate")) and not is_missing(row.get("detection_s")):
            task_points[_protocol(row)].append(
                (row["method"], 1000.0 * row["detection_s"], row["success_rate"])
            )
    panels: list[Panel] = [
        panel
        for panel in (
            (
                "grasp detection (rectangle metric)",
                "end-to-end ms per image",
                "accuracy %",
                grasp_points,
            ),
            (
                "task-oriented image queries (rectangle metric)",
                "median ms per query",
                "accuracy %",
                task_points["images"],
            ),
            (
                "SAPIEN grasp trials",
                "mean detection ms per trial",
                "success %",
                task_points["sim"],
            ),
        )
        if panel[-1]
    ]
    if panels:
        figures.append(
            (
                "accuracy_vs_latency",
                "grasping: accuracy against latency, one panel per protocol (axes from 0)",
                partial(scatter_figure, panels),
            )
        )
    for key in ("task_grasp", "viewpoint"):
        rows = [
            (f"{r['method']} [{_protocol(r)}]" if key == "task_grasp" else r["method"],)
            + (r["success_rate"], r["ci"])
            for r in tables[key].rows
            if not is_missing(r.get("success_rate")) and r.get("ci")
        ]
        if rows:
            title = f"{tables[key].title}: success with 95 % interval"
            figures.append((f"success_{key}", title, partial(intervals_figure, rows, title)))
    return figures


def report_plots(board: Leaderboard) -> list[Plot]:
    """Every figure of `report_figures` as PNG, named ``NN_<name>``."""
    return [
        Plot(f"{k + 1:02d}_{_slug(name)}", title, _png(draw()))
        for k, (name, title, draw) in enumerate(report_figures(board))
    ]

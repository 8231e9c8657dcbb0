"""A confusion-matrix plot for segmentation results (rows = truth, normalised per row)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_path


def plot_confusion(
    confusion: np.ndarray, class_names: Sequence[str], path: str | os.PathLike[str]
) -> None:
    """Write a PNG heat map of the row-normalised confusion matrix (recall per true class)."""
    figure = confusion_figure(confusion, class_names)
    import matplotlib.pyplot as plt

    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=100)
    plt.close(figure)


def confusion_figure(confusion: np.ndarray, class_names: Sequence[str], title: str = "") -> Any:
    """A matplotlib figure of the row-normalised confusion matrix (the caller closes it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from semgrasp.datasets.visualise import fit_figure

    counts = np.asarray(confusion, dtype=np.float64)
    totals = counts.sum(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(totals > 0, counts / totals, np.nan)
    n = len(class_names)
    side = max(4.0, 0.45 * n + 2)
    figure, axes = plt.subplots(figsize=(side, side), layout="constrained")
    image = axes.imshow(share, vmin=0, vmax=1, cmap="viridis")
    axes.set_xticks(range(n), class_names, rotation=90)
    axes.set_yticks(range(n), class_names)
    axes.set_xlabel("predicted")
    axes.set_ylabel("true")
    axes.set_title(f"{title} confusion (row-normalised)".strip())
    if n <= 25:
        for row in range(n):
            for col in range(n):
                if np.isfinite(share[row, col]):
                    colour = "white" if share[row, col] < 0.5 else "black"
                    axes.text(
                        col,
                        row,
                        f"{share[row, col]:.2f}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color=colour,
                    )
    figure.colorbar(image, ax=axes, fraction=0.046, label="share of the true class's pixels")
    return fit_figure(figure)

"""Pictures of annotations: a sample's image, its class map and its grasps side by side.

Grasps are drawn as in the grasp literature: the rectangle in one colour with its two jaw
edges (the edges across the closing direction, Cornell's p1→p2 and p3→p0) thicker, so the
closing direction reads at a glance.

`sample_figure` is the annotated figure (``semgrasp synth --preview``): three titled panels
(image, class map, grasp labels), a legend naming the colour of every class present in the
class map (plus background) and one for the grasp colours, both below the panels so they
cover nothing. `new_figure`, `fit_figure` and `save_figure` are the matplotlib plumbing the
command figures share (an Agg canvas of its own, no pyplot state; grown until nothing is
cut; an atomic write).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from semgrasp.datasets.sample import BACKGROUND, IGNORE_INDEX, Sample
from semgrasp.datasets.voc import voc_colormap
from semgrasp.grasps.geometry import to_corners

if TYPE_CHECKING:
    from matplotlib.figure import Figure

GRASP_COLOUR = (255, 40, 40)
JAW_COLOUR = (40, 90, 255)
DPI = 100


def draw_grasps(image: np.ndarray, grasps: np.ndarray, *, thickness: int = 1) -> np.ndarray:
    """A copy of RGB `image` with (N, 5) `grasps` drawn on it."""
    canvas = np.ascontiguousarray(image.copy())
    for corners in to_corners(np.asarray(grasps, dtype=np.float64).reshape(-1, 5)):
        points = np.round(corners).astype(np.int32)
        cv2.polylines(canvas, [points], True, GRASP_COLOUR, thickness, cv2.LINE_AA)
        for start, end in ((1, 2), (3, 0)):
            cv2.line(
                canvas,
                tuple(map(int, points[start])),
                tuple(map(int, points[end])),
                JAW_COLOUR,
                thickness + 1,
                cv2.LINE_AA,
            )
    return canvas


def sample_panel(sample: Sample) -> np.ndarray:
    """Image | class map (VOC colours) | image with every positive grasp, side by side
    (bare pixels, no titles: `sample_figure` is the annotated figure)."""
    image = sample.load_image()
    classes = voc_colormap()[_semantic(sample)]
    grasps = draw_grasps(image, sample.all_grasps())
    return np.concatenate([image, classes, grasps], axis=1)


def new_figure(width: float, height: float) -> Figure:
    """A matplotlib figure of `width` × `height` inches on its own Agg canvas, laid out by
    matplotlib's constrained layout (titles, colour bars and legends kept apart)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def fit_figure(figure: Figure, *, pad: float = 0.05, rounds: int = 6) -> Figure:
    """Grow `figure` until everything it draws lies inside it, `pad` inches from the edge.

    The constrained layout shares out the space it is given, but an image panel keeps its
    aspect ratio, so a legend or title below a tall image can still end up past the figure's
    edge; the figure is drawn, measured and enlarged by what sticks out until nothing does.
    """
    for _ in range(rounds):
        figure.canvas.draw()
        tight = figure.get_tightbbox(figure.canvas.get_renderer())
        width, height = figure.get_size_inches()
        grow_x = max(0.0, pad - tight.x0) + max(0.0, tight.x1 + pad - width)
        grow_y = max(0.0, pad - tight.y0) + max(0.0, tight.y1 + pad - height)
        if grow_x < 0.01 and grow_y < 0.01:
            break
        figure.set_size_inches(width + grow_x, height + grow_y)
    return figure


def save_figure(figure: Figure, path: str | Path) -> None:
    """Write `figure` to the PNG `path` atomically."""
    from semgrasp.core.atomic import atomic_path

    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=DPI, format="png")


def class_legend_entries(semantic: np.ndarray, class_names: list[str]) -> list[tuple[str, tuple]]:
    """(name, RGB 0–1) of every label value in `semantic`, in label order, background always
    first; 255 is the ignored (void) value, an id with no name is named by its number."""
    palette = voc_colormap()
    present = set(np.unique(semantic).tolist()) | {0}
    entries = []
    for value in sorted(present):
        if value == 0:
            name = (
                "background" if not class_names or class_names[0] == BACKGROUND else class_names[0]
            )
        elif value == IGNORE_INDEX:
            name = "ignored (void)"
        elif value < len(class_names):
            name = class_names[value]
        else:
            name = f"class {value}"
        entries.append((name, tuple(float(c) / 255 for c in palette[value])))
    return entries


def grasp_legend_handles() -> list:
    """Legend handles of `draw_grasps`'s two colours."""
    from matplotlib.lines import Line2D

    return [
        Line2D([], [], color=np.divide(GRASP_COLOUR, 255), linewidth=1.5, label="grasp rectangle"),
        Line2D([], [], color=np.divide(JAW_COLOUR, 255), linewidth=3, label="jaw edges"),
    ]


def sample_figure(sample: Sample) -> Figure:
    """The titled figure of one sample: image | class map with its legend | grasp labels.

    The class legend lists the classes present in the class map (and background) by name with
    their VOC colour; the grasp legend explains the rectangle and jaw colours. Both lie below
    their panel. The panels are shown at about the image's own pixel size (at least 2.4 in
    wide, so a small image still leaves room for its legend).
    """
    from matplotlib.patches import Patch

    image = sample.load_image()
    semantic = _semantic(sample)
    grasps = sample.all_grasps()
    height, width = image.shape[:2]
    entries = class_legend_entries(semantic, list(sample.class_names))
    panel_width = max(width / DPI, 2.4)
    panel_height = panel_width * height / width
    columns = max(1, min(len(entries), int(panel_width // 1.05)))
    rows = -(-len(entries) // columns)
    figure = new_figure(3 * panel_width + 0.3, panel_height + 0.45 + 0.2 * rows)
    axes = figure.subplots(1, 3)
    axes[0].imshow(image)
    axes[0].set_title("image")
    axes[1].imshow(voc_colormap()[semantic], interpolation="nearest")
    axes[1].set_title("class map")
    axes[2].imshow(draw_grasps(image, grasps))
    axes[2].set_title(f"grasp labels ({len(grasps)})")
    for axis in axes:
        axis.set_axis_off()
    legend = dict(loc="upper center", bbox_to_anchor=(0.5, -0.01), frameon=False, fontsize=8)
    axes[1].legend(
        handles=[Patch(facecolor=c, edgecolor="0.6", label=name) for name, c in entries],
        ncol=columns,
        handlelength=1.2,
        columnspacing=0.8,
        handletextpad=0.4,
        **legend,
    )
    axes[2].legend(handles=grasp_legend_handles(), ncol=2, **legend)
    return fit_figure(figure)


def _semantic(sample: Sample) -> np.ndarray:
    return sample.semantic if sample.semantic is not None else sample.semantic_from_instances()

"""`semgrasp.datasets.visualise`: the annotated sample figure (synth --preview) reads: titled
panels, a legend naming every class of the class map, nothing overlapping or cut (#18)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from semgrasp.datasets.sample import BACKGROUND, Instance, Sample
from semgrasp.datasets.visualise import (
    class_legend_entries,
    sample_figure,
    sample_panel,
    save_figure,
)
from semgrasp.datasets.voc import voc_colormap
from tests.helpers.figure_checks import assert_readable

NAMES = [BACKGROUND, "can", "soap", "screwdriver", "tea_box"]


def _sample(height: int = 48, width: int = 64, *, classes=(1, 2)) -> Sample:
    y, x = np.mgrid[0:height, 0:width]
    image = np.stack([x * 4 % 256, y * 5 % 256, 0 * x + 120], -1).astype(np.uint8)
    instances = []
    for number, class_id in enumerate(classes):
        mask = np.zeros((height, width), bool)
        left, top = 2 + 9 * number, 8 + 4 * number
        mask[top : top + 12, left : left + 8] = True
        grasp = [left + 4.0, top + 6.0, 0.3 * number, 12.0, 6.0]
        instances.append(Instance(mask=mask, class_id=class_id, grasps=np.array([grasp])))
    return Sample(stem="s", image=image, instances=instances, class_names=list(NAMES))


def test_every_panel_is_titled_and_the_class_map_has_a_legend_of_the_classes_present():
    figure = sample_figure(_sample())
    titles = [axes.get_title() for axes in figure.axes]
    assert titles == ["image", "class map", "grasp labels (2)"]
    legend = figure.axes[1].get_legend()
    assert legend is not None
    assert [t.get_text() for t in legend.get_texts()] == ["background", "can", "soap"]
    palette = voc_colormap() / 255
    for patch, class_id in zip(legend.get_patches(), (0, 1, 2), strict=True):
        assert np.allclose(patch.get_facecolor()[:3], palette[class_id])
    grasps = figure.axes[2].get_legend()
    assert [t.get_text() for t in grasps.get_texts()] == ["grasp rectangle", "jaw edges"]
    assert_readable(figure)


@pytest.mark.parametrize("size", [(48, 64), (240, 320), (480, 640)])
def test_nothing_overlaps_or_is_cut_with_many_classes_at_any_size(size):
    figure = sample_figure(_sample(*size, classes=(1, 2, 3, 4, 3, 1)))
    texts = [t.get_text() for t in figure.axes[1].get_legend().get_texts()]
    assert texts == ["background", "can", "soap", "screwdriver", "tea_box"]
    assert_readable(figure)


def test_legend_names_the_ignore_value_and_unnamed_ids():
    semantic = np.array([[0, 1, 255], [7, 1, 0]], np.uint8)
    names = [name for name, _ in class_legend_entries(semantic, list(NAMES))]
    assert names == ["background", "can", "class 7", "ignored (void)"]
    # background is listed even where no pixel is background
    assert [n for n, _ in class_legend_entries(np.ones((2, 2), np.uint8), NAMES)][0] == "background"


def test_the_figure_is_written_as_a_png_and_the_bare_panel_stays(tmp_path):
    sample = _sample()
    save_figure(sample_figure(sample), tmp_path / "preview" / "s.png")
    with Image.open(tmp_path / "preview" / "s.png") as written:
        assert written.format == "PNG" and written.width > 3 * 64
    assert [p.name for p in (tmp_path / "preview").iterdir()] == ["s.png"]  # no temporary left
    assert sample_panel(sample).shape == (48, 3 * 64, 3)


def test_the_readability_check_catches_a_covering_legend_a_cut_title_and_overlaps():
    from semgrasp.datasets.visualise import new_figure

    def figure_with(**changes):
        figure = new_figure(3, 2)
        axes = figure.subplots()
        axes.imshow(np.zeros((4, 4)))
        axes.set_axis_off()
        axes.set_title(changes.get("title", "fine"))
        if changes.get("legend"):
            axes.plot([0, 1], [0, 1], label="inside")
            axes.legend(loc="center")
        if changes.get("twice"):
            figure.text(0.5, 0.5, "one")
            figure.text(0.5, 0.5, "two")
        return figure

    assert_readable(figure_with())
    for changes, message in (
        ({"legend": True}, "covers a panel"),
        ({"title": "a title far too long to fit in a figure three inches wide " * 2}, "cut"),
        ({"twice": True}, "overlaps"),
    ):
        with pytest.raises(AssertionError, match=message):
            assert_readable(figure_with(**changes))

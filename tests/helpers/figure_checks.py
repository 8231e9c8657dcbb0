"""Checks that a matplotlib figure reads: every text drawn lies inside the figure, no two
texts overlap, no text or legend covers a panel (an image or a colour bar)."""

from __future__ import annotations

from unittest import mock

from matplotlib.text import Text
from matplotlib.transforms import Bbox

_TOLERANCE = 0.5  # pixels: boxes that only touch do not overlap


def drawn_texts(figure) -> list[tuple[str, Bbox]]:
    """(text, window extent) of every non-empty Text artist the renderer draws (titles,
    axis and colour-bar labels, tick labels, legend texts), in drawing order."""
    drawn: list[Text] = []
    original = Text.draw

    def recording(self, renderer):
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append(self)

    with mock.patch.object(Text, "draw", recording):
        figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    return [(text.get_text(), text.get_window_extent(renderer)) for text in drawn]


def _overlap(a: Bbox, b: Bbox) -> bool:
    width = min(a.x1, b.x1) - max(a.x0, b.x0)
    height = min(a.y1, b.y1) - max(a.y0, b.y0)
    return width > _TOLERANCE and height > _TOLERANCE


def _within(inner: Bbox, outer: Bbox) -> bool:
    return (
        inner.x0 >= outer.x0 - _TOLERANCE
        and inner.y0 >= outer.y0 - _TOLERANCE
        and inner.x1 <= outer.x1 + _TOLERANCE
        and inner.y1 <= outer.y1 + _TOLERANCE
    )


def assert_readable(figure, texts_in_panels: bool = False) -> list[tuple[str, Bbox]]:
    """Fail naming the texts that overlap, leave the figure or cover a panel; returns the
    drawn texts. With `texts_in_panels`, a text wholly inside a panel is a label of the plot
    (a cell's value, an "n/a" on a bar) and may lie there; one across a panel's edge still
    fails."""
    texts = drawn_texts(figure)
    assert texts, "the figure draws no text"
    box = figure.bbox
    for text, extent in texts:
        inside = _within(extent, box)
        assert inside, f"{text!r} at {extent.bounds} is cut by the figure's edge {box.bounds}"
    for i, (first, a) in enumerate(texts):
        for second, b in texts[i + 1 :]:
            assert not _overlap(a, b), f"{first!r} overlaps {second!r}"
    renderer = figure.canvas.get_renderer()
    panels = [axes.get_window_extent(renderer) for axes in figure.axes]
    for text, extent in texts:
        for panel in panels:
            if texts_in_panels and _within(extent, panel):
                continue
            assert not _overlap(extent, panel), f"{text!r} covers a panel at {panel.bounds}"
    for axes in figure.axes:
        legend = axes.get_legend()
        if legend is not None:
            extent = legend.get_window_extent(renderer)
            for panel in panels:
                assert not _overlap(extent, panel), f"a legend covers a panel at {panel.bounds}"
    return texts


def image_axes(figure) -> list:
    """The panels that show an image (colour bars excluded)."""
    return [axes for axes in figure.axes if axes.images]


def colour_bars(figure) -> list:
    """The colour bars of the figure's images, in panel order."""
    return [
        image.colorbar for axes in image_axes(figure) for image in axes.images if image.colorbar
    ]

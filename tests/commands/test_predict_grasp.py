"""`semgrasp predict grasp`: folders, the mask mode of the checkpoint, depth checked, output
under --out (issue #17)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.cli import main
from semgrasp.core.image_io import write_depth, write_image
from semgrasp.models import build_model
from semgrasp.models.checkpoint import save_checkpoint


def _checkpoint(path, mask_mode: str):
    model = build_model("grconvnet", input_channels=4, channel_size=4)
    return save_checkpoint(
        path,
        task="grasp",
        builder="grconvnet",
        model_options={"input_channels": 4, "channel_size": 4},
        classes=[],
        state_dict=model.state_dict(),
        grasp_view={"size": 32, "inputs": "rgbd", "mask_mode": mask_mode},
    )


@pytest.fixture
def scenes(tmp_path):
    images, depth = tmp_path / "JPEGImages", tmp_path / "depth"
    rng = np.random.default_rng(0)
    for stem in ("a", "b"):
        write_image(images / f"{stem}.png", rng.integers(0, 255, (24, 32, 3), dtype=np.uint8))
        write_depth(depth / f"{stem}.tiff", np.full((24, 32), 0.6, np.float32))
    return images, depth


def test_a_folder_of_images_with_the_checkpoints_mask_mode(tmp_path, scenes, capsys, monkeypatch):
    images, depth = scenes
    grasp = _checkpoint(tmp_path / "plain.pt", "none")
    monkeypatch.chdir(tmp_path)
    assert (
        main(["predict", "grasp", str(images), "--depth", str(depth), "--grasp", str(grasp)]) == 0
    )
    printed = capsys.readouterr().out
    assert "no grasp: no grasp" not in printed and "2 prediction(s) in predictions" in printed
    for stem in ("a", "b"):
        saved = json.loads((tmp_path / "predictions" / f"{stem}.grasp.json").read_text())
        assert saved["mask_mode"] == "none" and saved["depth"].endswith(f"{stem}.tiff")
        assert (tmp_path / "predictions" / f"{stem}.grasp.png").is_file()
    assert sorted(p.name for p in images.iterdir()) == ["a.png", "b.png"]  # nothing in the data


def test_a_mask_guided_network_asks_for_the_segmenter(tmp_path, scenes, capsys):
    images, depth = scenes
    grasp = _checkpoint(tmp_path / "blank.pt", "blank")
    argv = ["predict", "grasp", str(images / "a.png"), "--depth", str(depth / "a.tiff")]
    assert main([*argv, "--grasp", str(grasp), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "mask mode 'blank'" in err and "pass --seg" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_an_8_bit_image_is_not_a_depth_map(tmp_path, scenes, capsys):
    images, _ = scenes
    grey = tmp_path / "grey.png"
    Image.new("L", (32, 24), 100).save(grey)
    grasp = _checkpoint(tmp_path / "plain.pt", "none")
    argv = ["predict", "grasp", str(images / "a.png"), "--depth", str(grey), "--grasp", str(grasp)]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 1
    captured = capsys.readouterr()
    assert "a L image, not a depth map" in captured.out + captured.err
    assert "nothing was predicted" in captured.err


# --- the figure (#18): titled panels, colour bars in the quantity's real range and units ----


def _result(width_map, *, grasp=True, maps=True):
    from semgrasp.pipelines.task_grasp import GraspResult

    size = 32
    y, x = np.mgrid[0:size, 0:size]
    blob = np.exp(-((x - 20) ** 2 + (y - 12) ** 2) / 30.0)
    view = {
        "quality": (1.04 * blob - 0.02).astype(np.float32),  # a network overshoots a little
        "angle": ((np.arctan2(y - 16, x - 16) + np.pi / 2) % np.pi - np.pi / 2) / 1,
        "width": np.asarray(width_map, np.float32),
        "matrix": np.array([[0.5, 0, 0], [0, 0.5, 2], [0, 0, 1]]),  # a 64×48 image → 32²
    }
    mask = np.zeros((48, 64), bool)
    mask[10:30, 30:50] = True
    return GraspResult(
        np.array([40.0, 20.0, 0.4, 14.0, 7.0]) if grasp else None,
        0.87 if grasp else 0.0,
        mask,
        {},
        reason=None if grasp else "no grasp: the quality map has no peak above the threshold",
        maps=view if maps else {},
    )


def _panels(figure):
    from tests.helpers.figure_checks import colour_bars, image_axes

    return image_axes(figure), colour_bars(figure)


def test_the_figure_titles_every_panel_and_labels_every_colour_bar():
    from semgrasp.commands.predict_grasp import grasp_figure
    from tests.helpers.figure_checks import assert_readable

    width = np.full((32, 32), 0.1, np.float32) * 150
    width[8:16, 16:24] = 0.2 * 150
    rgb = np.full((48, 64, 3), 90, np.uint8)
    figure = grasp_figure(rgb, _result(width), width_scale=150.0)
    panels, bars = _panels(figure)
    assert len(panels) == 4 and len(bars) == 3
    assert all(axes.get_title().strip() for axes in panels)
    assert [axes.get_title().split("\n")[0] for axes in panels] == [
        "grasp quality",
        "closing angle θ",
        "gripper opening",
        "best grasp on the image",
    ]
    quality, angle, opening = bars
    assert quality.mappable.get_clim() == (0.0, 1.0) and quality.extend == "both"
    assert angle.mappable.get_clim() == (-90.0, 90.0)
    assert list(angle.get_ticks()) == [-90, -45, 0, 45, 90]
    assert "degrees" in angle.ax.get_ylabel()
    low, high = opening.mappable.get_clim()
    assert low == 0 and high == pytest.approx(30.0) and opening.extend == "neither"
    assert min(opening.ax.get_ylim()) >= 0 and "px" in opening.ax.get_ylabel()
    assert "150" in opening.ax.get_ylabel()  # what the pixels are: the width output × 150
    legend = [t.get_text() for t in panels[3].get_legend().get_texts()]
    assert legend == [
        "best grasp (quality 0.87)",
        "jaw edges",
        "pixels kept (mask)",
        "network view (maps)",
    ]
    assert_readable(figure)


def test_a_negative_width_output_keeps_the_bar_from_0_up_and_says_so():
    """The reviewer's figure: an all-negative width map made the bar run 0 → −1.5 (vmin 0,
    vmax the map's maximum); now the bar runs upwards from 0 and the title says which pixels
    are below it."""
    from semgrasp.commands.predict_grasp import grasp_figure
    from tests.helpers.figure_checks import assert_readable

    rgb = np.full((48, 64, 3), 90, np.uint8)
    for width in (
        np.full((32, 32), -1.5, np.float32),
        np.linspace(-3, 12, 32 * 32).reshape(32, 32),
    ):
        figure = grasp_figure(rgb, _result(width), width_scale=150.0)
        panels, bars = _panels(figure)
        low, high = bars[2].mappable.get_clim()
        assert 0 == low < high and min(bars[2].ax.get_ylim()) >= 0
        assert bars[2].extend == "min"  # the arrow below 0 carries the colour of those pixels
        assert "decoded < 0" in panels[2].get_title()
        assert_readable(figure)


def test_without_maps_or_a_grasp_the_figure_still_reads():
    from semgrasp.commands.predict_grasp import grasp_figure
    from tests.helpers.figure_checks import assert_readable

    rgb = np.full((48, 64, 3), 90, np.uint8)
    anchors = grasp_figure(rgb, _result(None, maps=False))  # an anchor network: no dense maps
    assert [axes.get_title() for axes in _panels(anchors)[0]] == ["best grasp on the image"]
    assert_readable(anchors)
    missed = grasp_figure(rgb, _result(np.zeros((32, 32)), grasp=False))
    panels, _ = _panels(missed)
    assert "no peak above the threshold" in panels[3].get_title().replace("\n", " ")
    assert_readable(missed)


def test_the_command_writes_the_figure_with_its_bars_in_range(tmp_path, scenes):
    from matplotlib.figure import Figure

    images, depth = scenes
    grasp = _checkpoint(tmp_path / "plain.pt", "none")
    written = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        written.append(self)
        return original(self, *args, **kwargs)

    argv = ["predict", "grasp", str(images / "a.png"), "--depth", str(depth / "a.tiff")]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Figure, "savefig", keep)
        assert main([*argv, "--grasp", str(grasp), "--out", str(tmp_path / "o")]) == 0
    (figure,) = written
    _, bars = _panels(figure)
    assert len(bars) == 3 and min(bars[2].ax.get_ylim()) >= 0
    assert (tmp_path / "o" / "a.grasp.png").stat().st_size > 1000

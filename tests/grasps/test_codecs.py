"""The output codecs: each kind's targets decode back to their grasps, and a built network
gets the codec of its own output kind."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from semgrasp.grasps.codecs import CODECS, AnchorCodec, MapsCodec, codec_of
from semgrasp.grasps.geometry import angle_diff


def test_maps_targets_decode_back_to_their_grasp():
    grasp = np.array([[30.0, 20.0, 0.4, 24.0, 8.0]])
    codec = MapsCodec(width_scale=100.0)
    targets = codec.targets(grasp, np.zeros(1, np.int64), 64)
    assert targets["maps"].shape == (4, 64, 64)
    ((grasps, scores),) = codec.decode(torch.from_numpy(targets["maps"])[None])
    assert np.hypot(*(grasps[0, :2] - grasp[0, :2])) <= 2.0
    assert angle_diff(grasps[0, 2], grasp[0, 2]) < 0.05
    assert grasps[0, 3] == pytest.approx(24.0, rel=0.15)
    # keep: only grasps on those pixels; the grasp's pixels left out, nothing is found
    keep = np.zeros((64, 64), bool)
    keep[50:, 50:] = True
    ((grasps, _),) = codec.decode(torch.from_numpy(targets["maps"])[None], keep=[keep])
    assert len(grasps) == 0
    figure = codec.maps(torch.from_numpy(targets["maps"])[None])
    assert set(figure) == {"quality", "angle", "width"} and figure["width"].max() > 20


def test_a_perfect_output_has_the_lowest_maps_loss():
    grasp = np.array([[30.0, 20.0, 0.4, 24.0, 8.0]])
    codec = MapsCodec()
    maps = torch.from_numpy(codec.targets(grasp, np.zeros(1, np.int64), 32)["maps"])[None]
    assert float(codec.loss(maps, {"maps": maps})) == 0.0
    assert float(codec.loss(maps + 0.3, {"maps": maps})) > 0.0


def test_a_network_gets_the_codec_of_its_output_kind():
    from semgrasp.models import build_model

    assert isinstance(codec_of(torch.nn.Conv2d(4, 4, 1), 150.0), MapsCodec)
    rem = build_model("rem", anchor_sizes=[[20, 8]], ensemble=False)
    codec = codec_of(rem, 150.0)
    assert isinstance(codec, AnchorCodec) and codec.grid is rem.anchor_grid
    assert codec.whole_images and not MapsCodec().whole_images
    assert set(CODECS) >= {"maps", "anchors", "class_anchors"}

import math

import numpy as np
import pytest
import torch

from semgrasp.core.errors import SemgraspError
from semgrasp.grasps.grasp_anchors import (
    AnchorGrid,
    anchor_loss,
    anchor_sizes_from_grasps,
    decode_anchor_outputs,
    encode_grasps,
    grasps_from_fields,
)

GRID = AnchorGrid(stride=8, sizes=((10.0, 4.0), (24.0, 6.0)), orientations=6, num_classes=3)


def separated_grasps(rng, count=12, size=64):
    """Grasps in distinct cells, angles over the whole range, sizes near both anchors."""
    cells = rng.choice(GRID.cells(size) ** 2, count, replace=False)
    rows, cols = np.divmod(cells, GRID.cells(size))
    cx = cols * 8 - 0.5 + rng.uniform(0.05, 0.95, count) * 8
    cy = rows * 8 - 0.5 + rng.uniform(0.05, 0.95, count) * 8
    theta = rng.uniform(-math.pi / 2, math.pi / 2, count)
    opening = rng.choice([9.0, 26.0], count) * rng.uniform(0.9, 1.1, count)
    jaw = rng.uniform(3.0, 7.0, count)
    return np.column_stack([cx, cy, theta, opening, jaw])


def angle_gap(a, b):
    return np.abs((a - b + math.pi / 2) % math.pi - math.pi / 2)


def test_encode_then_decode_gives_the_grasps_back():
    rng = np.random.default_rng(3)
    grasps = separated_grasps(rng)
    classes = rng.integers(1, 3, len(grasps))
    targets = encode_grasps(GRID, grasps, classes, 64)
    assert targets["score"].shape == (2, 8, 8) and targets["score"].sum() == len(grasps)
    decoded, scores = grasps_from_fields(GRID, targets, top_k=100, min_distance=0.0)
    assert len(decoded) == len(grasps) and np.all(scores == 1.0)
    order = np.lexsort((grasps[:, 0], grasps[:, 1]))
    back = decoded[np.lexsort((decoded[:, 0], decoded[:, 1]))]
    np.testing.assert_allclose(back[:, [0, 1, 3, 4]], grasps[order][:, [0, 1, 3, 4]], atol=1e-4)
    assert angle_gap(back[:, 2], grasps[order][:, 2]).max() < 1e-5
    # the object class selects that class's grasps
    for cls in (1, 2):
        picked, _ = grasps_from_fields(GRID, targets, top_k=100, target_class=cls, min_distance=0)
        assert len(picked) == int((classes == cls).sum())


def test_angle_classes_and_residuals_tile_the_half_turn():
    grasps = np.array([[4.0, 4.0, a, 10.0, 4.0] for a in (-math.pi / 2, -0.01, 0.0, 1.5)])
    for g in grasps:
        t = encode_grasps(GRID, g[None], None, 16)
        k, r = t["angle"][t["score"] > 0][0], t["residual"][t["score"] > 0][0]
        assert 0 <= k < 6 and -0.5 <= r < 0.5
        assert angle_gap(GRID.angle_centres()[k] + r * math.pi / 6, g[2]) < 1e-6  # float32


def test_nearest_grasp_to_the_cell_centre_wins_a_shared_anchor():
    near, far = [4.0, 4.0, 0.0, 10.0, 4.0], [6.5, 1.0, 1.0, 11.0, 4.0]
    for grasps in ([near, far], [far, near]):
        t = encode_grasps(GRID, np.array(grasps), None, 16)
        assert t["score"].sum() == 1
        decoded, _ = grasps_from_fields(GRID, t)
        np.testing.assert_allclose(decoded[0], near, atol=1e-5)


def test_outside_grasps_are_dropped_and_sizes_come_from_the_data():
    t = encode_grasps(GRID, np.array([[-3.0, 5.0, 0.0, 10.0, 4.0]]), None, 16)
    assert t["score"].sum() == 0
    g = np.column_stack([np.zeros((6, 3)), [2, 4, 6, 20, 22, 24.0], [1, 2, 3, 5, 6, 7.0]])
    assert anchor_sizes_from_grasps(g, 2) == [[4.0, 2.0], [22.0, 6.0]]
    with pytest.raises(SemgraspError, match="anchor sizes"):
        anchor_sizes_from_grasps(g, 7)


def test_loss_is_small_for_outputs_that_match_the_targets():
    rng = np.random.default_rng(5)
    grasps = separated_grasps(rng, 6)
    t = encode_grasps(GRID, grasps, rng.integers(0, 3, 6), 64)
    batch = {k: torch.from_numpy(v)[None] for k, v in t.items()}
    # raw outputs reproducing the targets: logits of ±8, inverse sigmoid of the offsets
    out = torch.zeros(1, 2, GRID.channels, 8, 8)
    xy = torch.from_numpy(t["xy"]).clamp(1e-4, 1 - 1e-4)
    out[0, :, 0:2] = torch.log(xy / (1 - xy))
    out[0, :, 2:4] = torch.from_numpy(t["wh"])
    out[0, :, 4] = torch.from_numpy(t["score"]) * 16 - 8
    angle = torch.from_numpy(t["angle"])
    out[0, :, 5:11] = torch.nn.functional.one_hot(angle, 6).permute(0, 3, 1, 2) * 16.0
    out[0, :, 11:17] = torch.from_numpy(t["residual"])[:, None]
    out[0, :, 17:20] = (
        torch.nn.functional.one_hot(torch.from_numpy(t["cls"]), 3).permute(0, 3, 1, 2) * 16.0
    )
    good = anchor_loss(GRID, out, batch)
    bad = anchor_loss(GRID, torch.zeros_like(out), batch)
    assert float(good) < 0.05 * float(bad)
    ((decoded, scores),) = decode_anchor_outputs(GRID, out, top_k=10)
    assert len(decoded) == 10 and np.sum(scores > 0.99) == 6  # no threshold: always the best

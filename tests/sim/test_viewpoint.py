"""The semantic-guided viewpoint strategy on hand-made semantic images (pure numpy)."""

import itertools

import numpy as np
import pytest

from semgrasp.sim.viewpoint import (
    border_target,
    border_vector,
    geometric_median,
    geometric_median_cost,
    next_move,
    optimal_pixel,
    plan_move,
)


def _image(h=40, w=60):
    return np.zeros((h, w), np.uint8)


def test_object_on_the_right_border_moves_right():
    semantic = _image()
    semantic[15:25, 50:60] = 2  # cut by the right border, centred vertically
    direction = next_move(semantic)
    assert direction == pytest.approx([1.0, 0.0], abs=0.03)
    assert plan_move(semantic).phase == "border"


@pytest.mark.parametrize(
    ("rows", "cols", "expected"),
    [
        (slice(0, 6), slice(25, 35), (0.0, -1.0)),  # top
        (slice(34, 40), slice(25, 35), (0.0, 1.0)),  # bottom
        (slice(15, 25), slice(0, 5), (-1.0, 0.0)),  # left
    ],
)
def test_object_on_each_border_moves_towards_it(rows, cols, expected):
    semantic = _image()
    semantic[rows, cols] = 1
    direction = next_move(semantic)
    assert np.dot(direction, expected) > 0.99


def test_object_in_the_top_left_corner_moves_up_left_not_across_the_loop_start():
    # Its border pixels sit at both ends of the border vector (near 0 and near 2(h + w)).
    semantic = _image()
    semantic[0:8, 0:8] = 1
    direction = next_move(semantic)
    assert direction[0] < -0.5 and direction[1] < -0.5


def test_border_vector_has_length_two_h_plus_w_and_clockwise_order():
    semantic = _image(4, 6)
    semantic[0, 5] = 1  # top-right corner: end of the top row and start of the right column
    vector = border_vector(semantic != 0)
    assert vector.size == 2 * (4 + 6)
    assert np.flatnonzero(vector).tolist() == [5, 6]
    semantic[:] = 0
    semantic[2, 5] = 1  # right column, row 2 → index w + 2 (the paper's (w, p_goal − w))
    assert np.flatnonzero(border_vector(semantic != 0)).tolist() == [6 + 2]
    assert border_target(semantic != 0) == pytest.approx([5.0, 2.0])


def test_all_objects_inside_moves_to_the_optimal_point():
    semantic = _image()
    semantic[5:15, 40:52] = 1  # up and right of the centre, touching no border
    move = plan_move(semantic)
    assert move.phase == "centring"
    optimal = np.array(optimal_pixel(semantic))
    expected = (optimal - move.centre) / np.linalg.norm(optimal - move.centre)
    assert next_move(semantic) == pytest.approx(expected)
    assert optimal == pytest.approx([45.5, 9.5], abs=1e-3)  # a symmetric blob's centre


def test_already_centred_stops():
    semantic = _image()
    semantic[15:25, 24:36] = 4  # centred on (29.5, 19.5)
    assert next_move(semantic) is None
    assert plan_move(semantic).phase == "final"


def test_tolerance_decides_between_final_and_centring():
    semantic = _image()
    semantic[15:25, 28:40] = 1  # centre (33.5, 19.5): 4 px right of the image centre
    assert next_move(semantic, tolerance=5.0) is None
    assert next_move(semantic, tolerance=3.0) == pytest.approx([1.0, 0.0], abs=1e-3)


def test_ignore_label_counts_as_background():
    semantic = _image()
    semantic[:, 0] = 255
    semantic[15:25, 24:36] = 1
    assert next_move(semantic) is None


def test_no_object_or_objects_everywhere_have_no_answer():
    with pytest.raises(ValueError, match="empty"):
        next_move(_image())
    with pytest.raises(ValueError, match="surrounded"):
        next_move(np.ones((10, 10), np.uint8))
    with pytest.raises(ValueError, match="no object pixel"):
        optimal_pixel(_image())


@pytest.mark.parametrize("seed", range(6))
def test_equation_9_optimum_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    semantic = _image(12, 16)
    for _ in range(3):  # a few blobs of random size and place, some touching the border
        y, x = rng.integers(0, 12), rng.integers(0, 16)
        semantic[y : y + rng.integers(1, 5), x : x + rng.integers(1, 6)] = 1
    ys, xs = np.nonzero(semantic)
    points = np.column_stack([xs, ys]).astype(float)
    optimum = np.array(optimal_pixel(semantic))
    best = geometric_median_cost(points, optimum)
    # Brute force over a 0.05-pixel grid covering the image: nothing is lower.
    grid = np.stack(np.meshgrid(np.arange(-0.5, 16, 0.05), np.arange(-0.5, 12, 0.05)), -1)
    costs = np.linalg.norm(grid.reshape(-1, 1, 2) - points[None], axis=2).sum(1)
    assert best <= costs.min() + 1e-6
    assert np.linalg.norm(grid.reshape(-1, 2)[costs.argmin()] - optimum) < 0.2


def test_geometric_median_when_the_optimum_is_a_data_point():
    # One heavy point outweighing the others' pull: it is the optimum.
    points = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    median = geometric_median(points, np.array([5.0, 1.0, 1.0]))
    assert median == pytest.approx([0.0, 0.0], abs=1e-4)
    # The iteration starts on a data point (the mean), where plain Weiszfeld divides by zero.
    star = np.array([[0.0, 0.0], [10.0, 0.0], [-10.0, 0.0], [0.0, 10.0], [0.0, -10.0]])
    assert geometric_median(star) == pytest.approx([0.0, 0.0], abs=1e-9)
    # Four corners of a square: the centre, by symmetry.
    corners = np.array(list(itertools.product([0.0, 4.0], [0.0, 2.0])))
    assert geometric_median(corners) == pytest.approx([2.0, 1.0], abs=1e-6)


def test_the_bounded_rule_never_pushes_an_object_onto_the_border():
    from semgrasp.sim.viewpoint import bounded_centring

    semantic = _image(40, 60)
    semantic[18:22, 5:15] = 1  # a pile left of centre …
    semantic[10:14, 52:56] = 2  # … and one object 4 px from the right border
    paper = plan_move(semantic)
    assert paper.phase == "centring" and paper.direction[0] < 0  # left, towards the pile
    bounded = plan_move(semantic, rule="bounded", margin=1.0)
    assert bounded.phase == "centring" and bounded.distance < paper.distance
    # the camera moving left shifts the picture right: the outlier ends 1 px inside the border
    ys, xs = np.nonzero(semantic)
    shift = bounded.target - bounded.centre
    assert xs.max() - shift[0] == pytest.approx(60 - 1 - 1.0)
    # each axis is cut on its own: room on x does not stop an up/down move
    assert bounded_centring(semantic > 0, np.array([0.0, 5.0]), 1.0) == pytest.approx([0, 5])
    # nearer surfaces (a smaller depth) move further in the picture, and are cut sooner
    depth = np.full(semantic.shape, 0.5)
    depth[10:14, 52:56] = 0.25
    near = bounded_centring(semantic > 0, paper.target - paper.centre, 1.0, depth)
    assert abs(near[0]) == pytest.approx(abs(shift[0]) / 2, rel=0.05)


def test_the_bounded_rule_stops_when_no_centring_move_keeps_every_object():
    semantic = _image(40, 60)
    semantic[18:22, 2:40] = 1  # spans the view from 2 px off the left border
    semantic[18:22, 57:58] = 2  # and 2 px off the right one: no room either way
    assert plan_move(semantic, rule="bounded", margin=3.0).phase == "blocked"
    assert plan_move(semantic).phase == "centring"  # the paper's rule moves anyway
    with pytest.raises(ValueError, match="rule"):
        plan_move(semantic, rule="other")

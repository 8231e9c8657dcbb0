"""Grasp labels projected from object geometry into rendered clutter."""

import math

import numpy as np
import pytest

from semgrasp.datasets.catalogue import Part, SampledObject, load_catalogue
from semgrasp.grasps.geometry import angle_diff
from semgrasp.sim.camera_geometry import top_down

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def renderer():
    from semgrasp.sim.clutter_scene import ClutterRenderer

    return ClutterRenderer(200, 150, math.radians(50))


def _box(half):
    return SampledObject(
        "block",
        1,
        (Part("box", tuple(half), (0.0, 0.0, 0.0)),),
        (0.2, 0.6, 0.9),
        "plain",
        0.5,
        0.0,
        0.1,
        0.7,
    )


def _at(x, y, z):
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z]
    return pose


def _render(renderer, objects, poses, camera):
    renderer.set_environment(np.random.default_rng(0))
    renderer.set_objects(objects, poses, np.random.default_rng(0))
    return renderer.render(camera)


def test_lone_box_grasps_are_across_its_width(renderer):
    from semgrasp.sim.grasp_labels import view_grasps

    half = (0.05, 0.02, 0.015)  # long along world x, narrow along y
    camera = top_down((0.0, 0.0), 0.5, 0.0)  # image up = world +x, image right = world -y
    view = _render(renderer, [_box(half)], _at(0, 0, half[2])[None], camera)
    (grasps,) = view_grasps([_box(half)], _at(0, 0, half[2])[None], view)
    assert len(grasps) >= 3
    # Closing across the narrow side (world y = image x): theta ≈ 0.
    assert np.all(angle_diff(grasps[:, 2], 0.0) < math.radians(2))
    focal = view.K[0, 0]
    depth = 0.5 - half[2]  # the grasp point is at the box's mid-height
    np.testing.assert_allclose(grasps[:, 3], (2 * half[1] + 0.02) * focal / depth, rtol=1e-6)
    np.testing.assert_allclose(grasps[:, 4], 0.02 * focal / depth, rtol=1e-6)


def test_every_grasp_centre_lies_on_its_object(renderer):
    from semgrasp.sim.clutter_scene import initial_poses, settle
    from semgrasp.sim.grasp_labels import view_grasps

    catalogue = load_catalogue()
    rng = np.random.default_rng(21)
    objects = [catalogue.sample(i % len(catalogue.classes), rng) for i in range(10)]
    poses, placed = initial_poses(objects, "dense", rng)
    result = settle(objects, poses)
    keep = result.on_table
    objects = [o for o, k in zip(objects, keep, strict=True) if k]
    camera = top_down((0.0, 0.0), 0.6, 0.7)
    view = _render(renderer, objects, result.poses[keep], camera)
    labels = view_grasps(objects, result.poses[keep], view)
    assert sum(len(g) for g in labels) >= 10
    for index, grasps in enumerate(labels):
        for cx, cy, *_ in grasps:
            assert view.objects[int(round(cy)), int(round(cx))] == index + 1


def test_a_jaw_blocked_by_a_neighbour_drops_the_grasp(renderer):
    from semgrasp.sim.grasp_labels import view_grasps

    small = _box((0.03, 0.015, 0.01))  # thin along y: closing along y is the only option...
    wall = _box((0.05, 0.01, 0.05))  # ...and a tall wall stands right beside it along y
    camera = top_down((0.0, 0.0), 0.5, 0.0)
    alone = _render(renderer, [small], _at(0, 0, 0.01)[None], camera)
    (free,) = view_grasps([small], _at(0, 0, 0.01)[None], alone)
    across_y = free[angle_diff(free[:, 2], 0.0) < math.radians(5)]
    assert len(across_y) > 0
    poses = np.stack([_at(0, 0, 0.01), _at(0, 0.033, 0.05)])
    blocked_view = _render(renderer, [small, wall], poses, camera)
    blocked, _ = view_grasps([small, wall], poses, blocked_view)
    assert not np.any(angle_diff(blocked[:, 2], 0.0) < math.radians(5))


def test_hidden_object_gets_no_grasps(renderer):
    from semgrasp.sim.grasp_labels import view_grasps

    hidden = _box((0.02, 0.02, 0.01))
    roof = _box((0.06, 0.06, 0.005))
    poses = np.stack([_at(0, 0, 0.01), _at(0, 0, 0.05)])
    camera = top_down((0, 0), 0.5, 0.0)
    # positive control: the same box in the open does get grasps (so "none" below is the roof)
    (open_box,) = view_grasps([hidden], poses[:1], _render(renderer, [hidden], poses[:1], camera))
    assert len(open_box) > 0
    view = _render(renderer, [hidden, roof], poses, camera)
    labels = view_grasps([hidden, roof], poses, view)
    assert len(labels[0]) == 0

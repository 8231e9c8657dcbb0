"""The SAPIEN clutter scene: settling, rendering, segmentation and depth against geometry."""

import math

import numpy as np
import pytest

from semgrasp.datasets.catalogue import Part, SampledObject, load_catalogue
from semgrasp.sim.camera_geometry import project, top_down

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def renderer():
    from semgrasp.sim.clutter_scene import ClutterRenderer

    return ClutterRenderer(160, 120, math.radians(50))


def _box(half, class_id=1):
    return SampledObject(
        "block",
        class_id,
        (Part("box", tuple(half), (0.0, 0.0, 0.0)),),
        (0.8, 0.2, 0.2),
        "plain",
        0.5,
        0.0,
        0.1,
        0.7,
    )


def _objects(count, seed):
    catalogue = load_catalogue()
    rng = np.random.default_rng(seed)
    return [
        catalogue.sample(int(rng.integers(len(catalogue.classes))), rng) for _ in range(count)
    ], rng


@pytest.mark.parametrize("layout", ["dense", "discrete"])
def test_scenes_settle_on_the_table(layout):
    from semgrasp.sim.clutter_scene import initial_poses, settle

    objects, rng = _objects(8, seed=11)
    poses, placed = initial_poses(objects, layout, rng)
    objects = [o for o, p in zip(objects, placed, strict=True) if p]
    result = settle(objects, poses[placed])
    assert result.steps < 2400 and result.max_speed < 5e-3
    assert result.on_table.sum() >= len(objects) - 1
    # No object below the table top: centres above it, and boxes' corners too (contact slop).
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for obj, pose in zip(objects, result.poses, strict=True):
        assert pose[2, 3] > 0.0
        if obj.parts[0].shape == "box" and len(obj.parts) == 1:
            world = (corners * obj.parts[0].half_extents) @ pose[:3, :3].T + pose[:3, 3]
            assert world[:, 2].min() > -0.003
    # Settled means settled: a second settle from the final poses does not move anything.
    again = settle(objects, result.poses)
    np.testing.assert_allclose(again.poses[:, :3, 3], result.poses[:, :3, 3], atol=2e-3)


def test_dense_objects_touch_and_stack():
    from semgrasp.sim.clutter_scene import initial_poses, settle

    objects, rng = _objects(10, seed=3)
    poses, placed = initial_poses(objects, "dense", rng)
    assert placed.all()
    result = settle(objects, poses)
    centres = result.poses[:, :3, 3]
    radii = np.array([o.bounding_radius for o in objects])
    distance = np.linalg.norm(centres[:, None, :2] - centres[None, :, :2], axis=2)
    near = (distance < radii[:, None] + radii[None, :]) & ~np.eye(len(objects), dtype=bool)
    assert near.any(axis=1).mean() >= 0.5  # most objects have a neighbour within reach


def test_settling_is_deterministic():
    from semgrasp.sim.clutter_scene import initial_poses, settle

    runs = []
    for _ in range(2):
        objects, rng = _objects(8, seed=7)
        poses, _ = initial_poses(objects, "dense", rng)
        runs.append(settle(objects, poses).poses)
    assert np.array_equal(runs[0], runs[1])


def test_segmentation_and_depth_match_the_geometry(renderer):
    half = (0.04, 0.03, 0.025)
    pose = np.eye(4)
    pose[:3, 3] = [0.05, -0.03, half[2]]
    renderer.set_environment(np.random.default_rng(0))
    renderer.set_objects([_box(half)], pose[None], np.random.default_rng(0))
    camera = top_down((0.0, 0.0), 0.5, 0.4)
    view = renderer.render(camera)
    assert view.rgb.shape == (120, 160, 3) and view.rgb.dtype == np.uint8
    assert view.depth.dtype == np.float32
    top_centre = np.array([[0.05, -0.03, 2 * half[2]]])
    pixel, depth = project(top_centre, view.K, camera)
    col, row = np.round(pixel[0]).astype(int)
    assert view.objects[row, col] == 1
    assert view.depth[row, col] == pytest.approx(depth[0], abs=2e-3)
    assert depth[0] == pytest.approx(0.5 - 2 * half[2])
    # The box's footprint in the image matches its projected top face (within a pixel border).
    corners = np.array(
        [
            [0.05 + sx * half[0], -0.03 + sy * half[1], 2 * half[2]]
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
    )
    projected, _ = project(corners, view.K, camera)
    import cv2

    expected = np.zeros((120, 160), np.uint8)
    hull = cv2.convexHull(np.round(projected).astype(np.int32))
    cv2.fillConvexPoly(expected, hull, 1)
    got = view.objects == 1
    overlap = (got & (expected == 1)).sum() / max((got | (expected == 1)).sum(), 1)
    assert overlap > 0.8
    # A table point away from the box is seen at the table's depth, as table.
    (table_pixel,), (table_depth,) = project(np.array([[-0.1, 0.1, 0.0]]), view.K, camera)
    col, row = np.round(table_pixel).astype(int)
    assert view.objects[row, col] == 0
    assert table_depth == pytest.approx(0.5)
    assert view.depth[row, col] == pytest.approx(0.5, abs=2e-3)


def test_intrinsics_agree_with_sapien(renderer):
    sapien_K = renderer.camera.get_intrinsic_matrix()
    np.testing.assert_allclose(renderer.K[:2, 2], sapien_K[:2, 2] - 0.5, atol=1e-4)
    np.testing.assert_allclose(np.diag(renderer.K)[:2], np.diag(sapien_K)[:2], rtol=1e-5)


def test_rendering_is_byte_identical(renderer):
    objects, rng = _objects(5, seed=2)
    from semgrasp.sim.clutter_scene import initial_poses, settle

    poses, placed = initial_poses(objects, "discrete", rng)
    objects = [o for o, p in zip(objects, placed, strict=True) if p]
    result = settle(objects, poses[placed])
    views = []
    for _ in range(2):
        renderer.set_environment(np.random.default_rng(9))
        renderer.set_objects(objects, result.poses, np.random.default_rng(9))
        views.append(renderer.render(top_down((0, 0), 0.6, 1.0)))
    assert np.array_equal(views[0].rgb, views[1].rgb)
    assert np.array_equal(views[0].depth, views[1].depth)
    assert np.array_equal(views[0].objects, views[1].objects)
    assert set(np.unique(views[0].objects)) <= set(range(len(objects) + 1))


@pytest.mark.slow
def test_the_forward_shaders_draw_what_sapiens_default_shaders_draw(renderer):
    """The forward pack's lighting (ambient + Lambert + GGX, gamma 2.2) against SAPIEN's
    default pack on a cluttered scene with textures: depth and segmentation are the same
    rasterisation; colours within a few grey levels (a wrong normal transform, light
    direction or gamma is tens of levels off)."""
    from semgrasp.sim.clutter_scene import ClutterRenderer, settled_scene

    assert renderer.shader == "forward"
    sapien_default = ClutterRenderer(160, 120, math.radians(50), shader="default")
    objects, rng = _objects(8, seed=4)
    objects, poses = settled_scene(objects, "dense", rng)
    views = []
    for each in (renderer, sapien_default):
        each.set_environment(np.random.default_rng(3))
        each.set_objects(objects, poses, np.random.default_rng(3))
        views.append(each.render(top_down((0.02, -0.01), 0.45, 0.7)))
    forward, default = views
    assert np.array_equal(forward.objects, default.objects)
    np.testing.assert_allclose(forward.depth, default.depth, atol=1e-5)
    difference = np.abs(forward.rgb.astype(int) - default.rgb.astype(int))
    assert difference.mean() < 2.0 and np.percentile(difference, 99) <= 8
    with pytest.raises(ValueError, match="shader must be one of forward, default"):
        ClutterRenderer(16, 12, shader="trivial")

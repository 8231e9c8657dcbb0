"""The floating parallel-jaw gripper: pose control, opening, closing, contacts."""

import math

import numpy as np
import pytest

from semgrasp.sim.gripper import ParallelGripper, euler_zyx, hand_frame

pytestmark = pytest.mark.sim

CUBE = 0.025  # half size, metres


def _scene_with_cube():
    import sapien

    scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
    scene.set_timestep(1 / 240)
    scene.add_ground(0.0, render=False)
    builder = scene.create_actor_builder()
    builder.add_box_collision(half_size=[CUBE] * 3, density=500)
    cube = builder.build(name="cube")
    cube.set_pose(sapien.Pose([0.1, 0.05, CUBE]))
    return scene, cube


def _pose(point, approach, closing):
    pose = np.eye(4)
    pose[:3, :3] = hand_frame(np.array(approach, float), np.array(closing, float))
    pose[:3, 3] = point
    return pose


def test_euler_angles_rebuild_the_rotation():
    rng = np.random.default_rng(0)
    for _ in range(20):
        yaw, pitch, roll = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        cz, sz, cy, sy, cx, sx = (f(a) for a in (yaw, pitch, roll) for f in (math.cos, math.sin))
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        np.testing.assert_allclose(euler_zyx(rz @ ry @ rx), (yaw, pitch, roll), atol=1e-9)


@pytest.mark.parametrize("tilt", [0.0, 0.5, 1.0])
def test_hand_reaches_any_orientation(tilt):
    scene, _ = _scene_with_cube()
    gripper = ParallelGripper(scene)
    approach = [math.sin(tilt), 0.3 * math.sin(tilt), -math.cos(tilt)]
    target = _pose([0.2, -0.1, 0.3], approach, [0.3, 1.0, 0.2])
    gripper.reset(_pose([0.2, -0.1, 0.4], approach, [0.3, 1.0, 0.2]), 0.06)
    gripper.move_to(target, 0.3)
    gripper.wait(0.2)
    np.testing.assert_allclose(gripper.pose[:3, 3], target[:3, 3], atol=1e-3)
    np.testing.assert_allclose(gripper.pose[:3, :3], target[:3, :3], atol=1e-3)
    # Hand +z is the approach; the pads stay at the asked opening.
    np.testing.assert_allclose(gripper.pose[:3, 2], target[:3, 2], atol=1e-3)
    assert gripper.opening == pytest.approx(0.06, abs=1e-3)


@pytest.mark.parametrize("close", [True, False])
def test_lifts_a_cube_only_when_it_closes(close):
    scene, cube = _scene_with_cube()
    gripper = ParallelGripper(scene)
    grasp = np.array([0.1, 0.05, CUBE])
    down, across = [0, 0, -1], [1, 0, 0]
    gripper.reset(_pose(grasp + [0, 0, 0.1], down, across), 0.07)
    gripper.move_to(_pose(grasp, down, across), 0.4)
    gripper.wait(0.1)
    if close:
        gripper.close()
    gripper.wait(0.3)
    gripper.move_to(_pose(grasp + [0, 0, 0.1], down, across), 0.4)
    gripper.wait(0.3)
    left, right = gripper.touching()
    if close:
        # The pads rest on the cube's faces, 5 cm apart, and carried it up 10 cm.
        assert gripper.opening == pytest.approx(2 * CUBE, abs=3e-3)
        assert cube.pose.p[2] == pytest.approx(CUBE + 0.1, abs=0.01)
        assert cube in left and cube in right
    else:
        # The control: open fingers pass by the cube and it stays on the table.
        assert gripper.opening == pytest.approx(0.07, abs=1e-3)
        assert cube.pose.p[2] == pytest.approx(CUBE, abs=1e-3)
        assert not left and not right


def test_fingers_close_together():
    scene, cube = _scene_with_cube()
    gripper = ParallelGripper(scene)
    gripper.reset(_pose([0.1, 0.05, CUBE], [0, 0, -1], [1, 0, 0]), 0.09)
    gripper.close()
    gripper.wait(0.3)
    # Closing both fingers at once leaves the cube where it was (not pushed sideways).
    np.testing.assert_allclose(cube.pose.p[:2], [0.1, 0.05], atol=2e-3)


def test_yaw_turns_the_short_way_round():
    scene, _ = _scene_with_cube()
    gripper = ParallelGripper(scene)
    at = [0.0, 0.0, 0.3]
    gripper.reset(_pose(at, [0, 0, -1], [math.cos(3.0), math.sin(3.0), 0]), 0.05)
    target = _pose(at, [0, 0, -1], [math.cos(-3.0), math.sin(-3.0), 0])
    gripper.move_to(target, 0.3)
    gripper.wait(0.2)
    np.testing.assert_allclose(gripper.pose[:3, :3], target[:3, :3], atol=1e-3)
    names = [joint.name for joint in gripper.articulation.active_joints]
    yaw = gripper.articulation.get_qpos()[names.index("gripper_yaw")]
    # From 3.0 rad it turned +0.28 rad (to 2π − 3), not −6 rad (to −3).
    assert yaw == pytest.approx(2 * math.pi - 3.0, abs=1e-2)

"""The eye-in-hand robot: the floating parallel-jaw gripper with an RGB-D camera on its hand.

`EyeInHandRobot` is the interface a grasping method and the trials talk to: `move_to(pose)`,
`open()`, `close()`, `wait()` and `observe()` (RGB, depth, segmentation and the camera pose).
Physics and rendering are separate SAPIEN scenes, as in `semgrasp.sim.clutter_scene`:
`load_scene` builds a fresh physics-only scene (table, objects, gripper) for every trial, so a
trial depends on its inputs only; the renderer (one per process: a render scene costs seconds
to make) shows the objects at the poses physics gives them when `observe` is called. The
gripper itself is not drawn: the camera is mounted beside the palm, looking past the fingers.

Frames (docs/conventions.md, docs/simulation.md): the world (= the robot's base) has +z up,
the table top at z = 0. The tool frame is the gripper's hand frame (`semgrasp.sim.gripper`:
+z the approach, +x the closing direction). The camera's optical frame has +x right, +y down,
+z forward. The true mount `mount` is T_tool_camera (4×4, metres); the robot knows only its
estimate `hand_eye` (from `semgrasp.sim.hand_eye.calibrate`), and `Observation.camera_pose`
is built from that estimate, as a real robot's would be (equation 15 of the main paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semgrasp.datasets.catalogue import SampledObject
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripper, ParallelGripperSpec


def rotation_xyz(angles: tuple[float, float, float]) -> np.ndarray:
    """R = Rx(a) · Ry(b) · Rz(c) for `angles` (a, b, c) in radians."""
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


def camera_mount(
    offset: tuple[float, float, float] = (0.0, 0.065, -0.09),
    tilt_deg: tuple[float, float, float] = (1.5, -2.0, 3.0),
) -> np.ndarray:
    """T_tool_camera of a camera looking along the approach (tool +z), `offset` metres from
    the tool centre point in the tool frame (default: 9 cm behind it, 6.5 cm to its side,
    clear of the fingers), turned by small `tilt_deg` angles (x, y, z, degrees) as a real
    bracket would be, so the true mount is not a round number the calibration could guess."""
    mount = np.eye(4)
    mount[:3, :3] = rotation_xyz(tuple(math.radians(a) for a in tilt_deg))
    mount[:3, 3] = offset
    return mount


DEFAULT_MOUNT = camera_mount()


def tool_pose(position: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    """T_world_tool of a tool looking straight down at `position` (metres), its closing
    direction (tool +x) at `yaw` radians from world +x about world +z."""
    c, s = math.cos(yaw), math.sin(yaw)
    pose = np.eye(4)
    # Looking down: tool z = world −z; tool x = (cos, sin, 0); y = z × x.
    pose[:3, 0] = [c, s, 0.0]
    pose[:3, 2] = [0.0, 0.0, -1.0]
    pose[:3, 1] = np.cross(pose[:3, 2], pose[:3, 0])
    pose[:3, 3] = position
    return pose


def home_pose(
    camera_xy: tuple[float, float], camera_height: float, hand_eye: np.ndarray, yaw: float = 0.0
) -> np.ndarray:
    """The downward-looking T_world_tool (at `yaw`) that puts the camera, by the mount
    `hand_eye` (T_tool_camera), at `camera_xy` and `camera_height` metres above the table."""
    pose = tool_pose(np.zeros(3), yaw)
    camera_offset = pose[:3, :3] @ hand_eye[:3, 3]
    pose[:3, 3] = np.array([camera_xy[0], camera_xy[1], camera_height]) - camera_offset
    return pose


@dataclass(frozen=True)
class Observation:
    """What the eye-in-hand camera sees, and what the robot knows about where it was.

    `rgb` (H, W, 3) uint8; `depth` (H, W) float32 metres along the optical axis (0 where
    nothing was hit); `segmentation` (H, W) int32: 0 = table or background, i + 1 = object i
    of the scene; `semantic` (H, W) uint8: the objects' class ids (0 = background); `K` the
    intrinsics (pixels); `tool_pose` T_world_tool as the robot reads it; `hand_eye` the
    robot's estimate of T_tool_camera; `camera_pose` T_world_camera = tool_pose · hand_eye
    (what methods must use);
    `true_camera_pose`, `objects` (the scene's `SampledObject`s) and `object_poses`
    (their T_world_object, (N, 4, 4)): the simulator's truth, for oracles and scoring only."""

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray
    semantic: np.ndarray
    K: np.ndarray
    tool_pose: np.ndarray
    hand_eye: np.ndarray
    camera_pose: np.ndarray
    true_camera_pose: np.ndarray
    objects: tuple[SampledObject, ...] = ()
    object_poses: np.ndarray | None = None


class EyeInHandRobot:
    """The gripper of `spec` with a camera rendered by `renderer` (a
    `semgrasp.sim.clutter_scene.ClutterRenderer`, whose size and field of view are the
    camera's), mounted at `mount` (true T_tool_camera). `hand_eye` is the robot's estimate
    of the mount (default: the truth, for tests that isolate other parts). Motions run at
    `speed` m/s and `turn_speed` rad/s (at least `min_time` seconds each), then wait
    `settle_time` seconds for the drives to catch up with the last target."""

    def __init__(
        self,
        renderer,
        mount: np.ndarray = DEFAULT_MOUNT,
        hand_eye: np.ndarray | None = None,
        spec: ParallelGripperSpec = DEFAULT_GRIPPER,
        *,
        speed: float = 0.3,
        turn_speed: float = 2.0,
        min_time: float = 0.1,
        settle_time: float = 0.15,
    ) -> None:
        self.renderer, self.spec = renderer, spec
        self.mount = np.array(mount, dtype=np.float64)
        self.hand_eye = self.mount.copy() if hand_eye is None else np.array(hand_eye, float)
        self.speed, self.turn_speed, self.min_time = speed, turn_speed, min_time
        self.settle_time = settle_time
        self.objects: list[SampledObject] = []
        self.scene = self.gripper = None
        self._entities: list = []
        self.steps = 0

    def load_scene(
        self,
        objects: list[SampledObject],
        poses: np.ndarray,
        home: np.ndarray,
        rng: np.random.Generator,
    ) -> None:
        """A fresh physics scene with `objects` at `poses` (T_world_object, (N, 4, 4)) and
        the gripper at rest at `home` (T_world_tool), fingers wide open; the renderer gets a
        look (lighting, table) drawn from `rng` and the objects."""
        self.load_physics(objects, poses, home)
        self.renderer.set_environment(rng)
        self.renderer.set_objects(self.objects, poses, rng)

    def load_physics(self, objects: list[SampledObject], poses: np.ndarray, home: np.ndarray):
        """The physics part of `load_scene` alone (nothing is rendered)."""
        from semgrasp.sim.clutter_scene import physics_scene

        self.objects = list(objects)
        self.scene, self._entities = physics_scene(self.objects, poses)
        self.gripper = ParallelGripper(self.scene, self.spec)
        self.gripper.reset(home, self.spec.max_opening)
        self.steps = 0

    def blind_copy(self) -> EyeInHandRobot:
        """A robot like this one (mount, estimate, gripper, speeds) without a camera, for
        executing motions in a scene of its own (`load_physics`) that nobody observes."""
        return EyeInHandRobot(
            None,
            self.mount,
            self.hand_eye,
            self.spec,
            speed=self.speed,
            turn_speed=self.turn_speed,
            min_time=self.min_time,
            settle_time=self.settle_time,
        )

    @property
    def tool_pose(self) -> np.ndarray:
        """T_world_tool as the robot reads it (the hand link's pose)."""
        return self.gripper.pose

    def object_poses(self) -> np.ndarray:
        """The objects' current T_world_object (N, 4, 4), from physics."""
        if not self._entities:
            return np.zeros((0, 4, 4))
        return np.stack([e.pose.to_transformation_matrix() for e in self._entities])

    def held(self) -> list[int]:
        """Indices of the objects touching both fingers (contacts of the last physics step)."""
        left, right = self.gripper.touching()
        return [i for i, e in enumerate(self._entities) if e in left and e in right]

    def teleport(self, pose: np.ndarray) -> None:
        """Put the tool at `pose` at once, at rest, fingers wide open (no physics motion; for
        placing the camera between trials' phases, not for grasping)."""
        self.gripper.reset(pose, self.spec.max_opening)

    def move_to(self, pose: np.ndarray, seconds: float | None = None) -> None:
        """Drive the tool to `pose` (T_world_tool) along a straight line, in `seconds` or in
        the time the speed limits give, then wait `settle_time`."""
        if seconds is None:
            current = self.gripper.pose
            distance = float(np.linalg.norm(pose[:3, 3] - current[:3, 3]))
            cosine = (np.trace(current[:3, :3].T @ pose[:3, :3]) - 1) / 2
            angle = math.acos(float(np.clip(cosine, -1.0, 1.0)))
            seconds = max(distance / self.speed, angle / self.turn_speed, self.min_time)
        self.steps += self.gripper.move_to(pose, seconds)
        self.wait(self.settle_time)

    def open(self, opening: float | None = None) -> None:
        """Open the fingers to pads `opening` metres apart (default: fully) and wait for it."""
        self.gripper.open(self.spec.max_opening if opening is None else opening)
        self.wait(0.2)

    def close(self, seconds: float = 0.4) -> None:
        """Close the fingers (force-limited) and wait `seconds`."""
        self.gripper.close()
        self.wait(seconds)

    def wait(self, seconds: float) -> None:
        self.steps += self.gripper.wait(seconds)

    def observe(self) -> Observation:
        """Render the camera's view at the tool's current pose."""
        tool = self.tool_pose
        true_camera = tool @ self.mount
        poses = self.object_poses()
        self.renderer.move_objects(poses)
        view = self.renderer.render(true_camera)
        class_ids = np.array([0, *[o.class_id for o in self.objects]], dtype=np.uint8)
        return Observation(
            rgb=view.rgb,
            depth=view.depth,
            segmentation=view.objects,
            semantic=class_ids[view.objects],
            K=view.K,
            tool_pose=tool,
            hand_eye=self.hand_eye.copy(),
            camera_pose=tool @ self.hand_eye,
            true_camera_pose=true_camera,
            objects=tuple(self.objects),
            object_poses=poses,
        )

    def camera_motion(self, pose: np.ndarray, displacement: np.ndarray) -> np.ndarray:
        """The tool pose that moves the camera by `displacement` (3,) metres written in the
        camera frame, from tool pose `pose`, through the hand-eye estimate: the camera's
        motion becomes the end-effector's (equation 15)."""
        world = pose[:3, :3] @ (self.hand_eye[:3, :3] @ np.asarray(displacement, float))
        moved = np.array(pose, dtype=np.float64, copy=True)
        moved[:3, 3] += world
        return moved

"""A floating parallel-jaw gripper for physics-only SAPIEN scenes.

The gripper is one articulation with a fixed root at the world origin: a carriage of three
prismatic joints (world x, y, z) and three revolute joints (yaw about world z, then pitch,
then roll: intrinsic z-y-x Euler angles), ending in the hand link, which carries a palm and two
fingers on prismatic joints. Every joint has a force-limited PD drive, and gravity is off on
every link, so the hand stays where it is driven and pushes on what it meets with bounded force.

Why a driven joint chain and not a kinematically moved root: a kinematic (teleported) hand
passes through objects with unbounded force, while joint drives keep contacts physical, and
PhysX articulations solve the chain as one body (stable with stiff drives at 1/240 s). The
three revolute joints give full orientation control, so oblique approaches work; an
x, y, z + yaw arm is the same chain with pitch and roll held at 0. At zero joint angles the
hand looks straight down (hand +z = world −z, hand +x = world +x), so the z-y-x Euler angles'
singularity (pitch ±90°) is reached only when the closing direction is vertical, i.e. for
horizontal approaches, which grasps from a camera above the table never use.

Hand frame (the tool centre point, TCP): origin midway between the finger pads and
`ParallelGripperSpec.tip_depth` metres behind the fingertips; +z is the approach direction
(out of the palm, towards the object), +x the closing direction (the "right" finger sits on
+x, the "left" one on −x; closing moves them towards the origin), +y completes the
right-handed frame. All lengths are metres, forces newtons, angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semgrasp.sim.clutter_scene import quaternion_wxyz

CARRIAGE = ("x", "y", "z", "yaw", "pitch", "roll")
# R_world_hand at zero joint angles: looking down (hand z = world −z), hand x = world x.
_HAND_OFFSET = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class ParallelGripperSpec:
    """Geometry and drives of the gripper (metres, kilograms, newtons, radians).

    The same spec sizes the grasp labels (`semgrasp.sim.grasp_labels.view_grasps`: opening
    limit, jaw plate = `finger_width`, finger = `finger_thickness`), so labels and physics
    trials describe one gripper.

    `max_opening`: widest separation of the finger pads; `finger_thickness` along the closing
    direction, `finger_width` across it (the jaw plate size), `finger_length` along the
    approach; `tip_depth`: how far the fingertips reach beyond the TCP; `palm_thickness` along
    the approach. `grip_force`: force limit of each finger drive; `finger_stiffness` (N/m) and
    `finger_damping` (N·s/m) its PD gains. The carriage: `arm_stiffness` (N/m, N·m/rad for the
    revolute joints), `arm_damping`, `arm_force` (its force/torque limit). `friction`: the
    finger pads' static and dynamic friction. `hand_mass`: palm mass; each carriage link
    weighs `link_mass`.
    """

    max_opening: float = 0.10
    finger_thickness: float = 0.01
    finger_width: float = 0.02
    finger_length: float = 0.05
    tip_depth: float = 0.01
    palm_thickness: float = 0.01
    grip_force: float = 40.0
    finger_stiffness: float = 10000.0
    finger_damping: float = 200.0
    arm_stiffness: float = 50000.0
    arm_damping: float = 600.0
    arm_force: float = 200.0
    friction: float = 1.0
    hand_mass: float = 0.3
    link_mass: float = 0.2


DEFAULT_GRIPPER = ParallelGripperSpec()


def euler_zyx(rotation: np.ndarray) -> tuple[float, float, float]:
    """(yaw, pitch, roll) with R = Rz(yaw) · Ry(pitch) · Rx(roll); pitch in [−π/2, π/2]."""
    pitch = math.asin(float(np.clip(-rotation[2, 0], -1.0, 1.0)))
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    return yaw, pitch, roll


def hand_frame(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """R_world_hand (3, 3) with z = `approach`, x = `closing` made perpendicular to it."""
    z = np.asarray(approach, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x = np.asarray(closing, dtype=np.float64)
    x = x - (x @ z) * z
    norm = np.linalg.norm(x)
    if norm < 1e-9:
        raise ValueError("the closing direction is parallel to the approach")
    x = x / norm
    return np.column_stack([x, np.cross(z, x), z])


def _pose(xyz=(0.0, 0.0, 0.0), rotation: np.ndarray | None = None):
    import sapien

    q = [1.0, 0.0, 0.0, 0.0] if rotation is None else quaternion_wxyz(rotation).tolist()
    return sapien.Pose([float(v) for v in xyz], q)


def _axis_frame(axis: str) -> np.ndarray:
    """A joint frame whose x axis (the axis SAPIEN's joints move along) is `axis` of the parent."""
    if axis == "x":
        return np.eye(3)
    if axis == "y":
        return np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # Rz(+90°)
    return np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # Ry(−90°)


class ParallelGripper:
    """The gripper built into `scene` (a SAPIEN scene with a PhysX system).

    Poses are T_world_hand (4, 4) in the hand frame of the module docstring. Driving methods
    only set targets (`reset` teleports); `move_to` and `wait` step the scene.
    """

    def __init__(
        self, scene, spec: ParallelGripperSpec = ParallelGripperSpec(), name: str = "gripper"
    ) -> None:
        import sapien

        self.scene, self.spec = scene, spec
        builder = scene.create_articulation_builder()
        inertia = [1e-3, 1e-3, 1e-3]
        parent = builder.create_link_builder()
        parent.set_name(f"{name}_base")
        parent.set_mass_and_inertia(spec.link_mass, sapien.Pose(), inertia)
        axes = {"x": "x", "y": "y", "z": "z", "yaw": "z", "pitch": "y", "roll": "x"}
        for joint in CARRIAGE:
            link = builder.create_link_builder(parent)
            link.set_name(f"{name}_{'hand' if joint == 'roll' else joint}")
            frame = _pose(rotation=_axis_frame(axes[joint]))
            revolute = joint in ("yaw", "pitch", "roll")
            limits = [[-2 * math.pi, 2 * math.pi]] if revolute else [[-5.0, 5.0]]
            # Child pose = parent · frame · J(q) · child_frame⁻¹. The roll joint (frame = the
            # identity) carries the hand: its child frame turns the hand to look down at q = 0.
            child = _pose(rotation=_HAND_OFFSET.T) if joint == "roll" else frame
            link.set_joint_name(f"{name}_{joint}")
            link.set_joint_properties("revolute" if revolute else "prismatic", limits, frame, child)
            if joint != "roll":
                link.set_mass_and_inertia(spec.link_mass, sapien.Pose(), inertia)
            parent = link
        hand = parent
        material = sapien.physx.PhysxMaterial(spec.friction, spec.friction, 0.0)
        palm_half = [
            spec.max_opening / 2 + spec.finger_thickness,
            spec.finger_width / 2,
            spec.palm_thickness / 2,
        ]
        palm_z = spec.tip_depth - spec.finger_length - spec.palm_thickness / 2
        hand.add_box_collision(pose=_pose((0, 0, palm_z)), half_size=palm_half, material=material)
        hand.set_mass_and_inertia(spec.hand_mass, sapien.Pose(), inertia)
        finger_half = [spec.finger_thickness / 2, spec.finger_width / 2, spec.finger_length / 2]
        finger_z = spec.tip_depth - spec.finger_length / 2
        for side, outwards in (("left", np.diag([-1.0, -1.0, 1.0])), ("right", np.eye(3))):
            # Joint frame x points outwards, so joint position = pad offset from the centre.
            finger = builder.create_link_builder(hand)
            finger.set_name(f"{name}_{side}_finger")
            finger.set_joint_name(f"{name}_{side}_finger")
            finger.set_joint_properties(
                "prismatic",
                [[0.0, spec.max_opening / 2]],
                _pose((0.0, 0.0, finger_z), outwards),
                # The finger's centre sits half its thickness outside its pad.
                _pose((spec.finger_thickness / 2, 0.0, 0.0), outwards).inv(),
            )
            finger.add_box_collision(half_size=finger_half, material=material)
        articulation = builder.build(fix_root_link=True)
        articulation.set_name(name)
        self.articulation = articulation
        self.links = {link.name.removeprefix(f"{name}_"): link for link in articulation.links}
        for link in articulation.links:
            link.set_disable_gravity(True)
        joints = {j.name.removeprefix(f"{name}_"): j for j in articulation.active_joints}
        self._arm = [joints[j] for j in CARRIAGE]
        self._fingers = [joints["left_finger"], joints["right_finger"]]
        for joint in self._arm:
            joint.set_drive_property(spec.arm_stiffness, spec.arm_damping, spec.arm_force)
        for joint in self._fingers:
            joint.set_drive_property(spec.finger_stiffness, spec.finger_damping, spec.grip_force)
        self._order = [articulation.active_joints.index(j) for j in (*self._arm, *self._fingers)]

    @property
    def hand_link(self):
        """The hand's link component (mount a camera on ``hand_link.entity``)."""
        return self.links["hand"]

    @property
    def finger_links(self) -> tuple:
        return self.links["left_finger"], self.links["right_finger"]

    def _joint_values(self, pose: np.ndarray) -> np.ndarray:
        yaw, pitch, roll = euler_zyx(np.asarray(pose)[:3, :3] @ _HAND_OFFSET.T)
        return np.array([*np.asarray(pose)[:3, 3], yaw, pitch, roll], dtype=np.float64)

    def reset(self, pose: np.ndarray, opening: float) -> None:
        """Put the hand at `pose` with the pads `opening` apart at once (no motion), at rest."""
        arm = self._joint_values(pose)
        half = float(np.clip(opening, 0.0, self.spec.max_opening)) / 2
        qpos = np.zeros(self.articulation.dof)
        qpos[self._order] = [*arm, half, half]
        self.articulation.set_qpos(qpos)
        self.articulation.set_qvel(np.zeros(self.articulation.dof))
        self.set_target(pose)
        self.open(opening)

    def set_target(self, pose: np.ndarray) -> None:
        """Drive the hand towards `pose` (T_world_hand)."""
        for joint, value in zip(self._arm, self._joint_values(pose), strict=True):
            joint.set_drive_target(float(value))

    def open(self, opening: float) -> None:
        """Drive both fingers to pads `opening` metres apart (clipped to the spec)."""
        half = float(np.clip(opening, 0.0, self.spec.max_opening)) / 2
        for joint in self._fingers:
            joint.set_drive_target(half)

    def close(self) -> None:
        """Drive both fingers together towards contact, each with at most `grip_force`."""
        for joint in self._fingers:
            joint.set_drive_target(0.0)

    @property
    def opening(self) -> float:
        """The current separation of the finger pads (metres)."""
        qpos = self.articulation.get_qpos()
        return float(qpos[self._order[-2]] + qpos[self._order[-1]])

    @property
    def pose(self) -> np.ndarray:
        """The hand's current T_world_hand."""
        return self.hand_link.entity_pose.to_transformation_matrix()

    def move_to(self, pose: np.ndarray, seconds: float) -> int:
        """Drive the hand along a straight line (and a linear blend of joint angles) to `pose`
        over `seconds`, stepping the scene; returns the number of steps. Yaw and roll turn the
        short way round."""
        start = self._targets()
        goal = self._joint_values(pose)
        for k in (3, 5):  # yaw, roll: the equivalent angle nearest to the current target
            goal[k] = start[k] + (goal[k] - start[k] + math.pi) % (2 * math.pi) - math.pi
        steps = max(1, round(seconds / self.scene.timestep))
        for k in range(1, steps + 1):
            values = start + (goal - start) * (k / steps)
            for joint, value in zip(self._arm, values, strict=True):
                joint.set_drive_target(float(value))
            self.scene.step()
        return steps

    def _targets(self) -> np.ndarray:
        return np.array([float(np.ravel(j.drive_target)[0]) for j in self._arm])

    def wait(self, seconds: float) -> int:
        """Step the scene for `seconds` with the current targets; returns the number of steps."""
        steps = max(1, round(seconds / self.scene.timestep))
        for _ in range(steps):
            self.scene.step()
        return steps

    def touching(self) -> tuple[set, set]:
        """The entities in contact with the left and with the right finger, from the scene's
        last step (contacts with a positive impulse or a separation under 1 mm)."""
        left, right = (link.entity for link in self.finger_links)
        touches: tuple[set, set] = (set(), set())
        for contact in self.scene.get_contacts():
            entities = [body.entity for body in contact.bodies]
            if not any(
                np.linalg.norm(p.impulse) > 0 or p.separation < 1e-3 for p in contact.points
            ):
                continue
            for side, finger in enumerate((left, right)):
                if finger in entities:
                    other = entities[1] if entities[0] is finger else entities[0]
                    touches[side].add(other)
        return touches

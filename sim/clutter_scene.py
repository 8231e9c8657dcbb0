"""Clutter on a table: settle catalogue objects with PhysX, render them with SAPIEN.

Physics and rendering live in separate SAPIEN scenes on purpose. Each call of `settle` builds
a fresh physics-only scene, so the same objects and seed always settle to the same poses
(PhysX results depend on a scene's history once bodies have been added and removed). The
`ClutterRenderer` keeps one render scene and its camera for its whole life — a new render scene
costs seconds of shader setup on a software driver — and shows the settled objects as
kinematic visual bodies. Rendering the same poses gives byte-identical pixels.

World frame: +z up, the table top is the plane z = 0 centred on the origin, `TABLE_HALF_SIZE`
metres each side. Camera poses are T_world_camera in the OpenCV optical frame
(`semgrasp.sim.camera_geometry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import semgrasp.sim  # noqa: F401  (points Vulkan at the installed driver before sapien loads)
from semgrasp.datasets.catalogue import Catalogue, SampledObject
from semgrasp.sim.camera_geometry import intrinsics, optical_to_sapien

# The camera shader packs a renderer can use: ``forward`` (semgrasp's own, sim/shaders/forward:
# one pass, no image-based-lighting table, so a process's first picture takes 0.3-0.7 s instead
# of the ~6 s SAPIEN's ``default`` pack spends computing that table on a software driver; the
# pictures differ from ``default``'s by < 2 grey levels on average) or SAPIEN's ``default``
# (clutter-v1's images).
SHADERS = ("forward", "default")
DEFAULT_SHADER = "forward"


def shader_dir(shader: str) -> str:
    """What `sapien.render.set_camera_shader_dir` takes for `shader` (a name of `SHADERS`)."""
    from pathlib import Path

    if shader not in SHADERS:
        raise ValueError(f"shader must be one of {', '.join(SHADERS)}, not {shader!r}")
    return str(Path(__file__).with_name("shaders") / shader) if shader == "forward" else shader


TABLE_HALF_SIZE = (0.35, 0.35)
TABLE_THICKNESS = 0.03
TIMESTEP = 1.0 / 240.0
LINEAR_DAMPING = 0.3
ANGULAR_DAMPING = 1.5
QUIET_CHECKS = 3  # consecutive resting checks before a scene counts as settled
# Wood, light wood, white laminate, grey, dark grey, green felt.
TABLE_COLOURS = np.array(
    [
        [0.55, 0.38, 0.22],
        [0.78, 0.64, 0.45],
        [0.88, 0.88, 0.85],
        [0.6, 0.6, 0.62],
        [0.3, 0.3, 0.32],
        [0.2, 0.42, 0.28],
    ]
)


@dataclass(frozen=True)
class SettleResult:
    """Final object poses (N, 4, 4) T_world_object, which objects stayed on the table, the
    number of physics steps run and the largest speed (m/s) left at the end."""

    poses: np.ndarray
    on_table: np.ndarray
    steps: int
    max_speed: float


@dataclass(frozen=True)
class RenderedView:
    """One rendered frame: RGB (H, W, 3) uint8; depth (H, W) float32 metres along the optical
    axis (0 where nothing was hit); `objects` (H, W) int32 with 0 = table or background and
    i + 1 = object i; intrinsics K and pose T_world_camera (optical frame)."""

    rgb: np.ndarray
    depth: np.ndarray
    objects: np.ndarray
    K: np.ndarray
    pose: np.ndarray


def quaternion_wxyz(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def sapien_pose(matrix: np.ndarray):
    import sapien

    return sapien.Pose(
        np.asarray(matrix[:3, 3], dtype=np.float64).tolist(),
        quaternion_wxyz(np.asarray(matrix[:3, :3], dtype=np.float64)).tolist(),
    )


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _resting_rotation(obj: SampledObject, rng: np.random.Generator) -> np.ndarray:
    """A rotation that stands the object on one of its box faces (thinnest axis up most often)
    with a random yaw, so discrete layouts settle where they are dropped."""
    order = np.argsort(obj.half_extents)
    up_axis = order[rng.choice(3, p=[0.6, 0.25, 0.15])]
    basis = np.eye(3)
    # Map object axis `up_axis` onto world z with a proper rotation.
    others = [k for k in range(3) if k != up_axis]
    frame = np.column_stack([basis[others[0]], basis[others[1]], basis[up_axis]])
    if np.linalg.det(frame) < 0:
        frame[:, 0] *= -1
    yaw = rng.uniform(-math.pi, math.pi)
    c, s = math.cos(yaw), math.sin(yaw)
    yaw_matrix = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw_matrix @ frame.T


def initial_poses(
    objects: list[SampledObject],
    layout: str,
    rng: np.random.Generator,
    *,
    spawn_radius: float = 0.05,
    area_half_size: float = 0.27,
    min_gap: float = 0.02,
) -> tuple[np.ndarray, np.ndarray]:
    """Drop poses (N, 4, 4) for `layout` ``"dense"`` or ``"discrete"``, and which objects got one.

    Dense: random orientations over a disc of `spawn_radius`, each object just above those
    already dropped under it, so the objects pile up touching and partly stacked. Discrete:
    resting orientations at points of a square of `area_half_size` whose footprints stay
    `min_gap` apart (objects that find no room in 200 tries are left out).
    """
    poses = np.tile(np.eye(4), (len(objects), 1, 1))
    placed = np.ones(len(objects), dtype=bool)
    if layout == "dense":
        placed_tops: list[tuple[np.ndarray, float, float]] = []  # (xy, radius, top z)
        for i, obj in enumerate(objects):
            radius = obj.bounding_radius
            angle, r = rng.uniform(0, 2 * math.pi), spawn_radius * math.sqrt(rng.uniform())
            xy = np.array([r * math.cos(angle), r * math.sin(angle)])
            # Drop just above whatever was already dropped under this footprint: a low pile,
            # no initial overlap, nothing thrown far by a long fall.
            floor = max(
                (top for c, rr, top in placed_tops if np.linalg.norm(xy - c) < radius + rr),
                default=0.0,
            )
            z = floor + radius + 0.003
            poses[i, :3, :3] = _random_rotation(rng)
            poses[i, :3, 3] = [xy[0], xy[1], z]
            placed_tops.append((xy, radius, z + radius))
    elif layout == "discrete":
        centres: list[tuple[np.ndarray, float]] = []
        for i, obj in enumerate(objects):
            rotation = _resting_rotation(obj, rng)
            footprint = float(np.linalg.norm((np.abs(rotation) @ obj.half_extents)[:2]))
            # An object wider than the area can only go at its centre (no negative range).
            bound = max(area_half_size - footprint, 0.0)
            for _ in range(200):
                xy = rng.uniform(-bound, bound, 2)
                if all(np.linalg.norm(xy - c) >= footprint + f + min_gap for c, f in centres):
                    break
            else:
                placed[i] = False
                continue
            centres.append((xy, footprint))
            half_height = float((np.abs(rotation) @ obj.half_extents)[2])
            poses[i, :3, :3] = rotation
            poses[i, :3, 3] = [xy[0], xy[1], half_height + 0.002]
    else:
        raise ValueError(f"layout must be 'dense' or 'discrete', not {layout!r}")
    return poses, placed


def _add_collision_shapes(builder, obj: SampledObject, material) -> None:
    import sapien

    volume = sum(part.volume for part in obj.parts)
    density = obj.mass / volume
    for part in obj.parts:
        pose = sapien.Pose(list(part.centre))
        if part.shape == "box":
            builder.add_box_collision(
                pose=pose, half_size=list(part.half_size), material=material, density=density
            )
        elif part.shape == "sphere":
            builder.add_sphere_collision(
                pose=pose, radius=part.half_size[0], material=material, density=density
            )
        elif part.shape == "cylinder":
            builder.add_cylinder_collision(
                pose=pose,
                radius=part.half_size[1],
                half_length=part.half_size[0],
                material=material,
                density=density,
            )
        else:
            builder.add_capsule_collision(
                pose=pose,
                radius=part.half_size[1],
                half_length=part.half_size[0],
                material=material,
                density=density,
            )


def physics_scene(objects: list[SampledObject], poses: np.ndarray):
    """A fresh physics-only SAPIEN scene: the table (the plane z = 0) and `objects` at
    `poses` (T_world_object, (N, 4, 4)) as damped dynamic bodies. Returns (scene, entities).

    Built anew for every use, never reused: PhysX results depend on a scene's history.
    """
    import sapien

    scene = sapien.Scene([sapien.physx.PhysxCpuSystem()])
    scene.set_timestep(TIMESTEP)
    scene.add_ground(0.0, render=False, material=sapien.physx.PhysxMaterial(0.6, 0.5, 0.0))
    entities = []
    for obj, pose in zip(objects, poses, strict=True):
        builder = scene.create_actor_builder()
        material = sapien.physx.PhysxMaterial(obj.friction, 0.8 * obj.friction, 0.05)
        _add_collision_shapes(builder, obj, material)
        entity = builder.build(name=obj.class_name)
        entity.set_pose(sapien_pose(pose))
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        body.set_linear_damping(LINEAR_DAMPING)
        body.set_angular_damping(ANGULAR_DAMPING)
        entities.append(entity)
    return scene, entities


def settle(
    objects: list[SampledObject],
    poses: np.ndarray,
    *,
    max_steps: int = 2400,
    speed_tolerance: float = 5e-3,
    check_every: int = 10,
) -> SettleResult:
    """Drop `objects` from `poses` onto the table and step PhysX until they rest.

    Resting means every linear speed below `speed_tolerance` m/s and every angular speed
    below 10 × that in rad/s at `QUIET_CHECKS` consecutive checks `check_every` steps apart,
    or `max_steps` reached.
    Objects whose centre ends off the table top (or below it) are flagged in `on_table`.
    """
    import sapien

    scene, entities = physics_scene(objects, poses)
    dynamic = sapien.physx.PhysxRigidDynamicComponent
    bodies = [(entity, entity.find_component_by_type(dynamic)) for entity in entities]
    steps, speed, quiet = 0, math.inf, 0
    while steps < max_steps and quiet < QUIET_CHECKS:
        for _ in range(check_every):
            scene.step()
        steps += check_every
        linear = max((np.linalg.norm(b.linear_velocity) for _, b in bodies), default=0.0)
        angular = max((np.linalg.norm(b.angular_velocity) for _, b in bodies), default=0.0)
        speed = float(linear)
        resting = linear < speed_tolerance and angular < 10 * speed_tolerance
        quiet = quiet + 1 if resting else 0
    final = (
        np.stack([e.pose.to_transformation_matrix() for e, _ in bodies])
        if bodies
        else np.zeros((0, 4, 4))
    )
    half = np.array(TABLE_HALF_SIZE)
    on_table = np.array(
        [bool(np.all(np.abs(p[:2, 3]) < half) and p[2, 3] > 0.0) for p in final], dtype=bool
    )
    return SettleResult(final, on_table, steps, speed)


def scene_objects(
    catalogue: Catalogue, count: int, rng: np.random.Generator
) -> list[SampledObject]:
    """`count` objects of classes drawn uniformly from the catalogue."""
    classes = rng.integers(len(catalogue.classes), size=count)
    return [catalogue.sample(int(c), rng) for c in classes]


# Scene layouts by name: (the `initial_poses` layout, its options). ``stacked`` is the dense
# drop over a disc a third as wide, so objects land on one another.
LAYOUTS: dict[str, tuple[str, dict[str, float]]] = {
    "dense": ("dense", {}),
    "stacked": ("dense", {"spawn_radius": 0.017}),
    "discrete": ("discrete", {}),
}


def settled_scene(
    objects: list[SampledObject], layout: str, rng: np.random.Generator, **layout_options
) -> tuple[list[SampledObject], np.ndarray]:
    """Drop `objects` in `layout` (a name of `LAYOUTS`), let them settle, and keep those that
    stay on the table: (objects, T_world_object poses (N, 4, 4)). `layout_options` override
    the layout's `initial_poses` options."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, not {layout!r}")
    base, options = LAYOUTS[layout]
    poses, placed = initial_poses(objects, base, rng, **{**options, **layout_options})
    objects = [o for o, p in zip(objects, placed, strict=True) if p]
    settled = settle(objects, poses[placed])
    keep = settled.on_table
    return [o for o, k in zip(objects, keep, strict=True) if k], settled.poses[keep]


def perturb_poses(poses: np.ndarray, amount: float, rng: np.random.Generator) -> np.ndarray:
    """`poses` (N, 4, 4) each moved by up to `amount` metres along every axis and turned by
    up to `amount` radians about every axis (uniform draws from `rng`): a nudge far below any
    physical meaning, of the size of the floating-point detail in which two CPUs' PhysX runs
    differ, to measure how sensitive an outcome is to it."""
    from semgrasp.sim.robot import rotation_xyz

    moved = np.array(poses, dtype=np.float64, copy=True)
    for pose in moved:
        angles = rng.uniform(-amount, amount, 3)
        pose[:3, :3] = rotation_xyz(tuple(float(a) for a in angles)) @ pose[:3, :3]
        pose[:3, 3] += rng.uniform(-amount, amount, 3)
    return moved


def surface_texture(
    kind: str, colour: tuple[float, float, float], rng: np.random.Generator, size: int = 64
) -> np.ndarray | None:
    """An RGBA uint8 texture painting pattern `kind` on `colour`, or None for ``"plain"``."""
    if kind == "plain":
        return None
    base = np.array(colour)
    other = np.clip(base * rng.uniform(0.35, 0.7) + rng.uniform(0.0, 0.35), 0.0, 1.0)
    yy, xx = np.mgrid[0:size, 0:size]
    if kind == "stripes":
        period = int(rng.integers(6, 16))
        mask = (yy // (period // 2)) % 2 == 0
    elif kind == "checker":
        period = int(rng.integers(8, 20))
        mask = ((yy // period) + (xx // period)) % 2 == 0
    elif kind == "speckle":
        mask = rng.uniform(size=(size, size)) < 0.2
    else:
        raise ValueError(f"unknown texture {kind!r}")
    rgb = np.where(mask[..., None], other, base)
    if kind == "speckle":
        rgb = np.clip(rgb + rng.normal(0, 0.03, rgb.shape), 0, 1)
    alpha = np.ones((size, size, 1))
    return (np.concatenate([rgb, alpha], axis=2) * 255).round().astype(np.uint8)


class ClutterRenderer:
    """A SAPIEN render scene with a table, lights and one camera of fixed size.

    `fovy` is the vertical field of view in radians; `shader` a camera shader pack of
    `SHADERS`. Call `set_environment` (lighting, table and floor look), `set_objects` (bodies
    at their settled poses) and then `render` for each camera pose.
    """

    def __init__(
        self,
        width: int,
        height: int,
        fovy: float = math.radians(50.0),
        shader: str = DEFAULT_SHADER,
    ) -> None:
        import sapien

        self._sapien = sapien
        self.width, self.height, self.fovy, self.shader = width, height, fovy, shader
        sapien.render.set_camera_shader_dir(shader_dir(shader))  # for the camera made below
        self.scene = sapien.Scene()
        self.camera = self.scene.add_camera("camera", width, height, fovy, 0.02, 5.0)
        self.K = intrinsics(width, height, fovy)
        self._environment: list = []
        self._lights: list = []
        self._objects: list = []
        self._id_to_index: dict[int, int] = {}

    def _visual_entity(self, parts, material, name: str):
        sapien = self._sapien
        builder = self.scene.create_actor_builder()
        for shape, half_size, centre in parts:
            pose = sapien.Pose(list(centre))
            if shape == "box":
                builder.add_box_visual(pose=pose, half_size=list(half_size), material=material)
            elif shape == "sphere":
                builder.add_sphere_visual(pose=pose, radius=half_size[0], material=material)
            elif shape == "cylinder":
                builder.add_cylinder_visual(
                    pose=pose, radius=half_size[1], half_length=half_size[0], material=material
                )
            else:
                builder.add_capsule_visual(
                    pose=pose, radius=half_size[1], half_length=half_size[0], material=material
                )
        return builder.build_kinematic(name=name)

    def _material(self, colour, roughness: float, metallic: float, texture: np.ndarray | None):
        render = self._sapien.render
        if texture is None:
            return render.RenderMaterial(
                base_color=[*colour, 1.0], roughness=roughness, metallic=metallic
            )
        material = render.RenderMaterial(
            base_color=[1.0, 1.0, 1.0, 1.0], roughness=roughness, metallic=metallic
        )
        material.base_color_texture = render.RenderTexture2D(texture, "R8G8B8A8Unorm")
        return material

    def set_environment(self, rng: np.random.Generator) -> None:
        """Vary lighting (ambient level, sun direction and strength) and the table and floor."""
        for entity in self._environment:
            self.scene.remove_actor(entity)
        for light in self._lights:
            self.scene.remove_light(light)
        ambient = rng.uniform(0.25, 0.5) * rng.uniform(0.9, 1.1, 3)
        self.scene.set_ambient_light(ambient.tolist())
        azimuth, elevation = rng.uniform(0, 2 * math.pi), rng.uniform(math.radians(40), 1.5)
        direction = [
            -math.cos(elevation) * math.cos(azimuth),
            -math.cos(elevation) * math.sin(azimuth),
            -math.sin(elevation),
        ]
        strength = rng.uniform(0.5, 1.0) * rng.uniform(0.9, 1.1, 3)
        self._lights = [
            self.scene.add_directional_light(direction, strength.tolist(), shadow=False)
        ]
        base = TABLE_COLOURS[int(rng.integers(len(TABLE_COLOURS)))]
        table_colour = tuple(float(v) for v in np.clip(base + rng.uniform(-0.06, 0.06, 3), 0, 1))
        pattern = str(rng.choice(["plain", "speckle", "checker"], p=[0.5, 0.3, 0.2]))
        table_material = self._material(
            table_colour,
            float(rng.uniform(0.5, 0.9)),
            0.0,
            surface_texture(pattern, table_colour, rng),
        )
        half = (*TABLE_HALF_SIZE, TABLE_THICKNESS / 2)
        table = self._visual_entity(
            [("box", half, (0.0, 0.0, -TABLE_THICKNESS / 2))], table_material, "table"
        )
        floor_colour = tuple(float(v) for v in rng.uniform(0.1, 0.6, 3))
        floor = self._visual_entity(
            [("box", (3.0, 3.0, 0.01), (0.0, 0.0, -0.76))],
            self._material(floor_colour, 0.9, 0.0, None),
            "floor",
        )
        self._environment = [table, floor]

    def set_objects(
        self, objects: list[SampledObject], poses: np.ndarray, rng: np.random.Generator
    ) -> None:
        """Show `objects` at `poses` (N, 4, 4), replacing those shown before."""
        for entity in self._objects:
            self.scene.remove_actor(entity)
        self._objects, self._id_to_index = [], {}
        for index, (obj, pose) in enumerate(zip(objects, poses, strict=True)):
            textured = obj.texture if obj.parts[0].shape in ("box", "sphere") else "plain"
            material = self._material(
                obj.colour, obj.roughness, obj.metallic, surface_texture(textured, obj.colour, rng)
            )
            parts = [(p.shape, p.half_size, p.centre) for p in obj.parts]
            entity = self._visual_entity(parts, material, f"{index}:{obj.class_name}")
            entity.set_pose(sapien_pose(pose))
            self._objects.append(entity)
            self._id_to_index[entity.per_scene_id] = index + 1

    def move_objects(self, poses: np.ndarray) -> None:
        """Move the objects shown by `set_objects` to `poses` (N, 4, 4), e.g. from physics."""
        for entity, pose in zip(self._objects, poses, strict=True):
            entity.set_pose(sapien_pose(pose))

    def render(self, pose: np.ndarray) -> RenderedView:
        """Render from camera pose T_world_camera (optical frame)."""
        self.camera.entity.set_pose(sapien_pose(optical_to_sapien(pose)))
        self.scene.update_render()
        self.camera.take_picture()
        colour = self.camera.get_picture("Color")
        position = self.camera.get_picture("Position")
        entity_ids = self.camera.get_picture("Segmentation")[..., 1]
        rgb = (np.clip(colour[..., :3], 0.0, 1.0) * 255.0).round().astype(np.uint8)
        depth = np.ascontiguousarray(-position[..., 2], dtype=np.float32)
        lookup = np.zeros(int(entity_ids.max()) + 1, dtype=np.int32)
        for entity_id, index in self._id_to_index.items():
            if entity_id < lookup.size:
                lookup[entity_id] = index
        return RenderedView(rgb, depth, lookup[entity_ids], self.K.copy(), np.array(pose))

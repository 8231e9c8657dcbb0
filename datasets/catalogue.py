"""The object catalogue: classes of everyday-like objects built from primitives.

The catalogue is data (``catalogue.yaml`` beside this file, or a YAML of the user's with the
same fields); this module validates it, samples concrete objects from it, and gives each
object's antipodal grasp candidates in its own frame. Units are metres, kilograms and radians;
part frames follow SAPIEN's primitives (a cylinder's and a capsule's axis is local x). Nothing
here imports SAPIEN: the simulation (`semgrasp.sim`) builds bodies from these objects.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.config import read_yaml
from semgrasp.core.errors import DataError

DEFAULT_CATALOGUE = Path(__file__).with_name("catalogue.yaml")
SHAPES = {
    "box": ("x", "y", "z"),
    "cylinder": ("length", "diameter"),
    "capsule": ("length", "diameter"),
    "sphere": ("diameter",),
}
TEXTURES = ("plain", "stripes", "checker", "speckle")
SIDES = {
    "+x": (0, 1.0),
    "-x": (0, -1.0),
    "+y": (1, 1.0),
    "-y": (1, -1.0),
    "+z": (2, 1.0),
    "-z": (2, -1.0),
}


@dataclass(frozen=True)
class PartSpec:
    shape: str
    size: dict[str, tuple[float, float]]
    attach: tuple[int, str] | None = None
    graspable: bool = True


@dataclass(frozen=True)
class ClassSpec:
    name: str
    parts: tuple[PartSpec, ...]
    colours: tuple[tuple[float, float, float], ...]
    colour_jitter: float
    texture: str
    roughness: tuple[float, float]
    metallic: tuple[float, float]
    density: float
    friction: tuple[float, float]


@dataclass(frozen=True)
class Part:
    """A primitive of a sampled object, axis-aligned in the object frame.

    `half_size` is (hx, hy, hz) for a box, (half_length, radius) for a cylinder or capsule
    (a capsule's half_length excludes its hemispherical caps, as in SAPIEN), (radius,) for a
    sphere. `centre` is the part's centre in the object frame (metres). `joined_axes` are
    the object-frame axes along which another part touches this one: a jaw closing along
    such an axis would hit the other part.
    """

    shape: str
    half_size: tuple[float, ...]
    centre: tuple[float, float, float]
    graspable: bool = True
    joined_axes: tuple[int, ...] = ()

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents of the part's axis-aligned box in the object frame."""
        if self.shape == "box":
            return np.array(self.half_size)
        if self.shape == "sphere":
            return np.full(3, self.half_size[0])
        half_length, radius = self.half_size
        along = half_length + (radius if self.shape == "capsule" else 0.0)
        return np.array([along, radius, radius])

    @property
    def volume(self) -> float:
        if self.shape == "box":
            return float(8 * np.prod(self.half_size))
        if self.shape == "sphere":
            return 4 / 3 * math.pi * self.half_size[0] ** 3
        half_length, radius = self.half_size
        caps = 4 / 3 * math.pi * radius**3 if self.shape == "capsule" else 0.0
        return math.pi * radius**2 * 2 * half_length + caps


@dataclass(frozen=True)
class SampledObject:
    """One concrete object: its parts and its look and physics (colour RGB in [0, 1])."""

    class_name: str
    class_id: int
    parts: tuple[Part, ...]
    colour: tuple[float, float, float]
    texture: str
    roughness: float
    metallic: float
    mass: float
    friction: float

    @property
    def half_extents(self) -> np.ndarray:
        """Half extents of the object's axis-aligned bounding box around its frame origin."""
        lows = [np.array(p.centre) - p.half_extents for p in self.parts]
        highs = [np.array(p.centre) + p.half_extents for p in self.parts]
        return np.maximum(np.abs(np.min(lows, axis=0)), np.abs(np.max(highs, axis=0)))

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.half_extents))


@dataclass(frozen=True)
class GraspCandidate:
    """An antipodal grasp on an object, in the object frame.

    `kind` says how the closing direction is fixed: ``"axis"`` — along `direction`;
    ``"radial"`` — any direction perpendicular to `direction` (a cylinder's axis), chosen per
    view; ``"free"`` — any direction (a sphere), chosen per view. `width` is the object's
    thickness between the jaws (metres); `centre` the grasp point (object frame, metres).
    """

    centre: tuple[float, float, float]
    direction: tuple[float, float, float]
    kind: str
    width: float
    part: int


@dataclass
class Catalogue:
    classes: list[ClassSpec] = field(default_factory=list)
    source: str | None = None

    @property
    def class_names(self) -> list[str]:
        """Class names in id order; id 0 is the background, so class i has id i + 1."""
        return [spec.name for spec in self.classes]

    @property
    def label_names(self) -> list[str]:
        """The class list of label maps rendered from this catalogue: ``_background_`` (id 0),
        then `class_names`."""
        from semgrasp.datasets.sample import BACKGROUND

        return [BACKGROUND, *self.class_names]

    def sample(self, class_index: int, rng: np.random.Generator) -> SampledObject:
        """Draw a concrete object of class `class_index` (0-based) from its distributions."""
        return sample_object(self.classes[class_index], class_index + 1, rng)


def _range(value: Any, file: str, where: str) -> tuple[float, float]:
    if isinstance(value, int | float):
        return float(value), float(value)
    if (
        not isinstance(value, list | tuple)
        or len(value) != 2
        or not all(isinstance(v, int | float) for v in value)
    ):
        raise DataError(file, where, f"expected a number or [low, high], got {value!r}")
    low, high = float(value[0]), float(value[1])
    if low > high or low < 0:
        raise DataError(file, where, f"range [{low}, {high}] must have 0 <= low <= high")
    return low, high


def _part(raw: Any, index: int, file: str, where: str) -> PartSpec:
    if not isinstance(raw, dict):
        raise DataError(file, where, "a part must be a mapping")
    shape = raw.get("shape")
    if shape not in SHAPES:
        raise DataError(file, f"{where}.shape", f"{shape!r} is not one of {sorted(SHAPES)}")
    size_raw = raw.get("size") or {}
    missing = [key for key in SHAPES[shape] if key not in size_raw]
    if missing:
        raise DataError(file, f"{where}.size", f"a {shape} needs {', '.join(missing)}")
    size = {key: _range(size_raw[key], file, f"{where}.size.{key}") for key in SHAPES[shape]}
    if size.get("diameter", (0, 0))[0] <= 0 and shape != "box":
        raise DataError(file, f"{where}.size.diameter", "must be positive")
    attach = None
    if "attach" in raw:
        spec = raw["attach"]
        if (
            not isinstance(spec, dict)
            or spec.get("side") not in SIDES
            or not isinstance(spec.get("to"), int)
            or not 0 <= spec["to"] < index
        ):
            raise DataError(
                file,
                f"{where}.attach",
                f"needs to: an earlier part index and side: one of {list(SIDES)}",
            )
        attach = (spec["to"], spec["side"])
    return PartSpec(shape, size, attach, bool(raw.get("graspable", True)))


def load_catalogue(path: str | os.PathLike[str] | None = None) -> Catalogue:
    """Read and validate a catalogue YAML (the bundled one by default)."""
    path = Path(path) if path is not None else DEFAULT_CATALOGUE
    file = str(path)
    data = read_yaml(path)
    raw_classes = data.get("classes")
    if not isinstance(raw_classes, list) or not raw_classes:
        raise DataError(file, "classes", "a non-empty list of classes is required")
    classes = []
    seen = set()
    for i, raw in enumerate(raw_classes):
        where = f"classes[{i}]"
        if not isinstance(raw, dict) or not isinstance(raw.get("name"), str):
            raise DataError(file, where, "each class needs a name")
        name = raw["name"]
        if name in seen:
            raise DataError(file, f"{where}.name", f"duplicate class {name!r}")
        seen.add(name)
        parts_raw = raw.get("parts")
        if not isinstance(parts_raw, list) or not parts_raw:
            raise DataError(file, f"{where}.parts", "at least one part is required")
        parts = tuple(_part(p, j, file, f"{where}.parts[{j}]") for j, p in enumerate(parts_raw))
        colours_raw = raw.get("colours")
        if (
            not isinstance(colours_raw, list)
            or not colours_raw
            or any(not isinstance(c, list) or len(c) != 3 for c in colours_raw)
        ):
            raise DataError(file, f"{where}.colours", "a list of [r, g, b] colours is required")
        texture = raw.get("texture", "plain")
        if texture not in TEXTURES:
            raise DataError(file, f"{where}.texture", f"{texture!r} is not one of {TEXTURES}")
        density = raw.get("density")
        if not isinstance(density, int | float) or density <= 0:
            raise DataError(file, f"{where}.density", "a positive density (kg/m^3) is required")
        classes.append(
            ClassSpec(
                name=name,
                parts=parts,
                colours=tuple(tuple(float(v) for v in c) for c in colours_raw),
                colour_jitter=float(raw.get("colour_jitter", 0.0)),
                texture=texture,
                roughness=_range(raw.get("roughness", 0.5), file, f"{where}.roughness"),
                metallic=_range(raw.get("metallic", 0.0), file, f"{where}.metallic"),
                density=float(density),
                friction=_range(raw.get("friction", 0.6), file, f"{where}.friction"),
            )
        )
    return Catalogue(classes, file)


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def sample_object(spec: ClassSpec, class_id: int, rng: np.random.Generator) -> SampledObject:
    """Sample sizes, colour and material of one object of class `spec`."""
    parts: list[Part] = []
    for part_spec in spec.parts:
        size = {key: _uniform(rng, bounds) for key, bounds in part_spec.size.items()}
        if part_spec.shape == "box":
            half = (size["x"] / 2, size["y"] / 2, size["z"] / 2)
        elif part_spec.shape == "sphere":
            half = (size["diameter"] / 2,)
        else:
            radius = size["diameter"] / 2
            half_length = size["length"] / 2
            if part_spec.shape == "capsule":
                half_length = max(half_length - radius, 1e-4)
            half = (half_length, radius)
        part = Part(part_spec.shape, half, (0.0, 0.0, 0.0), part_spec.graspable)
        if part_spec.attach is not None:
            parent = parts[part_spec.attach[0]]
            axis, sign = SIDES[part_spec.attach[1]]
            centre = np.array(parent.centre)
            centre[axis] += sign * (parent.half_extents[axis] + part.half_extents[axis])
            part = Part(part.shape, half, tuple(float(v) for v in centre), part.graspable)
        parts.append(part)
    joined: list[set[int]] = [set() for _ in parts]
    for index, part_spec in enumerate(spec.parts):
        if part_spec.attach is not None:
            axis = SIDES[part_spec.attach[1]][0]
            joined[index].add(axis)
            joined[part_spec.attach[0]].add(axis)
    # Put the object frame at the parts' volume-weighted centre, so it spins about its middle.
    volumes = np.array([p.volume for p in parts])
    centroid = (volumes[:, None] * np.array([p.centre for p in parts])).sum(0) / volumes.sum()
    parts = [
        Part(
            p.shape,
            p.half_size,
            tuple(float(v) for v in np.array(p.centre) - centroid),
            p.graspable,
            tuple(sorted(joined[i])),
        )
        for i, p in enumerate(parts)
    ]
    base = np.array(spec.colours[int(rng.integers(len(spec.colours)))])
    colour = np.clip(base + rng.uniform(-spec.colour_jitter, spec.colour_jitter, 3), 0.0, 1.0)
    return SampledObject(
        class_name=spec.name,
        class_id=class_id,
        parts=tuple(parts),
        colour=tuple(float(c) for c in colour),
        texture=spec.texture,
        roughness=_uniform(rng, spec.roughness),
        metallic=_uniform(rng, spec.metallic),
        mass=float(spec.density * volumes.sum()),
        friction=_uniform(rng, spec.friction),
    )


def grasp_candidates(
    obj: SampledObject,
    *,
    max_opening: float = 0.10,
    clearance: float = 0.01,
    spacing: float = 0.02,
    max_per_axis: int = 5,
) -> list[GraspCandidate]:
    """Antipodal grasp candidates in the object frame.

    Boxes: across each pair of opposite faces whose separation plus 2 × `clearance` fits the
    gripper's `max_opening`, at points spaced `spacing` apart along the longest remaining
    edge. Cylinders and capsules: across the diameter (radial, at points along the axis), and
    along the axis when the whole length fits. Spheres: across the diameter in any direction.
    Never closing along an axis where parts join. At most `max_per_axis` points per line of
    candidates, centred on the part.
    """
    candidates: list[GraspCandidate] = []

    def line(centre: np.ndarray, along: int, half_span: float) -> list[np.ndarray]:
        count = int(min(max_per_axis, max(1, 1 + math.floor(2 * half_span / spacing))))
        offsets = np.linspace(-half_span, half_span, count) if count > 1 else np.zeros(1)
        points = []
        for offset in offsets:
            point = centre.copy()
            point[along] += offset
            points.append(point)
        return points

    fits = lambda width: width + 2 * clearance <= max_opening  # noqa: E731
    for index, part in enumerate(obj.parts):
        if not part.graspable:
            continue
        centre = np.array(part.centre)
        half = part.half_extents
        if part.shape == "box":
            for axis in range(3):
                width = 2 * half[axis]
                if not fits(width) or axis in part.joined_axes:
                    continue
                others = [k for k in range(3) if k != axis]
                along = max(others, key=lambda k: half[k])
                span = max(half[along] - spacing / 2, 0.0)
                direction = tuple(float(v) for v in np.eye(3)[axis])
                candidates += [
                    GraspCandidate(tuple(map(float, p)), direction, "axis", width, index)
                    for p in line(centre, along, span)
                ]
        elif part.shape in ("cylinder", "capsule"):
            half_length, radius = part.half_size
            if fits(2 * radius):
                span = max(half_length - spacing / 2, 0.0)
                candidates += [
                    GraspCandidate(
                        tuple(map(float, p)), (1.0, 0.0, 0.0), "radial", 2 * radius, index
                    )
                    for p in line(centre, 0, span)
                ]
            if fits(2 * half[0]) and 0 not in part.joined_axes:
                candidates.append(
                    GraspCandidate(
                        tuple(map(float, centre)),
                        (1.0, 0.0, 0.0),
                        "axis",
                        float(2 * half[0]),
                        index,
                    )
                )
        elif part.shape == "sphere" and fits(2 * part.half_size[0]):
            candidates.append(
                GraspCandidate(
                    tuple(map(float, centre)), (0.0, 0.0, 1.0), "free", 2 * part.half_size[0], index
                )
            )
    return candidates

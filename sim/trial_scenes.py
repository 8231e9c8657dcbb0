"""Simulated scenes as data: the start state of each trial (or benchmark scene), drawn once
and stored.

A `TrialScene` is what a trial decides before any method runs: the objects (sampled sizes,
colours, physics), their settled poses, the renderer's draws (the state of the scene's numpy
generator when the look is drawn: lighting, table, textures) and, for a trial, the tool's
start pose, the target the protocol drew and the draws it rejected. Settling runs PhysX (and
the grasp trials' target draw rehearses grasps in it), whose floating-point detail differs
between CPUs, so two machines that draw the scenes themselves start from different states;
two machines that read one scene file start from the same one — the objects at the same
poses to the last bit — and differ only in what runs after.

Three kinds of file (`KINDS`), one format: ``sim.grasp_scenes`` (`semgrasp sim scenes`, then
``sim grasp --scenes FILE``), ``sim.viewpoint_scenes`` (``sim scenes --kind viewpoint``, then
``sim viewpoint --scenes FILE``) and ``sim.image_scenes`` (a benchmark's settled scenes, which
`semgrasp synth --benchmark` renders and labels). The file is JSON: the kind, the settings the
scenes depend on, the seed, the run's hand-eye estimate, and per scene its objects, poses
(rows of T_world_object, metres), the look and — for trials — the tool pose and the target.
Floats are written as Python's shortest round-trip form, so reading gives back the very
float64 values; the JSON text is a function of the scenes only (no time or host in it), so its
sha256 names them. A name ending ``.gz`` is that text gzipped (the hash is still the text's,
whatever the compressor).
"""

from __future__ import annotations

import gzip
import hashlib
import json
import math
import os
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.datasets.catalogue import Part, SampledObject

SCHEMA = 1


def _number(value: Any, low: float = 0.0) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value >= low


def _size(value: Any) -> bool:
    return (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(x, int) and 8 <= x <= 4096 for x in value)
    )


def _range(check: Callable[[Any], bool]) -> Callable[[Any], bool]:
    return lambda v: isinstance(v, list) and len(v) == 2 and all(map(check, v)) and v[0] <= v[1]


@dataclass(frozen=True)
class SceneKind:
    """A kind of scene file: its `tag` (the file's ``kind``), what its scenes are (`what`),
    the settings they depend on with the check of each value (the rest of a run's settings —
    opening, timing, the centring rule — are the run's own), the `execution` settings the
    scenes' stored rehearsals were made with (a trial whose own differ rehearses afresh), and
    whether its scenes are a trial's (a tool start pose, a target) or a benchmark's images
    (neither)."""

    tag: str
    what: str
    settings: dict[str, Callable[[Any], bool]]
    trial: bool = True
    execution: dict[str, Callable[[Any], bool]] = field(default_factory=dict)


KINDS = {
    "grasp": SceneKind(
        "sim.grasp_scenes",
        "grasp-trial scenes",
        {
            "preset": lambda v: v in ("dense", "stacked", "discrete", "demo"),
            "objects": lambda v: isinstance(v, int) and v >= 1,
            "size": _size,
            "fovy_deg": lambda v: _number(v, 1.0) and v < 180,
            "camera_height": lambda v: _number(v) and v > 0,
            "camera_jitter": _number,
            "min_target_pixels": lambda v: isinstance(v, int) and v >= 0,
            "targets": lambda v: v in ("executable", "seen"),
            "rehearsals": lambda v: isinstance(v, int) and v >= 0,
        },
        execution={
            "opening": lambda v: v in ("predicted", "margin", "full"),
            **{
                name: _number
                for name in (
                    "opening_margin",
                    "grasp_depth",
                    "approach_height",
                    "approach_time",
                    "close_time",
                    "lift",
                    "lift_time",
                    "hold_time",
                    "lift_threshold",
                    "table_margin",
                    "collision_tolerance",
                )
            },
        },
    ),
    "viewpoint": SceneKind(
        "sim.viewpoint_scenes",
        "viewpoint-trial scenes",
        {
            "objects": _range(lambda v: isinstance(v, int) and v >= 1),
            "spawn_radius": lambda v: _number(v) and v > 0,
            "size": _size,
            "fovy_deg": lambda v: _number(v, 1.0) and v < 180,
            "camera_height": lambda v: _number(v) and v > 0,
            "start_offset": _range(_number),
            "tolerance_px": lambda v: v is None or _number(v),
        },
    ),
    "images": SceneKind(
        "sim.image_scenes",
        "a benchmark's settled scenes",
        {
            "benchmark": lambda v: isinstance(v, str) and bool(v),
            "version": lambda v: isinstance(v, int) and v >= 1,
        },
        trial=False,
    ),
}


@dataclass(frozen=True)
class TrialScene:
    """Scene `index`'s start state: `objects` at `poses` (T_world_object, (N, 4, 4)), `look`
    the PCG64 state the renderer draws its look from; for a trial, the tool at `home`
    (T_world_tool), `target_object` (index into `objects`, or None: no target qualified) and
    `rejected_targets`, the draws the protocol rejected, and `rehearsed`: the grasps the
    target draw rehearsed, as (grasp (x, y, angle, width, height: pixels, radians), target
    class, outcome) — what a trial from this state would make of each (a benchmark's image
    scene: `home` None, none of these)."""

    index: int
    objects: tuple[SampledObject, ...]
    poses: np.ndarray
    home: np.ndarray | None
    look: dict[str, Any]
    target_object: int | None = None
    rejected_targets: int = 0
    rehearsed: tuple[tuple[tuple[float, ...], str, str], ...] = ()

    def look_rng(self) -> np.random.Generator:
        """A generator in the state `look` holds (the same draws on every machine)."""
        bits = np.random.PCG64()
        bits.state = self.look
        return np.random.Generator(bits)


def _object_json(obj: SampledObject) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in fields(obj):
        value = getattr(obj, item.name)
        if item.name == "parts":
            value = [
                {f.name: _plain(getattr(part, f.name)) for f in fields(part)} for part in value
            ]
        out[item.name] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def scene_json(scene: TrialScene) -> dict[str, Any]:
    """`scene` as JSON-ready fields."""
    out = {
        "index": scene.index,
        "objects": [_object_json(obj) for obj in scene.objects],
        "poses": [pose[:3].tolist() for pose in scene.poses],
        "look": {
            "bit_generator": scene.look["bit_generator"],
            "state": {k: int(v) for k, v in scene.look["state"].items()},
            "has_uint32": int(scene.look["has_uint32"]),
            "uinteger": int(scene.look["uinteger"]),
        },
    }
    if scene.home is not None:
        out.update(
            home=scene.home[:3].tolist(),
            target_object=scene.target_object,
            rejected_targets=scene.rejected_targets,
        )
    if scene.rehearsed:
        out["rehearsed"] = [
            [list(grasp), name, outcome] for grasp, name, outcome in scene.rehearsed
        ]
    return out


def _pose(rows: Any) -> np.ndarray:
    pose = np.eye(4)
    pose[:3] = np.array(rows, dtype=np.float64).reshape(3, 4)
    return pose


def _rehearsal(item: Any) -> tuple[tuple[float, ...], str, str]:
    from semgrasp.sim.grasp_trials import FAILURES

    grasp, name, outcome = item
    values = tuple(float(v) for v in grasp)
    if len(values) != 5 or not all(math.isfinite(v) for v in values):
        raise ValueError("a rehearsed grasp is not 5 finite numbers")
    if not isinstance(name, str) or outcome not in ("success", *FAILURES):
        raise ValueError(f"a rehearsal's outcome {outcome!r} is not a trial outcome")
    return values, name, outcome


def _whole(value: Any, low: int = 0) -> int:
    """`value` as an int ≥ `low` (ValueError for another type or a smaller one)."""
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise ValueError(f"{value!r} is not a whole number ≥ {low}")
    return value


def scene_from_json(data: dict[str, Any], trial: bool = True) -> TrialScene:
    """The `TrialScene` of `scene_json`'s fields, a trial's (with `trial`: a tool pose and a
    target) or a benchmark image's (KeyError / TypeError / ValueError when a field is missing
    or malformed)."""
    objects = []
    for item in data["objects"]:
        item = dict(item)
        parts = tuple(Part(**{k: _tuples(v) for k, v in part.items()}) for part in item["parts"])
        item["parts"] = parts
        obj = SampledObject(**{k: _tuples(v) for k, v in item.items()})
        _whole(obj.class_id, 1)
        if not isinstance(obj.class_name, str):
            raise ValueError(f"class_name {obj.class_name!r} is not a name")
        objects.append(obj)
    poses = (
        np.stack([_pose(rows) for rows in data["poses"]]) if data["poses"] else np.zeros((0, 4, 4))
    )
    if len(poses) != len(objects):
        raise ValueError(f"{len(poses)} poses for {len(objects)} objects")
    target = data["target_object"] if trial else None
    if target is not None and not 0 <= _whole(target) < len(objects):
        raise ValueError(f"target_object {target} is not one of the {len(objects)} objects")
    look = data["look"]
    if look.get("bit_generator") != "PCG64":
        raise ValueError("look: not a PCG64 state")
    np.random.PCG64().state = look  # raises on a malformed state
    return TrialScene(
        index=_whole(data["index"]),
        objects=tuple(objects),
        poses=poses,
        home=_pose(data["home"]) if trial else None,
        look=look,
        target_object=target,
        rejected_targets=_whole(data["rejected_targets"]) if trial else 0,
        rehearsed=tuple(_rehearsal(item) for item in data.get("rehearsed", ())) if trial else (),
    )


@dataclass(frozen=True)
class SceneSet:
    """A stored set of scenes of `kind` (a name of `KINDS`): the `settings` they were drawn
    with (that kind's `SceneKind.settings`, fields of a `GraspSettings` or a
    `ViewpointSettings`, or the benchmark's name and version), the run's `seed`, the
    `hand_eye` estimate (T_tool_camera; the identity for image scenes), the `scenes` by index
    and `execution`, the kind's `SceneKind.execution` settings the scenes' stored rehearsals
    were made with (None: the scenes hold no rehearsal a trial may take)."""

    settings: dict[str, Any]
    seed: int
    hand_eye: np.ndarray
    scenes: dict[int, TrialScene]
    sha256: str | None = None  # the file's, when read from one
    kind: str = "grasp"
    execution: dict[str, Any] | None = None

    def trial_settings(self, settings: Any) -> Any:
        """`settings` (a trials' settings dataclass of this set's kind) with this set's scene
        settings in place of its own."""
        from dataclasses import replace

        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in self.settings.items()}
        return replace(settings, **fields)

    def shard(
        self, trials: int, shard: tuple[int, int], settings: Any = None
    ) -> dict[int, TrialScene]:
        """The scenes of `shard` (i, n) of this set's first `trials` (every n-th from the
        i-th); without their stored rehearsals unless `settings` (the trials') execute grasps
        as they were made (`execution`)."""
        from dataclasses import replace

        available = sorted(self.scenes)
        if trials > len(available):
            raise SemgraspError(f"--trials {trials}: the scene set holds {len(available)} trials")
        chosen = {i: self.scenes[i] for i in available[:trials][shard[0] :: shard[1]]}
        same = self.execution is not None and all(
            getattr(settings, name, None) == value for name, value in self.execution.items()
        )
        return chosen if same else {i: replace(s, rehearsed=()) for i, s in chosen.items()}

    def check_classes(self, catalogue: str | None = None) -> None:
        """Refuse scenes whose objects are not of the classes (name at id) of `catalogue`
        (None: the shipped one): the run's models are paired with that catalogue's classes."""
        from semgrasp.datasets.catalogue import load_catalogue

        names = load_catalogue(catalogue).label_names
        for scene in self.scenes.values():
            for obj in scene.objects:
                if not 0 < obj.class_id < len(names) or names[obj.class_id] != obj.class_name:
                    where = "given" if catalogue else "shipped"
                    raise SemgraspError(
                        f"scene {scene.index}: {obj.class_name!r} is class {obj.class_id} in "
                        f"the scene file, not in the catalogue {where}: run with the catalogue "
                        "the scenes were drawn with"
                    )

    def to_json(self) -> dict[str, Any]:
        out = {
            "kind": KINDS[self.kind].tag,
            "schema": SCHEMA,
            "settings": self.settings,
            "seed": self.seed,
            "hand_eye": self.hand_eye.tolist(),
            "scenes": [scene_json(self.scenes[i]) for i in sorted(self.scenes)],
        }
        if self.execution is not None:
            out["execution"] = self.execution
        return out


def write_scene_set(path: str | os.PathLike[str], scene_set: SceneSet) -> str:
    """Write `scene_set` to `path` (through a temporary file; gzipped when the name ends
    ``.gz``); returns the sha256 of its JSON text."""
    text = (json.dumps(scene_set.to_json(), sort_keys=True, separators=(",", ":")) + "\n").encode()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        temporary.write_bytes(gzip.compress(text, 9, mtime=0) if path.suffix == ".gz" else text)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    return hashlib.sha256(text).hexdigest()


def _scene_text(path: Path) -> bytes:
    """The JSON text of the scene file `path` (gunzipped for ``.gz``), at most
    `MAX_RECORD_BYTES`."""
    from semgrasp.core.records import MAX_RECORD_BYTES

    if not path.is_file():
        raise DataError(path, None, "not a regular file" if path.exists() else "file not found")
    with path.open("rb") as handle:
        data = handle.read(MAX_RECORD_BYTES + 1)
    if path.suffix == ".gz":
        inflate = zlib.decompressobj(16 + zlib.MAX_WBITS)
        try:
            data = inflate.decompress(data, MAX_RECORD_BYTES + 1)
        except zlib.error as error:
            raise DataError(path, None, f"not a gzip file ({error})") from None
    if len(data) > MAX_RECORD_BYTES:
        raise DataError(path, None, f"larger than {MAX_RECORD_BYTES // 2**20} MiB of JSON")
    return data


def read_scene_set(
    path: str | os.PathLike[str], sha256: str | None = None, kind: str = "grasp"
) -> SceneSet:
    """The `SceneSet` of `kind` (a name of `KINDS`) in `path`; with `sha256`, the file must
    have that hash. DataError naming the file and the field otherwise."""
    path = Path(path)
    expected = KINDS[kind]
    text = _scene_text(path)
    digest = hashlib.sha256(text).hexdigest()
    if sha256 is not None and digest != sha256:
        raise DataError(path, None, f"sha256 {digest[:12]}… is not the expected {sha256[:12]}…")
    try:
        document = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, RecursionError, ValueError) as error:
        raise DataError(path, None, f"not readable JSON ({type(error).__name__})") from None
    found = document.get("kind") if isinstance(document, dict) else None
    if found != expected.tag:
        other = [k.what for k in KINDS.values() if k.tag == found]
        what = f" (a file of {other[0]})" if other else ""
        raise DataError(path, "kind", f"{found!r}: not a file of {expected.what}{what}")
    if document.get("schema") != SCHEMA:
        raise DataError(path, "schema", f"{document.get('schema')!r}: this semgrasp reads {SCHEMA}")
    try:
        settings = dict(document["settings"])
        hand_eye = _pose(np.asarray(document["hand_eye"], np.float64)[:3])
        seed = _whole(document["seed"])
        execution = document.get("execution")
        execution = None if execution is None else dict(execution)
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise DataError(path, None, f"malformed header ({error})") from None
    if not np.all(np.isfinite(hand_eye)):
        raise DataError(path, "hand_eye", "not a finite pose")
    if execution is not None:
        checks = expected.execution
        if sorted(execution) != sorted(checks):
            raise DataError(path, "execution", f"must name {', '.join(checks) or 'nothing'}")
        for name, value in execution.items():
            if not checks[name](value):
                raise DataError(path, f"execution.{name}", f"{value!r} is not a valid value")
    missing = [name for name in expected.settings if name not in settings]
    if missing:
        raise DataError(path, "settings", f"missing {', '.join(missing)}")
    for name, value in settings.items():
        if name not in expected.settings:
            raise DataError(path, f"settings.{name}", f"not a setting of {expected.what}")
        if not expected.settings[name](value):
            raise DataError(path, f"settings.{name}", f"{value!r} is not a valid value")
    items = document.get("scenes") or []
    if not isinstance(items, list):
        raise DataError(path, "scenes", "not a list of scenes")
    scenes = {}
    for position, item in enumerate(items):
        try:
            scene = scene_from_json(item, expected.trial)
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise DataError(path, f"scenes[{position}]", f"malformed ({error})") from None
        home = () if scene.home is None else scene.home.ravel()
        if not np.all(np.isfinite(scene.poses)) or not all(math.isfinite(v) for v in home):
            raise DataError(path, f"scenes[{position}]", "a pose is not finite")
        if scene.index in scenes:
            raise DataError(path, f"scenes[{position}]", f"index {scene.index} is there twice")
        scenes[scene.index] = scene
    if not scenes:
        raise DataError(path, "scenes", "empty: no scene to run")
    return SceneSet(settings, seed, hand_eye, scenes, digest, kind, execution)

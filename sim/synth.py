"""`semgrasp synth`: densely cluttered scenes made with SAPIEN, written as a dataset.

For each scene: draw objects from the catalogue, settle them on the table (`clutter_scene`),
vary lighting and the table's look, render RGB, depth and segmentation from a top-down camera
and from random oblique cameras, label grasps from each object's geometry (`grasp_labels`),
optionally execute every label in physics (`grasp_validation`; failures become the image's
`negative_grasps`), and write every view as one `Sample` through the VOC and COCO writers
into one folder:

    OUT/JPEGImages/<stem>.jpg            OUT/SegmentationClass/<stem>.png (palette, VOC ids)
    OUT/SegmentationObject/<stem>.png    OUT/ImageSets/Segmentation/{train,val,trainval}.txt
    OUT/class_names.txt                  OUT/annotations.json (COCO, per-instance "grasps")
    OUT/depth/<stem>.tiff (float32, m)   OUT/cameras/<stem>.json (K, T_world_camera, scene)
    OUT/synth.json (the record: preset, seed, size, counts, grasp trials, timing)
    OUT/preview/<stem>.png (with --preview N: image | class map | grasps of the first scenes)

Stems are ``<preset>_<scene:05d>_<view>`` (view ``t`` = top-down, ``o1``, ``o2``… oblique).
Scenes are independent: scene `i` draws from ``default_rng([seed, i])``, so the output is
byte-identical for the same arguments whatever the number of workers. Views of one scene
share objects, so the train/val split is made by scene: no scene is on both sides.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_write_json, atomic_write_text
from semgrasp.core.image_io import write_depth
from semgrasp.core.ownership import output_folder
from semgrasp.core.parallel import LOCAL, Backend, resolve_workers
from semgrasp.datasets.catalogue import Catalogue, load_catalogue
from semgrasp.datasets.sample import Instance, Sample, empty_grasps
from semgrasp.datasets.visualise import sample_figure, save_figure
from semgrasp.sim.camera_geometry import look_at, top_down


@dataclass(frozen=True)
class Preset:
    """How a preset's scenes look. Lengths in metres, angles in degrees.

    `layout`: a name of `clutter_scene.LAYOUTS` (``dense``, ``stacked``, ``discrete``), several
    joined by commas (scene `i` takes the ``i % n``-th), or ``mixed`` (``dense,discrete``);
    `objects`: inclusive range of objects dropped; `oblique_views`: views besides the
    top-down one; `camera_height`: top-down height range; `oblique_elevation` and
    `oblique_distance`: ranges for the oblique cameras, aimed near the table centre;
    `shader`: the camera shader pack (`semgrasp.sim.clutter_scene.SHADERS`); `offset_views`:
    top-down views ``s1``, ``s2`` … like a viewpoint trial's start (`offset_height` up,
    `offset_distance` off the scene's centre in a random direction, a random turn), which show
    the table's edge and the floor beside part of the pile.
    """

    name: str
    layout: str
    objects: tuple[int, int]
    oblique_views: int
    size: tuple[int, int]
    camera_height: tuple[float, float] = (0.38, 0.5)
    oblique_elevation: tuple[float, float] = (45.0, 70.0)
    oblique_distance: tuple[float, float] = (0.4, 0.55)
    fovy_deg: float = 50.0
    shader: str = "forward"
    offset_views: int = 0
    offset_height: tuple[float, float] = (0.5, 0.6)
    offset_distance: tuple[float, float] = (0.10, 0.22)


PRESETS = {
    preset.name: preset
    for preset in (
        Preset("dense", "dense", (8, 14), 2, (640, 480)),
        Preset("stacked", "stacked", (8, 14), 2, (640, 480)),
        Preset("discrete", "discrete", (3, 8), 2, (640, 480)),
        Preset("demo", "mixed", (4, 9), 1, (160, 120)),
    )
}


def scene_layout(preset: Preset, scene: int) -> str:
    cycle = ("dense,discrete" if preset.layout == "mixed" else preset.layout).split(",")
    return cycle[scene % len(cycle)]


def camera_poses(preset: Preset, rng: np.random.Generator) -> list[tuple[str, np.ndarray]]:
    """The scene's views: ("t", top-down), ("o1", oblique)…, then ("s1", off the pile)… as
    T_world_camera poses (the offset views draw after the others: a preset without them
    draws exactly as before they existed)."""
    centre = rng.uniform(-0.03, 0.03, 2)
    views = [
        ("t", top_down(centre, rng.uniform(*preset.camera_height), rng.uniform(-math.pi, math.pi)))
    ]
    for index in range(preset.oblique_views):
        elevation = math.radians(rng.uniform(*preset.oblique_elevation))
        azimuth = rng.uniform(0.0, 2 * math.pi)
        distance = rng.uniform(*preset.oblique_distance)
        eye = np.array(
            [
                distance * math.cos(elevation) * math.cos(azimuth),
                distance * math.cos(elevation) * math.sin(azimuth),
                distance * math.sin(elevation),
            ]
        )
        target = np.array([*rng.uniform(-0.04, 0.04, 2), 0.0])
        views.append((f"o{index + 1}", look_at(eye, target)))
    for index in range(preset.offset_views):
        direction = rng.uniform(0.0, 2 * math.pi)
        distance = rng.uniform(*preset.offset_distance)
        at = centre + distance * np.array([math.cos(direction), math.sin(direction)])
        height = rng.uniform(*preset.offset_height)
        views.append((f"s{index + 1}", top_down(at, height, rng.uniform(-math.pi, math.pi))))
    return views


def settle_scene(preset: Preset, seed: int, catalogue: Catalogue, index: int):
    """Scene `index` of `preset` and `seed` settled on the table, as a
    `semgrasp.sim.trial_scenes.TrialScene` of a benchmark's images (no tool pose): its
    objects, their settled poses and the state of the scene's generator after settling,
    from which the look and the cameras are drawn."""
    from semgrasp.sim.clutter_scene import scene_objects, settled_scene
    from semgrasp.sim.trial_scenes import TrialScene

    rng = np.random.default_rng([seed, index])
    layout = scene_layout(preset, index)
    count = int(rng.integers(preset.objects[0], preset.objects[1] + 1))
    objects, poses = settled_scene(scene_objects(catalogue, count, rng), layout, rng)
    return TrialScene(index, tuple(objects), poses, None, rng.bit_generator.state)


class SceneGenerator:
    """Makes the samples of one scene at a time; holds the renderer (one per process).

    With `scenes` (stored settled scenes by index, `settle_scene`'s), a scene among them is
    rendered from its stored poses instead of being settled again.

    With `validate_grasps`, the grasp labels of every view are executed as a grasp trial
    would (`semgrasp.sim.grasp_validation`, at most 8 per object, the rest dropped):
    successes stay in `Instance.grasps`, failures go to `Sample.negative_grasps`, and
    ``sample.meta["grasp_trials"]`` / ``["grasp_successes"]`` / ``["grasps_dropped"]``
    count them.
    """

    def __init__(
        self,
        preset: Preset,
        size: tuple[int, int],
        seed: int,
        catalogue: Catalogue,
        *,
        validate_grasps: bool = False,
        scenes: Mapping[int, Any] | None = None,
    ) -> None:
        from semgrasp.sim.clutter_scene import ClutterRenderer

        self.preset, self.size, self.seed, self.catalogue = preset, size, seed, catalogue
        self.validate_grasps, self.scenes = validate_grasps, scenes
        self.renderer = ClutterRenderer(
            size[0], size[1], math.radians(preset.fovy_deg), preset.shader
        )
        self.class_names = catalogue.label_names

    def draw(self, index: int):
        """Scene `index`'s settled objects and rendered views: (layout, objects, T_world_object
        poses (N, 4, 4), [(view name, `RenderedView`)]) — settled here, or taken from the
        stored scenes when the generator has them."""
        stored = self.scenes.get(index) if self.scenes is not None else None
        if stored is None:
            stored = settle_scene(self.preset, self.seed, self.catalogue, index)
        objects, object_poses, rng = list(stored.objects), stored.poses, stored.look_rng()
        self.renderer.set_environment(rng)
        self.renderer.set_objects(objects, object_poses, rng)
        views = [
            (name, self.renderer.render(camera)) for name, camera in camera_poses(self.preset, rng)
        ]
        return scene_layout(self.preset, index), objects, object_poses, views

    def scene(self, index: int) -> list[Sample]:
        from semgrasp.sim.grasp_labels import view_grasps
        from semgrasp.sim.grasp_validation import validate_labels

        layout, objects, object_poses, views = self.draw(index)
        samples = []
        for view_name, view in views:
            validation = {}
            negatives = empty_grasps()
            if self.validate_grasps:
                labels, trials = view_grasps(objects, object_poses, view, with_trials=True)
                grasps, failed, dropped = validate_labels(
                    objects, object_poses, labels, trials, view
                )
                negatives = np.concatenate([empty_grasps(), *failed])
                validation = {
                    "grasp_trials": int(sum(len(g) for g in grasps) + sum(len(g) for g in failed)),
                    "grasp_successes": int(sum(len(g) for g in grasps)),
                    "grasps_dropped": dropped,
                }
            else:
                grasps = view_grasps(objects, object_poses, view)
            scene_id = f"{self.preset.name}_{index:05d}"
            stem = f"{scene_id}_{view_name}"
            instances, semantic = [], np.zeros(view.objects.shape, np.uint8)
            instance_map = np.zeros(view.objects.shape, np.uint16)
            for number, obj in enumerate(objects, start=1):
                mask = view.objects == number
                if not mask.any():
                    continue
                instance_id = len(instances) + 1
                semantic[mask] = obj.class_id
                instance_map[mask] = instance_id
                instances.append(
                    Instance(
                        mask=mask,
                        class_id=obj.class_id,
                        instance_id=instance_id,
                        grasps=grasps[number - 1],
                        # object identity for object-wise splits: one scene's objects
                        attributes={"object": number - 1, "object_id": f"{scene_id}/{number - 1}"},
                    )
                )
            samples.append(
                Sample(
                    stem=stem,
                    image=view.rgb,
                    depth=view.depth,
                    semantic=semantic,
                    instances=instances,
                    class_names=self.class_names,
                    instance_map=instance_map,
                    negative_grasps=negatives,
                    source=f"synth:{self.preset.name}:{self.seed}:{index}",
                    meta={
                        "camera": {"K": view.K.tolist(), "T_world_camera": view.pose.tolist()},
                        "scene": index,
                        "scene_id": scene_id,
                        "view": view_name,
                        "layout": layout,
                        **validation,
                        "objects": [
                            {"class": o.class_name, "pose": p.tolist()}
                            for o, p in zip(objects, object_poses, strict=True)
                        ],
                    },
                )
            )
        return samples


def _scene_worker(args: tuple) -> tuple[SceneGenerator, dict[str, Any], Path]:
    """This process's generator and writers, made on first use: each worker process renders
    with its own SAPIEN scene (none is made before the workers fork)."""
    from semgrasp.core.parallel import worker_state
    from semgrasp.datasets.formats import writer_class

    state = worker_state()
    if "generator" not in state:
        preset, size, seed, catalogue_path, out, writer_names, validate_grasps, scenes = args
        generator = SceneGenerator(
            preset,
            size,
            seed,
            load_catalogue(catalogue_path),
            validate_grasps=validate_grasps,
            scenes=scenes,
        )
        writers = {name: writer_class(name)(out, generator.class_names) for name in writer_names}
        state.update(generator=generator, writers=writers, out=Path(out))
    return state["generator"], state["writers"], state["out"]


def _write_scene(index: int) -> list[tuple[str, dict[str, Any]]]:
    from semgrasp.core.parallel import worker_state

    state = worker_state()
    generator, writers, out = _scene_worker(state["args"])
    parts = []
    for sample in generator.scene(index):
        if index < state["preview"]:
            save_figure(sample_figure(sample), out / "preview" / f"{sample.stem}.png")
        part = {name: writer.write(sample) for name, writer in writers.items()}
        write_depth(out / "depth" / f"{sample.stem}.tiff", sample.depth)
        atomic_write_json(
            out / "cameras" / f"{sample.stem}.json",
            {
                **sample.meta["camera"],
                "scene": sample.meta["scene"],
                "view": sample.meta["view"],
                "layout": sample.meta["layout"],
                "objects": sample.meta["objects"],
            },
        )
        part["instances"] = len(sample.instances)
        part["grasps"] = int(sum(len(i.grasps) for i in sample.instances))
        part["negative_grasps"] = len(sample.negative_grasps)
        part["grasp_trials"] = sample.meta.get("grasp_trials", 0)
        part["grasps_dropped"] = sample.meta.get("grasps_dropped", 0)
        parts.append((sample.stem, part))
    # through JSON, as a resumed run reads them back: every run finishes from the same parts
    parts = json.loads(json.dumps(parts))
    atomic_write_json(out / JOURNAL / "parts" / f"{index:05d}.json", parts)
    return [(stem, part) for stem, part in parts]


JOURNAL = ".semgrasp-synth"  # the scenes done so far (parts/<scene>.json), until the run ends


@dataclass
class SynthSummary:
    out: str
    preset: str
    scenes: int
    seed: int
    size: tuple[int, int]
    images: int
    instances: int
    grasps: int
    seconds: float
    workers: int
    validate_grasps: bool = False
    grasp_trials: int = 0
    negative_grasps: int = 0
    grasps_dropped: int = 0  # labels past the cap per object, not executed (validation)
    resumed: int = 0  # scenes an interrupted run had made, kept

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _scene_split(
    parts: list[tuple[str, dict[str, Any]]], val_fraction: float, seed: int
) -> tuple[list[str], list[str]]:
    from semgrasp.datasets.splits import object_wise_split

    stems = [stem for stem, _ in parts]
    scenes = {stem: stem.rsplit("_", 1)[0] for stem in stems}
    if val_fraction <= 0 or len(set(scenes.values())) < 2:
        return sorted(stems), []
    return object_wise_split(stems, scenes, val_fraction, seed)


def generate(
    out: str | Path,
    preset: str | Preset = "demo",
    *,
    scenes: int | Sequence[int] = 10,
    seed: int = 0,
    size: tuple[int, int] | None = None,
    workers: int | str = 1,
    backend: Backend = LOCAL,
    val_fraction: float = 0.2,
    catalogue: str | Path | None = None,
    overwrite: bool = False,
    preview: int = 0,
    validate_grasps: bool = False,
    image_sets: Callable[[list[str]], dict[str, list[str]]] | None = None,
    record: Mapping[str, Any] | None = None,
    progress=None,
    stored_scenes: Mapping[int, Any] | None = None,
    resume: bool = False,
) -> SynthSummary:
    """Generate `scenes` scenes of `preset` into `out`; `size` is (width, height) in pixels.

    `scenes` is a count (scenes 0 … n − 1) or the scene indices themselves: scene `i` is the
    same bytes whichever others are made with it. ``ImageSets/Segmentation`` gets train / val
    by scene (`val_fraction`), or the lists `image_sets` makes of the stems; `record` is
    added to ``synth.json``.

    With `validate_grasps`, every grasp label is executed in physics; successes are written as
    the instances' grasps, failures as the images' negative grasps, and the record counts
    the trials (`grasp_trials`; successes are `grasps`, failures `negative_grasps`).

    `stored_scenes` (settled scenes by index, `settle_scene`'s, e.g. a benchmark's stored
    set) are rendered from their stored poses, not settled again.

    Resumable: each scene's files are written, then its part (what the aggregate files need)
    goes into ``OUT/.semgrasp-synth/parts/``; with `resume`, an interrupted run with the same
    arguments keeps the scenes done and makes the rest — the result equals an uninterrupted
    run — and another run's folder is refused. The journal is deleted when the run ends.

    The views of the first `preview` scenes are also drawn to ``OUT/preview/<stem>.png``
    (image | class map | grasps). The scenes are rendered by `workers` spawned processes
    (``"auto"``: `semgrasp.core.parallel.resolve_workers`) of this machine or of `backend`.
    """
    spec = PRESETS[preset] if isinstance(preset, str) else preset
    indices = list(range(scenes)) if isinstance(scenes, int) else [int(i) for i in scenes]
    size = tuple(size or spec.size)
    out = Path(out)
    with output_folder(out, overwrite=overwrite, resume=resume, resumable=True):
        return _generate(
            out,
            spec,
            indices,
            seed=seed,
            size=size,
            workers=resolve_workers(workers, len(indices), spawn=True, backend=backend),
            backend=backend,
            val_fraction=val_fraction,
            catalogue=catalogue,
            preview=preview,
            validate_grasps=validate_grasps,
            image_sets=image_sets,
            record=record,
            progress=progress,
            scenes=None
            if stored_scenes is None
            else {i: stored_scenes[i] for i in indices if i in stored_scenes},
            resume=resume,
        )


def _job(spec: Preset, indices: list[int], **arguments: Any) -> dict[str, Any]:
    """A run's arguments as the JSON its journal keeps (a resume must match them)."""
    return json.loads(
        json.dumps({"preset": asdict(spec), "scenes": indices, **arguments}, default=str)
    )


def _write_image_sets(out: Path, parts, image_sets, val_fraction: float, seed: int) -> None:
    """``OUT/ImageSets/Segmentation/<list>.txt``: the lists `image_sets` makes of the stems,
    or train / val split by scene."""
    if image_sets is None:
        train, val = _scene_split(parts, val_fraction, seed)
        lists = {"train": train, "val": val}
    else:
        lists = image_sets([stem for stem, _ in parts])
    folder = out / "ImageSets" / "Segmentation"
    for name, members in lists.items():
        atomic_write_text(folder / f"{name}.txt", "".join(f"{stem}\n" for stem in members))


def _generate(
    out: Path,
    spec: Preset,
    indices: list[int],
    *,
    seed: int,
    size: tuple[int, int],
    workers: int,
    backend: Backend,
    val_fraction: float,
    catalogue: str | Path | None,
    preview: int,
    validate_grasps: bool,
    image_sets: Callable[[list[str]], dict[str, list[str]]] | None,
    record: Mapping[str, Any] | None,
    progress,
    scenes: Mapping[int, Any] | None,
    resume: bool,
) -> SynthSummary:
    import shutil

    from semgrasp.core.journal import open_journal
    from semgrasp.core.parallel import parallel_map
    from semgrasp.datasets.formats import writer_class

    start = time.perf_counter()
    catalogue_path = None if catalogue is None else str(catalogue)
    job = _job(
        spec,
        indices,
        seed=seed,
        size=list(size),
        val_fraction=val_fraction,
        catalogue=catalogue_path,
        preview=preview,
        validate_grasps=validate_grasps,
        record=dict(record or {}),
    )
    parts_done = open_journal(out, JOURNAL, job, resume=resume, what="synth run", command="synth")
    done = {int(index): parts for index, parts in parts_done.items()}
    class_names = load_catalogue(catalogue_path).label_names
    writer_names = ("voc", "coco")
    writers = {
        name: writer_class(name)(
            out, class_names, **({"val_fraction": 0.0} if name == "voc" else {})
        )
        for name in writer_names
    }
    for writer in writers.values():
        writer.prepare()
    state = {
        "args": (spec, size, seed, catalogue_path, str(out), writer_names, validate_grasps, scenes),
        "preview": preview,
    }
    todo = [index for index in indices if index not in done]
    # validated labels' outcomes depend on the process's state: fresh workers, which agree
    scene_parts = parallel_map(
        _write_scene, todo, workers=workers, state=state, backend=backend, spawn=True,
        fresh=validate_grasps,
    )  # fmt: skip
    try:
        if progress is not None and done:
            progress(len(done), len(indices))
        for index, one_scene in zip(todo, scene_parts, strict=True):
            done[index] = one_scene
            if progress is not None:
                progress(len(done), len(indices))
    finally:
        scene_parts.close()
    parts = [(stem, part) for index in indices for stem, part in done[index]]
    for name, writer in writers.items():
        writer.finish([(stem, part[name]) for stem, part in parts])
    _write_image_sets(out, parts, image_sets, val_fraction, seed)
    summary = SynthSummary(
        out=str(out),
        preset=spec.name,
        scenes=len(indices),
        seed=seed,
        size=size,
        images=len(parts),
        instances=sum(p["instances"] for _, p in parts),
        grasps=sum(p["grasps"] for _, p in parts),
        seconds=round(time.perf_counter() - start, 3),
        workers=workers,
        validate_grasps=validate_grasps,
        grasp_trials=sum(p["grasp_trials"] for _, p in parts),
        negative_grasps=sum(p["negative_grasps"] for _, p in parts),
        grasps_dropped=sum(p.get("grasps_dropped", 0) for _, p in parts),
        resumed=len(indices) - len(todo),
    )
    record = {"kind": "synth", **summary.to_json(), "preset_spec": asdict(spec), **(record or {})}
    atomic_write_text(out / "synth.json", json.dumps(record, indent=2) + "\n")
    shutil.rmtree(out / JOURNAL, ignore_errors=True)
    return summary

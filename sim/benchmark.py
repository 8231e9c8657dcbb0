"""Named, versioned synthetic benchmarks (``sim/benchmarks/<name>.yaml``): one definition of
the scenes, their seed, image size and splits, so `semgrasp synth --benchmark NAME OUT` makes
the same bytes on every machine.

A benchmark's scene `i` is `semgrasp.sim.synth` scene `i` of its preset and seed; a split is
a half-open range of scene indices and the views it takes of each (``t`` top-down, ``o1``,
``o2`` … oblique). The written folder is an ordinary synth folder whose
``ImageSets/Segmentation/<split>.txt`` list the benchmark's splits, plus ``benchmark.json``
(the definition, so a folder says what it is).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.core.parallel import LOCAL, Backend
from semgrasp.sim.synth import Preset, SynthSummary

BENCHMARKS_DIR = Path(__file__).with_name("benchmarks")


@dataclass(frozen=True)
class BenchmarkSplit:
    """Scenes ``first`` … ``end − 1``, views `views` of each; `kind` ``image`` / ``object``
    for an image-wise / object-wise test split, else None."""

    first: int
    end: int
    views: tuple[str, ...]
    kind: str | None = None

    def scenes(self) -> range:
        return range(self.first, self.end)


@dataclass(frozen=True)
class SceneFile:
    """A stored set of grasp-trial scenes (`semgrasp.sim.trial_scenes`): `file` relative to
    the benchmarks folder, and its `sha256`."""

    file: str
    sha256: str

    def path(self) -> Path:
        return BENCHMARKS_DIR / self.file


@dataclass(frozen=True)
class Benchmark:
    """A benchmark definition. `validate_grasps`: every label is executed as a trial would
    and kept only if it succeeds (`semgrasp.sim.grasp_validation`); `trials`: its trials'
    stored scenes by name (``sim grasp --scenes NAME:SET``, ``sim viewpoint --scenes
    NAME:SET``); `image_scenes`: its images' settled scenes, stored
    (`draw_benchmark_scenes`), which `make_benchmark` renders instead of settling them again
    (the definition's key ``scenes``)."""

    name: str
    version: int
    seed: int
    preset: Preset
    splits: dict[str, BenchmarkSplit]
    validate_grasps: bool = False
    trials: dict[str, SceneFile] = field(default_factory=dict)
    image_scenes: SceneFile | None = None

    def to_json(self) -> dict[str, Any]:
        out = {
            "name": self.name,
            "version": self.version,
            "seed": self.seed,
            "preset": asdict(self.preset),
            "splits": {name: asdict(split) for name, split in self.splits.items()},
        }
        if self.validate_grasps or self.trials:  # v1's definition stays as it was
            out["validate_grasps"] = self.validate_grasps
            out["trials"] = {name: asdict(trial) for name, trial in self.trials.items()}
        if self.image_scenes is not None:
            out["scenes"] = asdict(self.image_scenes)
        return out

    def scene_indices(self, splits: Sequence[str] | None = None, limit: int | None = None):
        """The scene indices of `splits` (all: None), each cut to its first `limit`, sorted."""
        scenes: set[int] = set()
        for split in splits or self.splits:
            scenes.update(list(self.splits[split].scenes())[:limit])
        return sorted(scenes)

    def image_sets(self, stems: Sequence[str]) -> dict[str, list[str]]:
        """Each split's members among `stems` (``<name>_<scene:05d>_<view>``), sorted."""
        lists: dict[str, list[str]] = {name: [] for name in self.splits}
        for stem in sorted(stems):
            _, scene, view = stem.rsplit("_", 2)
            for name, split in self.splits.items():
                if split.first <= int(scene) < split.end and view in split.views:
                    lists[name].append(stem)
        return lists


def split_kind(data: str | os.PathLike[str], split: str) -> str | None:
    """``image`` / ``object`` when `split` of the folder `data` is a benchmark split of that
    kind (its ``benchmark.json`` says so), else None."""
    import json

    path = Path(data) / "benchmark.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))["splits"][split].get("kind")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def benchmark_names() -> list[str]:
    return sorted(path.stem for path in BENCHMARKS_DIR.glob("*.yaml"))


def load_benchmark(name: str | os.PathLike[str]) -> Benchmark:
    """The benchmark called `name` (shipped) or defined in the YAML file `name`."""
    from semgrasp.core.config import read_yaml

    path = Path(name)
    if not path.suffix:
        path = BENCHMARKS_DIR / f"{name}.yaml"
        if not path.is_file():
            raise SemgraspError(
                f"unknown benchmark {str(name)!r} (shipped: {', '.join(benchmark_names())})"
            )
    raw = read_yaml(path)
    try:
        preset_raw = dict(raw["preset"])
        preset = Preset(
            name=str(raw["name"]),
            layout=str(preset_raw.pop("layout")),
            objects=tuple(int(v) for v in preset_raw.pop("objects")),
            oblique_views=int(preset_raw.pop("oblique_views")),
            offset_views=int(preset_raw.pop("offset_views", 0)),
            size=tuple(int(v) for v in preset_raw.pop("size")),
            shader=str(preset_raw.pop("shader", "default")),  # v1 has none: SAPIEN's own
            **{key: _pair_or_float(value) for key, value in preset_raw.items()},
        )
        views = ["t", *(f"o{k + 1}" for k in range(preset.oblique_views))]
        views += [f"s{k + 1}" for k in range(preset.offset_views)]
        splits = {}
        for split_name, split in dict(raw["splits"]).items():
            first, end = (int(v) for v in split["scenes"])
            chosen = tuple(str(v) for v in split.get("views", views))
            unknown = sorted(set(chosen) - set(views))
            kind = split.get("kind")
            if unknown or not 0 <= first < end or kind not in (None, "image", "object"):
                raise ValueError(f"split {split_name}: scenes {first}–{end}, views {chosen}")
            splits[str(split_name)] = BenchmarkSplit(first, end, chosen, kind)
        trials = {
            str(key): SceneFile(str(value["file"]), str(value["sha256"]))
            for key, value in dict(raw.get("trials") or {}).items()
        }
        stored = raw.get("scenes")
        return Benchmark(
            str(raw["name"]),
            int(raw["version"]),
            int(raw["seed"]),
            preset,
            splits,
            bool(raw.get("validate_grasps", False)),
            trials,
            None if stored is None else SceneFile(str(stored["file"]), str(stored["sha256"])),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise DataError(path, None, f"not a benchmark definition ({error})") from error


def scene_file(spec: str) -> tuple[Path, str | None]:
    """The scene file that ``sim grasp --scenes SPEC`` (or ``sim viewpoint --scenes``,
    ``bench trials --scenes``) names, and the sha256 it must have:
    ``NAME:SET`` is trial set SET of the shipped benchmark NAME (hash-checked), anything else
    a path of the user's (no hash)."""
    name, colon, chosen = spec.partition(":")
    if colon and name in benchmark_names():
        benchmark = load_benchmark(name)
        if chosen not in benchmark.trials:
            raise SemgraspError(
                f"{name} has no trial set {chosen!r} (sets: {', '.join(benchmark.trials)})"
            )
        trial = benchmark.trials[chosen]
        return trial.path(), trial.sha256
    return Path(spec), None


def _pair_or_float(value: Any) -> Any:
    return tuple(float(v) for v in value) if isinstance(value, list) else float(value)


def make_benchmark(
    name: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    splits: Sequence[str] | None = None,
    limit: int | None = None,
    workers: int | str = 1,
    backend: Backend = LOCAL,
    overwrite: bool = False,
    resume: bool = False,
    progress=None,
) -> SynthSummary:
    """Write benchmark `name` to `out`: every split, or only `splits`, each cut to its first
    `limit` scenes when given (a slice whose images are byte-identical to the full run's);
    `resume` finishes an interrupted run (`semgrasp.sim.synth.generate`)."""
    from semgrasp.core.atomic import atomic_write_json
    from semgrasp.sim.synth import generate

    benchmark = load_benchmark(name)
    chosen = list(splits or benchmark.splits)
    unknown = [s for s in chosen if s not in benchmark.splits]
    if unknown:
        raise SemgraspError(
            f"{benchmark.name} has no split {', '.join(unknown)} "
            f"(splits: {', '.join(benchmark.splits)})"
        )
    selected = {s: benchmark.splits[s] for s in chosen}
    subset = Benchmark(
        benchmark.name, benchmark.version, benchmark.seed, benchmark.preset, selected
    )
    scenes = benchmark.scene_indices(chosen, limit)
    stored = None if benchmark.image_scenes is None else stored_scenes(benchmark, scenes)
    summary = generate(
        out,
        benchmark.preset,
        scenes=scenes,
        seed=benchmark.seed,
        workers=workers,
        backend=backend,
        overwrite=overwrite,
        image_sets=subset.image_sets,
        validate_grasps=benchmark.validate_grasps,
        record={"benchmark": benchmark.to_json(), "splits": chosen, "limit": limit},
        progress=progress,
        stored_scenes=stored,
        resume=resume,
    )
    atomic_write_json(Path(out) / "benchmark.json", benchmark.to_json())
    return summary


def stored_scenes(benchmark: Benchmark, indices: Sequence[int]) -> dict[int, Any]:
    """The stored settled scenes `indices` of `benchmark` (its `scenes` file, hash-checked):
    DataError when the file is another benchmark's or lacks one of them."""
    from semgrasp.sim.trial_scenes import read_scene_set

    assert benchmark.image_scenes is not None
    path = benchmark.image_scenes.path()
    scene_set = read_scene_set(path, benchmark.image_scenes.sha256, kind="images")
    name, version = scene_set.settings["benchmark"], scene_set.settings["version"]
    if (name, version, scene_set.seed) != (benchmark.name, benchmark.version, benchmark.seed):
        raise DataError(
            path,
            "settings",
            f"the scenes of {name} version {version} (seed {scene_set.seed}), not of "
            f"{benchmark.name} version {benchmark.version} (seed {benchmark.seed})",
        )
    missing = [i for i in indices if i not in scene_set.scenes]
    if missing:
        raise DataError(path, "scenes", f"{len(missing)} scenes missing (the first: {missing[0]})")
    return {i: scene_set.scenes[i] for i in indices}


def _settle_worker(index: int):
    from semgrasp.core.parallel import worker_state
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.sim.synth import settle_scene
    from semgrasp.sim.trial_scenes import scene_json

    state = worker_state()
    if "catalogue" not in state:
        state["catalogue"] = load_catalogue(None)
    return scene_json(settle_scene(state["preset"], state["seed"], state["catalogue"], index))


def draw_benchmark_scenes(
    name: str | os.PathLike[str],
    *,
    workers: int | str = 1,
    backend: Backend = LOCAL,
    progress=None,
):
    """Every scene of benchmark `name` settled once (`semgrasp.sim.synth.settle_scene`, in
    fresh worker processes), as the `semgrasp.sim.trial_scenes.SceneSet` of kind ``images``
    its ``scenes`` file holds (``sim scenes --kind images --benchmark NAME``)."""
    import numpy as np

    from semgrasp.core.parallel import parallel_map
    from semgrasp.sim.trial_scenes import SceneSet, scene_from_json

    benchmark = load_benchmark(name)
    indices = benchmark.scene_indices()
    state = {"preset": benchmark.preset, "seed": benchmark.seed}
    drawn = parallel_map(
        _settle_worker, indices, workers=workers, state=state, spawn=True, fresh=True,
        backend=backend,
    )  # fmt: skip
    scenes = {}
    for done, item in enumerate(drawn, start=1):
        scenes[item["index"]] = scene_from_json(item, trial=False)
        if progress is not None:
            progress(done, len(indices))
    settings = {"benchmark": benchmark.name, "version": benchmark.version}
    return SceneSet(settings, benchmark.seed, np.eye(4), scenes, kind="images")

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
class TrialSet:
    """A stored set of grasp-trial scenes (`semgrasp.sim.grasp_scenes`): `file` relative to
    the benchmarks folder, and its `sha256`."""

    file: str
    sha256: str

    def path(self) -> Path:
        return BENCHMARKS_DIR / self.file


@dataclass(frozen=True)
class Benchmark:
    """A benchmark definition. `validate_grasps`: every label is executed as a trial would
    and kept only if it succeeds (`semgrasp.sim.grasp_validation`); `trials`: its grasp
    trials' stored scenes by name (``sim grasp --scenes NAME:SET``)."""

    name: str
    version: int
    seed: int
    preset: Preset
    splits: dict[str, BenchmarkSplit]
    validate_grasps: bool = False
    trials: dict[str, TrialSet] = field(default_factory=dict)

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
        return out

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
            str(key): TrialSet(str(value["file"]), str(value["sha256"]))
            for key, value in dict(raw.get("trials") or {}).items()
        }
        return Benchmark(
            str(raw["name"]),
            int(raw["version"]),
            int(raw["seed"]),
            preset,
            splits,
            bool(raw.get("validate_grasps", False)),
            trials,
        )
    except (KeyError, TypeError, ValueError) as error:
        raise DataError(path, None, f"not a benchmark definition ({error})") from error


def trial_scenes(spec: str) -> tuple[Path, str | None]:
    """The scene file that ``sim grasp --scenes SPEC`` names, and the sha256 it must have:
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
    progress=None,
) -> SynthSummary:
    """Write benchmark `name` to `out`: every split, or only `splits`, each cut to its first
    `limit` scenes when given (a slice whose images are byte-identical to the full run's)."""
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
    scenes: set[int] = set()
    for split in chosen:
        scenes.update(list(benchmark.splits[split].scenes())[:limit])
    selected = {s: benchmark.splits[s] for s in chosen}
    subset = Benchmark(
        benchmark.name, benchmark.version, benchmark.seed, benchmark.preset, selected
    )
    summary = generate(
        out,
        benchmark.preset,
        scenes=sorted(scenes),
        seed=benchmark.seed,
        workers=workers,
        backend=backend,
        overwrite=overwrite,
        image_sets=subset.image_sets,
        validate_grasps=benchmark.validate_grasps,
        record={"benchmark": benchmark.to_json(), "splits": chosen, "limit": limit},
        progress=progress,
    )
    atomic_write_json(Path(out) / "benchmark.json", benchmark.to_json())
    return summary

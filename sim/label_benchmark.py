"""`semgrasp bench labels`: do a benchmark's validated grasp labels execute again?

A label is validated once, in one state of its scene (`semgrasp.sim.grasp_validation`). This
benchmark makes the first `scenes` scenes of a benchmark split as `semgrasp synth --benchmark`
makes them, validates their labels the same way, then executes a random sample of the kept
labels once more with every settled pose nudged by up to `perturbation` metres and radians
(`semgrasp.sim.clutter_scene.perturb_poses`: the size of the floating-point detail in which
two CPUs' PhysX runs differ) and counts those that still succeed. Target (docs/benchmarks.md):
at least 97 % of a 500-label sample.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

TARGET_STILL_SUCCEED = 0.97


def run_label_benchmark(**options: Any) -> dict[str, Any]:
    """The record fields of the benchmark in the module docstring (`options`: those of
    `_label_benchmark`), measured in a fresh worker process: PhysX's outcomes at the edge of
    success depend on the state of the process that runs them, and fresh processes agree
    (`semgrasp.sim.synth` validates in them for the same reason)."""
    from semgrasp.core.parallel import parallel_map

    (result,) = parallel_map(_worker, [options], workers=1, state={}, spawn=True, fresh=True)
    return result


def _worker(options: dict[str, Any]) -> dict[str, Any]:
    return _label_benchmark(**options)


def _label_benchmark(
    *,
    benchmark: str = "clutter-v2",
    split: str = "test",
    scenes: int = 10,
    sample: int = 500,
    perturbation: float = 1e-6,
    seed: int = 0,
) -> dict[str, Any]:
    """The record fields of the benchmark in the module docstring; `seed` draws the sample
    and the nudges."""
    from semgrasp.core.errors import SemgraspError
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.sim.benchmark import load_benchmark
    from semgrasp.sim.clutter_scene import perturb_poses
    from semgrasp.sim.grasp_labels import view_grasps
    from semgrasp.sim.grasp_validation import execute_label, validate_labels
    from semgrasp.sim.synth import SceneGenerator

    definition = load_benchmark(benchmark)
    if split not in definition.splits:
        raise SemgraspError(f"{definition.name} has no split {split!r}")
    chosen = definition.splits[split]
    indices = list(chosen.scenes())[:scenes]
    preset = definition.preset
    generator = SceneGenerator(preset, preset.size, definition.seed, load_catalogue())
    start = time.perf_counter()
    kept_labels, executed, dropped = [], 0, 0
    for index in indices:
        _, objects, poses, views = generator.draw(index)
        for name, view in views:
            if name not in chosen.views:
                continue
            labels, trials = view_grasps(objects, poses, view, with_trials=True)
            kept, failed, skipped = validate_labels(objects, poses, labels, trials, view)
            executed += sum(len(rows) for rows in kept) + sum(len(rows) for rows in failed)
            dropped += skipped
            for number, rows in enumerate(kept):
                for row in rows:
                    kept_labels.append((objects, poses, row, view, objects[number].class_name))
    validated_s = time.perf_counter() - start
    rng = np.random.default_rng(seed)
    picked = rng.permutation(len(kept_labels))[:sample]
    outcomes = []
    for k in picked:
        objects, poses, row, view, name = kept_labels[int(k)]
        nudged = perturb_poses(poses, perturbation, rng)  # 0: the very same poses
        outcomes.append(execute_label(objects, nudged, row, view, name))
    still = sum(outcome == "success" for outcome in outcomes)
    share = still / len(outcomes) if outcomes else None
    failures: dict[str, int] = {}
    for outcome in outcomes:
        if outcome != "success":
            failures[outcome] = failures.get(outcome, 0) + 1
    return {
        "benchmark": definition.name,
        "split": split,
        "scenes": len(indices),
        "perturbation": perturbation,
        "labels_executed": executed,
        "labels_kept": len(kept_labels),
        "labels_dropped": dropped,
        "kept_share": len(kept_labels) / executed if executed else None,
        "sample": len(outcomes),
        "still_succeed": still,
        "still_succeed_share": share,
        "failures": failures,
        "validate_s": round(validated_s, 3),
        "reexecute_s": round(time.perf_counter() - start - validated_s, 3),
        "targets": {"still_succeed_share": TARGET_STILL_SUCCEED, "sample": 500},
        "meets_targets": None
        if share is None
        else {"still_succeed_share": share >= TARGET_STILL_SUCCEED},
    }

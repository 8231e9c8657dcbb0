"""`semgrasp bench trials`: grasp trials per minute of `semgrasp sim grasp`, per method and
worker count, against the project's targets (≥ 300 trials/min on one worker for every
method; ≥ 1.7× from one worker to two).

Each run is `run_grasp_trials` as the command runs it (hand-eye calibration, spawned workers
each with its own renderer, the method's models from the zoo unless given), with no figures.
The first finished trial carries each worker's renderer start and model loading, so the
record gives the overall rate (trials / wall time) and the steady rate: the workers × 60 s
over the median trial time, what the workers sustain once started (the progress stamps
cannot give it: results come back in trial order, in bursts behind a slow first trial).
"""

from __future__ import annotations

import time
from typing import Any

from semgrasp.core.errors import SemgraspError
from semgrasp.core.parallel import LOCAL, Backend

TARGET_TRIALS_PER_MINUTE = 300.0
TARGET_SPEEDUP = 1.7


def run_trials_benchmark(
    *,
    methods: tuple[str, ...] = ("oracle",),
    trials: int = 30,
    workers: tuple[int, ...] = (1, 2),
    size: tuple[int, int] = (160, 120),
    seed: int = 0,
    method_options: dict[str, Any] | None = None,
    backend: Backend = LOCAL,
    scenes: str | None = None,
) -> dict[str, Any]:
    """Time the trials of each method with each worker count; `size` is (width, height).
    `method_options` (models) go to the methods that take them; each method's models default
    to the zoo's. With `scenes` (a file of `semgrasp sim scenes`), the trials start from its
    stored scenes (no settling, no target draw), as ``sim grasp --scenes`` runs them; its
    size and seed replace `size` and `seed`."""
    from semgrasp.pipelines.methods import METHODS, build_method, option_flag
    from semgrasp.sim.grasp_trials import GraspSettings, run_grasp_trials

    for method in methods:
        if method not in METHODS:
            build_method(method)  # the error that names the known methods
    for key in method_options or {}:
        if not any(key in METHODS[method].needs for method in methods):
            raise SemgraspError(
                f"{option_flag(key)}: none of the methods {', '.join(methods)} uses it"
            )

    settings = GraspSettings(size=size)
    scene_set, scenes_from = None, None
    if scenes is not None:
        from semgrasp.sim.benchmark import scene_file
        from semgrasp.sim.trial_scenes import read_scene_set

        scene_set = read_scene_set(*scene_file(scenes))
        scenes_from = {"file": str(scenes), "sha256": scene_set.sha256}
        size, seed = tuple(scene_set.settings["size"]), scene_set.seed
    runs = []
    for method in methods:
        for count in workers:
            finished: list[float] = []
            start = time.perf_counter()
            record, _ = run_grasp_trials(
                method,
                settings=settings,
                trials=trials,
                seed=seed,
                workers=count,
                backend=backend,
                method_options={
                    key: value
                    for key, value in (method_options or {}).items()
                    if key in METHODS[method].needs
                },
                figure_trials=0,
                progress=lambda done, total, stamps=finished: stamps.append(time.perf_counter()),
                scene_set=scene_set,
                scenes_from=scenes_from,
            )
            runs.append(_run_row(method, count, trials, record, start, finished))
    return {
        "trials": trials,
        "size": list(size),
        "seed": seed,
        "scenes": scenes_from,
        "backend": backend.name,
        "runs": runs,
        "speedup": _speedups(runs),
        "targets": {
            "trials_per_minute": TARGET_TRIALS_PER_MINUTE,
            "workers": 1,
            "speedup_1_to_2": TARGET_SPEEDUP,
        },
        "meets_targets": _met(runs),
        "notes": "wall_s: the whole call (calibration, workers' start, trials); trials_wall_s: "
        "the trials alone as the sim record times them; steady_trials_per_minute: workers × "
        "60 / median_trial_s. A worker's first trial includes its renderer start and its "
        "models' loading; a trial is mostly physics (settling the clutter unless the scenes "
        "are stored, the target draw's rehearsals, the gripper's motion).",
    }


def _run_row(
    method: str, workers: int, trials: int, record: dict[str, Any], start: float, finished: list
) -> dict[str, Any]:
    """One run's numbers from its sim record, its start time and its trials' finish times
    (`time.perf_counter` seconds)."""
    wall = time.perf_counter() - start
    median = record["trial_s"]["median"]
    return {
        "method": method,
        "method_options": record["method_options"],
        "workers": workers,
        "trials": trials,
        "successes": record["successes"],
        "wall_s": round(wall, 3),
        "trials_wall_s": round(record["wall_s"], 3),
        "first_trial_s": round(finished[0] - start, 3) if finished else None,
        "trials_per_minute": round(60 * trials / wall, 2),
        "steady_trials_per_minute": round(workers * 60 / median, 2) if median else None,
        "median_trial_s": median,
        "median_method_s": record["detection_s"]["median"],
    }


def _speedups(runs: list[dict[str, Any]]) -> dict[str, float]:
    """Per method: trials/min with 2 workers over 1 (overall rates)."""
    rate = {(r["method"], r["workers"]): r["trials_per_minute"] for r in runs}
    return {
        method: round(rate[(method, 2)] / rate[(method, 1)], 3)
        for method, workers in rate
        if workers == 1 and (method, 2) in rate
    }


def _met(runs: list[dict[str, Any]]) -> dict[str, dict[str, bool]]:
    speedups = _speedups(runs)
    met: dict[str, dict[str, bool]] = {}
    for run in runs:
        if run["workers"] == 1:
            met.setdefault(run["method"], {})["trials_per_minute"] = (
                run["trials_per_minute"] >= TARGET_TRIALS_PER_MINUTE
            )
    for method, value in speedups.items():
        met.setdefault(method, {})["speedup_1_to_2"] = value >= TARGET_SPEEDUP
    return met

"""`semgrasp bench trials`: grasp trials per minute of `semgrasp sim grasp`, per method and
worker count, against the targets of issue #20 (≥ 300 trials/min on one worker for every
method; ≥ 1.7× from one worker to two).

Each run is `run_grasp_trials` as the command runs it (hand-eye calibration, spawned workers
each with its own renderer, the method's models from the zoo unless given), with no figures.
The first finished trial carries each worker's renderer start and model loading, so the
record gives the overall rate (trials / wall time) and the steady rate from the first
finished trial to the last.
"""

from __future__ import annotations

import time
from typing import Any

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
) -> dict[str, Any]:
    """Time the trials of each method with each worker count; `size` is (width, height)."""
    from dataclasses import replace

    from semgrasp.sim.grasp_trials import GraspSettings, run_grasp_trials

    settings = replace(GraspSettings(), size=size)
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
                method_options=dict(method_options or {}),
                figure_trials=0,
                progress=lambda done, total, stamps=finished: stamps.append(time.perf_counter()),
            )
            wall = time.perf_counter() - start
            steady = None
            if len(finished) > 1:
                steady = 60 * (len(finished) - 1) / (finished[-1] - finished[0])
            runs.append(
                {
                    "method": method,
                    "method_options": record["method_options"],
                    "workers": count,
                    "trials": trials,
                    "successes": record["successes"],
                    "wall_s": round(wall, 3),
                    "trials_wall_s": round(record["wall_s"], 3),
                    "first_trial_s": round(finished[0] - start, 3) if finished else None,
                    "trials_per_minute": round(60 * trials / wall, 2),
                    "steady_trials_per_minute": None if steady is None else round(steady, 2),
                    "median_trial_s": record["trial_s"]["median"],
                    "median_method_s": record["detection_s"]["median"],
                }
            )
    return {
        "trials": trials,
        "size": list(size),
        "seed": seed,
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
        "the trials alone as the sim record times them. A worker's first trial includes its "
        "renderer start (on lavapipe mostly SAPIEN's BRDF lookup table, ~6 s) and its models' "
        "loading; a trial is mostly physics (settling the clutter, the gripper's motion).",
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

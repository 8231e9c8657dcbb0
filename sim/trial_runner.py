"""What the viewpoint and grasp trials share: seeded independent trials, worker processes,
shards, the per-process renderer, the scenes, and merging the records of shards.

Trial `k` of a run with seed `s` draws everything from ``numpy.random.default_rng([s, k])``
and builds its own physics scene, so its result depends on (s, k) and the settings only:
the same whatever the number of workers, the shard it ran in, or the trials run before it in
the same process. Shard ``i/n`` runs the trials k with k mod n = i; the records of the n
shards merge into the record of the whole run (`merge_records`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from semgrasp.core.errors import SemgraspError
from semgrasp.core.parallel import LOCAL, Backend
from semgrasp.eval.intervals import wilson_interval


def parse_shard(text: str | None) -> tuple[int, int]:
    """``"i/n"`` → (i, n) with 0 ≤ i < n; None → (0, 1)."""
    if not text:
        return 0, 1
    index, _, count = text.partition("/")
    try:
        i, n = int(index), int(count)
    except ValueError:
        raise SemgraspError(f"--shard: expected i/n (e.g. 0/4), got {text!r}") from None
    if n < 1 or not 0 <= i < n:
        raise SemgraspError(f"--shard: need 0 <= i < n, got {text!r}")
    return i, n


def shard_indices(trials: int, shard: tuple[int, int]) -> list[int]:
    """The trial indices of `shard` (i, n) out of `trials`."""
    index, count = shard
    return list(range(index, trials, count))


def worker_robot(
    size: tuple[int, int],
    fovy: float,
    mount: np.ndarray,
    hand_eye: np.ndarray,
    shader: str = "forward",
):
    """This process's `EyeInHandRobot` (its renderer, with camera shader pack `shader`, is made
    on first use and kept: each worker process renders with its own SAPIEN scene, none made
    before the workers start)."""
    from semgrasp.core.parallel import worker_state
    from semgrasp.sim.clutter_scene import ClutterRenderer
    from semgrasp.sim.robot import EyeInHandRobot

    state = worker_state()
    key = (tuple(size), float(fovy), shader)
    if state.get("renderer_key") != key:
        state["renderer"] = ClutterRenderer(size[0], size[1], fovy, shader)
        state["renderer_key"] = key
    return EyeInHandRobot(state["renderer"], mount, hand_eye)


def settings_robot(settings: Any, hand_eye: Any):
    """`worker_robot` for a trials' settings dataclass (its `size`, `fovy_deg` and `shader`)
    with the default mount and the hand-eye estimate `hand_eye` (4×4)."""
    import math

    from semgrasp.sim.robot import DEFAULT_MOUNT

    fovy = math.radians(settings.fovy_deg)
    return worker_robot(settings.size, fovy, DEFAULT_MOUNT, np.array(hand_eye), settings.shader)


def run_trials(
    function: Callable[[int], dict[str, Any]],
    indices: list[int],
    *,
    workers: int,
    state: dict[str, Any],
    progress: Callable[[int, int], None] | None = None,
    backend: Backend = LOCAL,
) -> list[dict[str, Any]]:
    """``function(k)`` for every trial index, in order, in `workers` spawned processes of this
    machine or of `backend` (`function` reads `state` through
    `semgrasp.core.parallel.worker_state`)."""
    from semgrasp.core.parallel import parallel_map

    results = []
    trial_results = parallel_map(
        function, indices, workers=workers, state=state, spawn=True, backend=backend
    )
    for done, result in enumerate(trial_results, start=1):
        results.append(result)
        if progress is not None:
            progress(done, len(indices))
    return results


def trial_start(
    settings: Any,
    seed: int,
    trials: int,
    shard: tuple[int, int],
    scene_set,
    scenes_from: dict[str, str] | None,
    catalogue: str | None,
    calibration: tuple[int, float, str],
):
    """What a run of trials starts from: (settings, seed, hand-eye estimate, the record's
    calibration, the stored scenes of `shard` by index, the shard's trial indices).

    Without `scene_set`: the given settings and seed, a hand-eye calibration (`calibration`:
    views, noise in pixels, method) and no stored scene. With one (a
    `semgrasp.sim.trial_scenes.SceneSet`): its scene settings, seed and hand-eye estimate
    (`scenes_from`, the file and its hash, in the record), its scenes of the shard's first
    `trials`, their classes checked against `catalogue`'s."""
    if scene_set is None:
        hand_eye, record = run_calibration(settings, seed, *calibration)
        return settings, seed, hand_eye, record, {}, shard_indices(trials, shard)
    settings = scene_set.trial_settings(settings)
    record = {"stored": "the scene set's hand-eye estimate", **(scenes_from or {})}
    scene_set.check_classes(catalogue)
    stored = scene_set.shard(trials, shard, settings)
    return settings, scene_set.seed, scene_set.hand_eye, record, stored, sorted(stored)


def _scene_worker(index: int) -> dict[str, Any]:
    """One trial's scene drawn in a worker process (the run's `draw`), as JSON."""
    from semgrasp.core.parallel import worker_state
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.sim.trial_scenes import scene_json

    state = worker_state()
    if "catalogue" not in state:
        state["catalogue"] = load_catalogue(state["catalogue_path"])
    robot = settings_robot(state["settings"], state["hand_eye"])
    return scene_json(
        state["draw"](index, state["seed"], state["settings"], robot, state["catalogue"])
    )


def draw_scene_set(
    kind: str,
    draw: Callable,
    settings: Any,
    *,
    trials: int,
    seed: int = 0,
    workers: int = 1,
    backend: Backend = LOCAL,
    calibration_views: int = 15,
    calibration_noise_px: float = 0.2,
    calibration_method: str = "tsai",
    catalogue: str | None = None,
    progress: Callable[[int, int], None] | None = None,
):
    """The `semgrasp.sim.trial_scenes.SceneSet` of `kind` (``grasp`` / ``viewpoint``) of
    trials 0 … `trials` − 1 of a run seeded `seed`: each trial's scene as ``draw(index, seed,
    settings, robot, catalogue)`` (a module-level function, e.g.
    `semgrasp.sim.grasp_trials.draw_grasp_scene`) draws it — the scenes the trials draw
    without a scene set — with the run's hand-eye estimate."""
    from semgrasp.sim.trial_scenes import KINDS, SceneSet, scene_from_json

    hand_eye, _ = run_calibration(
        settings, seed, calibration_views, calibration_noise_px, calibration_method
    )
    state = {
        "draw": draw,
        "settings": settings,
        "seed": seed,
        "catalogue_path": catalogue,
        "hand_eye": hand_eye.tolist(),
    }
    drawn = run_trials(
        _scene_worker,
        list(range(trials)),
        workers=workers,
        state=state,
        progress=progress,
        backend=backend,
    )
    as_json = settings_json(settings)
    kept = {k: v for k, v in as_json.items() if k in KINDS[kind].settings}
    execution = {k: v for k, v in as_json.items() if k in KINDS[kind].execution} or None
    scenes = {item["index"]: scene_from_json(item) for item in drawn}
    return SceneSet(kept, seed, hand_eye, scenes, kind=kind, execution=execution)


def draw_caption(canvas: np.ndarray, text: str, colour: tuple[int, int, int]) -> None:
    """Write `text` in `colour` on a white band at the top left of RGB `canvas` (in place)."""
    import cv2

    (width, height), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
    cv2.rectangle(canvas, (0, 0), (width + 6, height + base + 4), (255, 255, 255), -1)
    cv2.putText(
        canvas, text, (3, height + 2), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA
    )


def rate_summary(successes: int, trials: int) -> dict[str, Any]:
    """Successes, trials scored, the success rate and its 95 % Wilson interval."""
    low, high = wilson_interval(successes, trials)
    return {
        "trials_scored": trials,
        "successes": successes,
        "success_rate": successes / trials if trials else None,
        "success_rate_ci95": [low, high],
    }


def merge_records(
    records: list[dict[str, Any]], summarise: Callable[[list[dict[str, Any]]], dict[str, Any]]
) -> dict[str, Any]:
    """One record from the records of a run's shards: the same kind and settings, trials
    disjoint; the trial list is re-sorted and `summarise(trials)` recomputes the numbers."""
    if not records:
        raise SemgraspError("nothing to merge")
    first = records[0]
    keys = ("kind", "settings", "method", "seed", "trials_requested", "scenes")
    for record in records[1:]:
        for key in keys:
            if record.get(key) != first.get(key):
                raise SemgraspError(f"records differ in {key!r}: cannot merge them")
    trials = sorted((t for r in records for t in r["trials"]), key=lambda t: t["index"])
    indices = [t["index"] for t in trials]
    if len(set(indices)) != len(indices):
        raise SemgraspError("records share trials (the same shard twice?): cannot merge them")
    merged = {key: first[key] for key in keys if key in first}
    merged.update(
        shard="merged",
        shards=[r.get("shard") for r in records],
        wall_s=sum(r.get("wall_s", 0.0) for r in records),
        **{k: first[k] for k in ("hand_eye",) if k in first},
    )
    merged.update(summarise(trials))
    merged["trials"] = trials
    return merged


def outcome_agreement(first: dict[str, Any], second: dict[str, Any]) -> dict[str, Any]:
    """How many trials two records of the same trials (kind, method, seed) end alike: each
    trial's ``outcome`` (grasp trials) or ``success`` (viewpoint trials), matched by index.
    Returns ``trials`` (indices in both), ``agree``, ``share`` (agree / trials) and
    ``differ`` ([index, first outcome, second outcome] for each that does not)."""
    for key in ("kind", "method", "seed"):
        if first.get(key) != second.get(key):
            raise SemgraspError(f"the records differ in {key!r}: not the same trials")
    if (first.get("scenes") or {}).get("sha256") != (second.get("scenes") or {}).get("sha256"):
        raise SemgraspError("the records ran other scenes (their scene files differ)")
    # what may differ between two runs of the same trials: the execution's perturbation, the
    # shaders, and how the run was spread over workers
    free = {"perturbation", "shader"}
    ours, theirs = first.get("settings") or {}, second.get("settings") or {}
    for key in sorted((set(ours) | set(theirs)) - free):
        if ours.get(key) != theirs.get(key):
            raise SemgraspError(f"the records differ in settings.{key}: not the same trials")

    def outcome(trial: dict[str, Any]) -> Any:
        return trial.get("outcome", trial.get("success"))

    ours = {t["index"]: outcome(t) for t in first["trials"]}
    theirs = {t["index"]: outcome(t) for t in second["trials"]}
    shared = sorted(set(ours) & set(theirs))
    if not shared:
        raise SemgraspError("the records share no trial index: nothing to compare")
    differ = [[i, ours[i], theirs[i]] for i in shared if ours[i] != theirs[i]]
    agree = len(shared) - len(differ)
    return {"trials": len(shared), "agree": agree, "share": agree / len(shared), "differ": differ}


def value_stats(values: list[float]) -> dict[str, float | None]:
    """Mean, median and 90th percentile of `values` (None for each when there are none)."""
    if not values:
        return {"mean": None, "median": None, "p90": None}
    array = np.asarray(values, dtype=np.float64)
    return {
        "mean": float(array.mean()),
        "median": float(np.median(array)),
        "p90": float(np.percentile(array, 90)),
    }


def trial_record(
    head: dict[str, Any],
    results: list[dict[str, Any]],
    summary: dict[str, Any],
    *,
    seed: int,
    trials: int,
    shard: tuple[int, int],
    workers: int,
    settings: Any,
    calibration: dict[str, Any],
    wall: float,
) -> dict[str, Any]:
    """The fields every trial record has: `head` (what was run), the run's facts, `summary`
    (the kind's own rates), then the trials themselves."""
    return {
        **head,
        "seed": seed,
        "trials_requested": trials,
        "shard": f"{shard[0]}/{shard[1]}",
        "workers": workers,
        "settings": settings_json(settings),
        "hand_eye": calibration,
        "wall_s": wall,
        "trials_per_minute": 60.0 * len(results) / wall if wall > 0 else None,
        **summary,
        "trials": results,
    }


def settings_json(settings: Any) -> dict[str, Any]:
    """A settings dataclass as JSON-ready fields (tuples become lists)."""
    from dataclasses import asdict

    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(settings).items()}


def run_calibration(
    settings: Any, seed: int, views: int, noise_px: float, method: str
) -> tuple[np.ndarray, dict[str, Any]]:
    """A run's hand-eye calibration of the default mount (`semgrasp.sim.hand_eye.calibrate`,
    every method) for the camera of a trials' `settings` (its `size` (width, height) and
    `fovy_deg`): (the estimate T_tool_camera of `method`, the JSON of every method's
    errors)."""
    from semgrasp.sim.camera_geometry import intrinsics
    from semgrasp.sim.hand_eye import calibrate
    from semgrasp.sim.robot import DEFAULT_MOUNT

    size = tuple(settings.size)
    K = intrinsics(*size, math.radians(settings.fovy_deg))
    results = calibrate(DEFAULT_MOUNT, K, size, views=views, noise_px=noise_px, seed=seed)
    return results[method].estimate, {
        "used": method,
        "views": views,
        "noise_px": noise_px,
        "true_mount": DEFAULT_MOUNT.tolist(),
        "methods": {name: r.to_json() for name, r in results.items()},
    }

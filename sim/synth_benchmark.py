"""`semgrasp bench synth`: scenes per second of `semgrasp synth`, rendering and writing included.

Each run generates `scenes` scenes of `objects` objects (dense layout, a top-down view plus
`views − 1` oblique ones) at `size` into a temporary folder, through the same `generate` as
the command. The first finished scene carries each worker's one-off renderer set-up (seconds
on a software Vulkan driver), so the record gives both the overall rate and the steady rate
measured from the first finished scene to the last.

`renderer_start` measures that set-up alone, in fresh processes (`semgrasp.sim.render_probe`:
import, scene, first frame): once with an empty shader cache (the first-ever start) and
once more with the cache that start filled (`semgrasp.core.render_cache`). Targets (one
worker): first scene ≤ 1.5 s, ≥ 8 scenes/s overall.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from semgrasp.sim.synth import PRESETS, generate

TARGET_FIRST_SCENE_S = 1.5
TARGET_SCENES_PER_S = 8.0
TARGET_FIRST_PICTURE_S = 1.5  # a fresh process's first picture, empty shader cache

# (name in the record, camera shader pack), run in this order in one fresh shader cache: the
# forward pack first-ever, then cached; then SAPIEN's own pack (clutter-v1's), whose shaders
# that cache does not hold yet, for comparison
STARTS = (
    ("first_ever", "forward"),
    ("cached", "forward"),
    ("sapien_default", "default"),
)


def renderer_start(size: tuple[int, int] = (320, 240)) -> dict[str, Any]:
    """Seconds of a fresh process's renderer start (`size` (width, height)) for each of
    `STARTS`: ``{"first_ever": {...}, "cached": {...}, "sapien_default": {...}}`` with
    each process's wall time and its first frame's (`first_frame_s`, import and scene
    included)."""
    import json
    import os
    import subprocess
    import sys

    from semgrasp.core.render_cache import MESA_VARIABLES, ROOT_VARIABLE

    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="semgrasp-render-cache-") as cache:
        env = {k: v for k, v in os.environ.items() if k not in MESA_VARIABLES}
        env[ROOT_VARIABLE] = cache
        base = [sys.executable, "-m", "semgrasp.sim.render_probe", "--frames", "0"]
        base += ["--width", str(size[0]), "--height", str(size[1])]
        for name, shader in STARTS:
            command = [*base, "--shader", shader]
            started = time.perf_counter()
            done = subprocess.run(command, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - started
            lines = done.stdout.strip().splitlines()
            probe = json.loads(lines[-1]) if lines else {"ok": False, "error": done.stderr[-300:]}
            result[name] = {
                "ok": probe.get("ok", False),
                "process_s": round(wall, 3),
                "first_frame_s": probe.get("first_frame_s"),
                "shader": shader,
                "error": probe.get("error"),
            }
    return result


def run_synth_benchmark(
    *,
    scenes: int = 24,
    objects: int = 10,
    views: int = 1,
    size: tuple[int, int] = (320, 240),
    workers: tuple[int, ...] = (1, 2),
    seed: int = 0,
) -> dict[str, Any]:
    """Time `generate` for each worker count; `size` is (width, height) in pixels."""
    preset = replace(
        PRESETS["dense"],
        name="bench",
        objects=(objects, objects),
        oblique_views=views - 1,
        size=size,
    )
    runs = []
    for count in workers:
        finished: list[float] = []
        with tempfile.TemporaryDirectory(prefix="semgrasp-bench-synth-") as folder:
            start = time.perf_counter()
            summary = generate(
                Path(folder) / "out",
                preset,
                scenes=scenes,
                seed=seed,
                workers=count,
                progress=lambda done, total, stamps=finished: stamps.append(time.perf_counter()),
            )
            wall = time.perf_counter() - start
        steady = (len(finished) - 1) / (finished[-1] - finished[0]) if len(finished) > 1 else None
        runs.append(
            {
                "workers": count,
                "scenes": scenes,
                "images": summary.images,
                "instances": summary.instances,
                "grasps": summary.grasps,
                "wall_s": round(wall, 3),
                "first_scene_s": round(finished[0] - start, 3),
                "scenes_per_s": round(scenes / wall, 3),
                "steady_scenes_per_s": None if steady is None else round(steady, 3),
            }
        )
    start = renderer_start(size)
    one = next((run for run in runs if run["workers"] == 1), None)
    targets = {
        "first_scene_s": TARGET_FIRST_SCENE_S,
        "scenes_per_s": TARGET_SCENES_PER_S,
        "workers": 1,
        "first_picture_s": TARGET_FIRST_PICTURE_S,
    }
    met = None
    if one is not None:
        first = start["first_ever"]
        met = {
            "first_scene_s": one["first_scene_s"] <= TARGET_FIRST_SCENE_S,
            "scenes_per_s": one["scenes_per_s"] >= TARGET_SCENES_PER_S,
            "first_picture_s": bool(first["ok"])
            and first["first_frame_s"] <= TARGET_FIRST_PICTURE_S,
        }
    return {
        "objects": objects,
        "views_per_scene": views,
        "size": list(size),
        "seed": seed,
        "runs": runs,
        "renderer_start": start,
        "targets": targets,
        "meets_targets": met,
        "notes": "first_scene_s includes the worker's renderer start; renderer_start.cached "
        "is that start alone with a warm shader cache, first_ever with an empty one (both "
        "with semgrasp's forward shader pack); sapien_default is SAPIEN's default pack (its "
        "shaders not cached), which on a software Vulkan driver (lavapipe) spends seconds on its "
        "BRDF lookup table at the first frame (docs/synthetic-data.md).",
    }

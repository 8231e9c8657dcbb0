"""`semgrasp bench synth`: scenes per second of `semgrasp synth`, rendering and writing included.

Each run generates `scenes` scenes of `objects` objects (dense layout, a top-down view plus
`views − 1` oblique ones) at `size` into a temporary folder, through the same `generate` as
the command. The first finished scene carries each worker's one-off renderer set-up (seconds
on a software Vulkan driver), so the record gives both the overall rate and the steady rate
measured from the first finished scene to the last.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from semgrasp.sim.synth import PRESETS, generate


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
    return {
        "objects": objects,
        "views_per_scene": views,
        "size": list(size),
        "seed": seed,
        "runs": runs,
    }
